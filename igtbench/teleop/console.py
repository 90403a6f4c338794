"""The solvers' console output of the live server: counted, never printed.

qpOASES, through CasADi, writes to Python's ``sys.stdout``: its banner when a solver first runs,
and a line for every QP it cannot start from the previous one ("Unable to perform homotopy
..."), several a second when it fails in a row; other libraries may write to file descriptor 1
from C. A live server has nobody to read them (and a full pipe once blocked it), so
:class:`SolverConsole` replaces ``sys.stdout`` by a stream that counts the lines by kind (the
page shows the counts), and points descriptor 1 at a pipe that a thread drains into the same
counts. The server's own lines (its address) go to the real standard output through
:meth:`SolverConsole.say`.
"""

from __future__ import annotations

import ctypes
import io
import os
import sys
import threading
from types import TracebackType

KINDS = (("homotopy", "homotopy"), ("banner", "qpoases --"), ("errors", "error"), ("warnings", "warning"))
# The rest of qpOASES's banner (its licence text): part of the banner counted once above.
BANNER_TEXT = ("copyright (c)", "christian kirches", "qpoases is distributed", "gnu lesser general public",
               "useful, but without", "of merchantability", "see the gnu lesser")


def kind_of(line: str) -> str:
    """What a console line is: homotopy, banner, errors, warnings, other (first match), or
    banner_text (the banner's licence lines, not counted)."""
    low = line.lower()
    if any(text in low for text in BANNER_TEXT):
        return "banner_text"
    for kind, needle in KINDS:
        if needle in low:
            return kind
    return "other"


class _CountingStream(io.TextIOBase):
    """A text stream whose complete lines are counted by a :class:`SolverConsole`."""

    def __init__(self, owner: SolverConsole, encoding: str) -> None:
        self._owner, self._encoding, self._rest = owner, encoding, ""
        self._lock = threading.Lock()

    @property
    def encoding(self) -> str:  # type: ignore[override]
        return self._encoding

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        with self._lock:
            self._rest += text
            *lines, self._rest = self._rest.split("\n")
        if lines:
            self._owner._count("\n".join(lines))
        return len(text)

    def flush(self) -> None:
        with self._lock:
            rest, self._rest = self._rest, ""
        if rest:
            self._owner._count(rest)


class SolverConsole:
    """Context manager: whatever reaches stdout is counted by kind (:meth:`counts`), not shown;
    :meth:`say` prints a line of the server's own."""

    def __init__(self) -> None:
        self._counts = dict.fromkeys([k for k, _ in KINDS] + ["other"], 0)
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._real: io.TextIOBase | None = None

    def say(self, line: str) -> None:
        """``line`` on the real standard output (outside the block: on sys.stdout)."""
        stream = self._real or sys.stdout
        stream.write(line + "\n")
        stream.flush()

    def counts(self) -> dict[str, int]:
        with self._lock:
            return dict(self._counts)

    def _count(self, text: str) -> None:
        with self._lock:
            for line in text.splitlines():
                kind = kind_of(line)
                if line.strip() and kind in self._counts:
                    self._counts[kind] += 1

    def _drain(self, fd: int) -> None:
        rest = b""
        while True:
            chunk = os.read(fd, 65536)
            if not chunk:
                break
            rest += chunk
            *lines, rest = rest.split(b"\n")
            if lines:
                self._count(b"\n".join(lines).decode("utf-8", "replace"))
        if rest:
            self._count(rest.decode("utf-8", "replace"))
        os.close(fd)

    def __enter__(self) -> SolverConsole:
        sys.stdout.flush()
        self._libc = ctypes.CDLL(None)
        self._libc.fflush(None)
        self._saved_fd = os.dup(1)
        self._saved_stdout = sys.stdout
        read_fd, write_fd = os.pipe()
        self._real = os.fdopen(os.dup(self._saved_fd), "w", buffering=1, encoding=self._saved_stdout.encoding or "utf-8")
        sys.stdout = _CountingStream(self, self._saved_stdout.encoding or "utf-8")
        os.dup2(write_fd, 1)
        os.close(write_fd)  # descriptor 1 is now the pipe's only writing end
        self._thread = threading.Thread(target=self._drain, args=(read_fd,), name="igtbench-console", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._libc.fflush(None)
        sys.stdout.flush()
        if self._real is not None:
            self._real.close()
        self._real = None
        sys.stdout = self._saved_stdout
        os.dup2(self._saved_fd, 1)  # closes the pipe's writing end: the thread reads to its end
        os.close(self._saved_fd)
        if self._thread is not None:
            self._thread.join(5.0)
