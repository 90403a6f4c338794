"""The messages a page may send, and their validation.

Everything from the page is untrusted: a message that is not a JSON object, has an unknown
``type``, a missing or extra field, a non-finite number (NaN, inf), a number out of range or a
value of the wrong type is ignored and logged (:func:`parse` returns None); the server keeps
running. No message names a file or carries anything the server would execute.

Sizes: a message of more than :data:`MAX_MESSAGE_BYTES` (1024 bytes) is ignored and logged like
any invalid one, and the connection is kept; a frame of more than :data:`MAX_FRAME_BYTES`
(64 KiB) is not read at all: the websocket layer closes that connection (close code 1009,
"message too big") and the server logs it once.

Messages (JSON objects):
  {"type": "stick", "axes": [x, y, z], "seq": n}   command, each axis in [-1, 1] (fraction of the
                                                   speed limit); six axes (linear, then angular)
                                                   for a robot whose task is a twist; seq: the
                                                   page's counter, echoed back in the state that
                                                   first applied it
  {"type": "reset"}                                free driving: back to the start pose
  {"type": "pause", "paused": true|false}          free driving: hold the simulation
  {"type": "start"}                                study: start the shown trial
  {"type": "next"}                                 study: on to the next trial after one ended
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass

log = logging.getLogger(__name__)

MAX_MESSAGE_BYTES = 1024
MAX_FRAME_BYTES = 65536
MAX_SEQ = 2 ** 53  # the largest integer a page's number counts exactly


@dataclass(frozen=True)
class Stick:
    axes: tuple[float, ...]  # 3, or 6 for a twist
    seq: int


@dataclass(frozen=True)
class Reset:
    pass


@dataclass(frozen=True)
class Pause:
    paused: bool


@dataclass(frozen=True)
class Start:
    pass


@dataclass(frozen=True)
class Next:
    pass


Message = Stick | Reset | Pause | Start | Next
_FIELDS = {"stick": {"axes", "seq"}, "reset": set(), "pause": {"paused"}, "start": set(), "next": set()}


class InvalidMessage(ValueError):
    """Why a page's message was refused (logged, never sent back as an error)."""


def _number(value: object, low: float, high: float, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidMessage(f"{what}: not a number")
    if not math.isfinite(value) or not low <= value <= high:
        raise InvalidMessage(f"{what}: {value!r} outside [{low:g}, {high:g}]")
    return float(value)


def validate(data: object) -> Message:
    """The message of a decoded JSON value, or :class:`InvalidMessage`."""
    if not isinstance(data, dict):
        raise InvalidMessage("not a JSON object")
    kind = data.get("type")
    if not isinstance(kind, str) or kind not in _FIELDS:
        raise InvalidMessage(f"unknown type {str(kind)[:40]!r}")
    fields = set(data) - {"type"}
    if fields != _FIELDS[kind]:
        raise InvalidMessage(f"{kind}: expected fields {sorted(_FIELDS[kind])}, got {sorted(map(str, fields))[:8]}")
    if kind == "stick":
        axes = data["axes"]
        if not isinstance(axes, list) or len(axes) not in (3, 6):
            raise InvalidMessage("stick: axes must be a list of 3 or 6 numbers")
        values = tuple(_number(a, -1.0, 1.0, f"stick: axes[{i}]") for i, a in enumerate(axes))
        seq = data["seq"]
        if isinstance(seq, bool) or not isinstance(seq, int) or not 0 <= seq <= MAX_SEQ:
            raise InvalidMessage("stick: seq must be an integer >= 0")
        return Stick(values, seq)
    if kind == "pause":
        if not isinstance(data["paused"], bool):
            raise InvalidMessage("pause: paused must be true or false")
        return Pause(data["paused"])
    bare: dict[str, type[Reset | Start | Next]] = {"reset": Reset, "start": Start, "next": Next}
    return bare[kind]()


def check(raw: str | bytes) -> Message:
    """The message in a websocket frame; :class:`InvalidMessage` (saying why) if it is not a valid one."""
    try:
        size = len(raw.encode("utf-8", "surrogatepass")) if isinstance(raw, str) else len(raw)  # bytes, not characters
        if size > MAX_MESSAGE_BYTES:
            raise InvalidMessage(f"{size} bytes, more than {MAX_MESSAGE_BYTES}")
        # NaN and Infinity are not JSON; Python's parser accepts them unless told otherwise.
        data = json.loads(raw, parse_constant=_refuse_constant)
        return validate(data)
    except InvalidMessage:
        raise
    except (ValueError, UnicodeDecodeError, RecursionError) as exc:
        raise InvalidMessage(str(exc)[:200] or type(exc).__name__) from None


def parse(raw: str | bytes) -> Message | None:
    """The message in a websocket frame, or None (logged) if it is not a valid one."""
    try:
        return check(raw)
    except InvalidMessage as exc:
        log.warning("ignored a message from the page: %s", exc)
        return None


def _refuse_constant(name: str) -> float:
    raise InvalidMessage(f"{name} is not a number")
