"""Who may reach ``igtbench teleop``'s server: the checks every HTTP request and websocket handshake passes.

:class:`Gate` wants exactly one ``Host`` header naming this server (127.0.0.1, localhost, [::1]
or the ``--host`` value, with the server's own port; a page from any other name, such as a
DNS-rebinding attacker's, is refused with 403), at most one of each handshake header (else 400,
without a traceback), an ``Origin`` of this server for the websocket and, when the server
listens beyond loopback, the token printed at start-up (``?token=``) for the page and the
websocket. :class:`StrictConnection` answers a request that does not parse as HTTP with 400, and
:class:`HandshakeLimit` refuses a flood of websocket handshakes.
"""

from __future__ import annotations

import collections
import hmac
import ipaddress
from collections.abc import Generator
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import parse_qs, urlsplit

from websockets.asyncio.server import ServerConnection
from websockets.exceptions import InvalidMessage
from websockets.http11 import Request
from websockets.protocol import CONNECTING
from websockets.server import ServerProtocol

MAX_CONNECTIONS_PER_S = 20  # websocket handshakes admitted per second (a page opens one)
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")
TOKEN_ROUTES = ("/", "/ws")  # what needs the token when one is required (the code files do not)
SINGLE_HEADERS = ("Host", "Origin", "Upgrade", "Connection", "Sec-WebSocket-Key", "Sec-WebSocket-Version")


def _split_host(value: str) -> tuple[str, int | None] | None:
    """``name[:port]`` or ``[v6][:port]`` of a Host header, lower case; None if malformed."""
    value = value.strip().lower()
    if not value or any(c.isspace() or c in "/\\@?#" for c in value):
        return None
    if value.startswith("["):
        close = value.find("]")
        if close < 0:
            return None
        name, rest = value[:close + 1], value[close + 1:]
        if rest and not rest.startswith(":"):
            return None
        port = rest[1:] if rest else None
    else:
        name, _, port = value.partition(":")
        port = port if ":" in value else None
        if ":" in (port or ""):
            return None
    if port is not None:
        if not port.isdigit() or not 0 < int(port) < 65536:
            return None
        return name, int(port)
    return name, None


def _is_ip_literal(name: str) -> bool:
    try:
        ipaddress.ip_address(name.strip("[]"))
    except ValueError:
        return False
    return True


@dataclass
class Gate:
    """Who may load the page and open the websocket (see the module's docstring)."""

    host: str  # the --host value
    port: int = 0  # the bound port (set once listening)
    token: str | None = None  # required when listening beyond loopback

    def names(self) -> set[str]:
        own = f"[{self.host}]" if ":" in self.host and not self.host.startswith("[") else self.host
        return {*LOOPBACK_NAMES, own.lower()}

    def host_ok(self, value: str) -> bool:
        split = _split_host(value)
        if split is None:
            return False
        name, port = split
        if (port if port is not None else 80) != self.port:
            return False
        # With a token, any numeric address of this machine is fine: a rebinding attack needs a
        # name, and the token is checked as well.
        return name in self.names() or (self.token is not None and _is_ip_literal(name))

    def check(self, request: Request) -> tuple[int, str] | None:
        """None if ``request`` may proceed, else the status and the reason (one line)."""
        for name in SINGLE_HEADERS:
            values = request.headers.get_all(name)
            if len(values) > 1:
                return 400, f"duplicate {name} header"
        hosts = request.headers.get_all("Host")
        if not hosts:
            return 400, "no Host header"
        if _split_host(hosts[0]) is None:
            return 400, f"malformed Host header {hosts[0][:80]!r}"
        if not self.host_ok(hosts[0]):
            return 403, f"foreign Host {hosts[0][:80]!r}"
        split = urlsplit(request.path)
        if split.path == "/ws":
            origin = request.headers.get_all("Origin")
            if origin and origin[0] != f"http://{hosts[0].strip()}":
                return 403, f"foreign Origin {origin[0][:80]!r}"
        if self.token is not None and split.path in TOKEN_ROUTES:
            given = parse_qs(split.query).get("token", [""])[0]
            if not hmac.compare_digest(given.encode(), self.token.encode()):
                return 403, "missing or wrong token"
        return None


class StrictProtocol(ServerProtocol):
    """websockets' server protocol, except that a request it cannot parse as HTTP (a malformed
    request or header line) gets a 400 instead of a closed connection without an answer."""

    def parse(self) -> Generator[None]:
        if self.state is CONNECTING:
            try:
                request = yield from Request.parse(self.reader.read_line)
            except Exception as exc:  # noqa: BLE001 - whatever the bytes were: 400, one line
                self.handshake_exc = InvalidMessage("did not receive a valid HTTP request")
                self.handshake_exc.__cause__ = exc
                status = getattr(exc, "status", None)
                self.send_response(self.reject(status if isinstance(status, int) and status >= 400 else 400,
                                               "Bad request\n"))
                yield
            self.events.append(request)
        yield from super(ServerProtocol, self).parse()


class StrictConnection(ServerConnection):
    """A connection whose protocol answers unparseable requests with 400 (:class:`StrictProtocol`)."""

    def __init__(self, protocol: ServerProtocol, *args: Any, **kwargs: Any) -> None:
        protocol.__class__ = StrictProtocol
        protocol.parser = protocol.parse()  # nothing was received yet: start the strict parser
        next(protocol.parser)
        super().__init__(protocol, *args, **kwargs)


@dataclass
class HandshakeLimit:
    """At most ``per_s`` websocket handshakes in any second: a flood of about 110 connections per
    second delayed the server's ticks by up to 0.29 s, and a refusal costs a fraction of a session."""

    per_s: int = MAX_CONNECTIONS_PER_S
    _admitted: collections.deque[float] = field(default_factory=collections.deque)  # times within the last second

    def admit(self, now: float) -> bool:
        """Whether a handshake at monotonic time ``now`` is admitted (then it is counted)."""
        while self._admitted and now - self._admitted[0] > 1.0:
            self._admitted.popleft()
        if len(self._admitted) >= self.per_s:
            return False
        self._admitted.append(now)
        return True
