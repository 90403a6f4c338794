"""CasADi functions compiled to machine code, cached on disk: tcc at once, gcc in the background.

Why: the linearisation is an SX function of about 10^5 scalar operations at N = 16, which
CasADi's virtual machine interprets on every control step. The same operations in the same order,
compiled as C (IEEE doubles, no fast-math, no contracted multiply-adds), give bit-identical
results faster. Two compilers, because their costs differ by two orders of magnitude:

- **tcc** (the Tiny C Compiler) compiles the largest function (3.7 MB of C, the baseline at
  N = 16) in about 0.15 s, and its code runs about twice as fast as the virtual machine: it pays
  for itself within a few movements, so it is built at once, where tcc is found;
- **gcc** ``-O1`` runs about 3.5x as fast, but takes 30-60 s for the same file: it is built in the
  background (a niced child process, one at a time per machine) while the tcc build (or the
  interpreted function) serves, and is taken up by :meth:`JitFunction.upgrade` between runs once
  it is there. A process that ends first leaves the compile running; the next process loads it.

In the default mode tcc builds only functions below :data:`TCC_MAX_SOURCE_BYTES` of C: its
straight-line code of the largest ones (the Panda's, the C-arm's baseline at N = 32) runs slower
than the virtual machine; those stay interpreted until gcc's build lands.

Each library is named by a hash of the C source, the compiler and its flags and the CasADi
version, so a function is compiled once per machine and then loaded (``ca.external``) in
milliseconds, by every process. It is written under a temporary name and renamed into place, so
processes compiling the same function at once do not clash. A failed gcc build leaves its
message beside the library (``.failed``) and is not tried again.

``IGTBENCH_JIT`` chooses: ``auto`` (the default: tcc now, gcc in the background), ``tcc``,
``gcc`` (compile with gcc and wait; ``1`` means the same), ``off`` (interpreted; ``0`` the
same). ``IGTBENCH_CACHE_DIR`` sets the cache folder (default ``$XDG_CACHE_HOME/igtbench`` or
``~/.cache/igtbench``); ``IGTBENCH_TCC`` names tcc, ``CC`` the optimising compiler (default gcc,
then cc). Without a compiler, or when compiling fails, the function stays as it was (interpreted,
or tcc's), with one log message per process and reason.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Literal

import casadi as ca

from igtbench.config import ConfigError

log = logging.getLogger(__name__)

JitMode = Literal["auto", "tcc", "gcc", "off"]
Tier = Literal["interpreted", "tcc", "gcc"]

ENV_JIT = "IGTBENCH_JIT"
ENV_CACHE = "IGTBENCH_CACHE_DIR"
ENV_TCC = "IGTBENCH_TCC"
_MODES: dict[str, JitMode] = {"auto": "auto", "tcc": "tcc", "gcc": "gcc", "1": "gcc", "off": "off", "0": "off"}
# -O1 on the generated straight-line code: about 3.5x the virtual machine's speed in about the
# compile time of -O0 (which runs half as fast); -O2 adds about 25 % speed for 3x the compile time.
# No -ffast-math, and no contraction into fused multiply-adds: the results must equal the
# interpreted ones bit for bit.
CFLAGS = ("-O1", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math")
# tcc has no optimiser and emits no fused multiply-adds (SSE2 scalar doubles on x86-64).
TCC_FLAGS = ("-shared", "-fPIC")
COMPILE_TIMEOUT_S = 1800.0
BACKGROUND_NICE = 19  # the background compile takes what the runs leave over
POLL_INTERVAL_S = 1.0  # how often upgrade() looks for a background build on disk
# auto builds with tcc only below this much C: tcc's straight-line code of larger functions runs
# slower than CasADi's virtual machine (the C-arm's baseline at N = 32, 14.5 MB: 1.23x; the Panda's
# at N = 16, 14-16 MB: about 1.5x), that of smaller ones faster (6.5 MB: 0.47x; 0.5-3.7 MB: 0.57-0.90x).
TCC_MAX_SOURCE_BYTES = 8_000_000
SLOT_NAME = ".compiling"  # one background compile per cache folder (gcc needs about 1 GB at N = 16)

_forced: JitMode | None = None  # set by forced(); overrides the environment
_noted: set[str] = set()  # the reasons already logged in this process


def jit_mode() -> JitMode:
    """How functions are compiled: :func:`forced`, else ``IGTBENCH_JIT`` (default ``auto``)."""
    if _forced is not None:
        return _forced
    value = os.environ.get(ENV_JIT, "auto").strip().lower() or "auto"
    if value not in _MODES:
        raise ConfigError(f"{ENV_JIT}: must be auto, tcc, gcc or off (1 = gcc, 0 = off), got '{value}'")
    return _MODES[value]


@contextlib.contextmanager
def forced(mode: JitMode | bool) -> Iterator[None]:
    """Build with ``mode`` inside the block, whatever the environment says (True: ``gcc``, False:
    ``off``): the bench and the tests build several paths in one process."""
    global _forced
    saved = _forced
    _forced = ("gcc" if mode else "off") if isinstance(mode, bool) else mode
    try:
        yield
    finally:
        _forced = saved


def cache_dir() -> Path:
    """The folder of the compiled libraries: ``IGTBENCH_CACHE_DIR``, else the user's cache folder."""
    explicit = os.environ.get(ENV_CACHE)
    if explicit:
        return Path(explicit).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "igtbench"


def find_compiler() -> str | None:
    """The optimising C compiler: ``CC`` if set (and found), else gcc, else cc; None when there is none."""
    names = [os.environ["CC"]] if os.environ.get("CC") else ["gcc", "cc"]
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    return None


def find_tcc() -> str | None:
    """tcc: ``IGTBENCH_TCC`` if set (and found), else tcc on the PATH; None when there is none."""
    return shutil.which(os.environ.get(ENV_TCC) or "tcc")


def _note(reason: str) -> None:
    """Log why a function is not (yet) compiled further, once per reason and process."""
    if reason not in _noted:
        _noted.add(reason)
        log.info("CasADi functions: %s", reason)


def _failure(exc: BaseException) -> str:
    return str(exc).splitlines()[0] if str(exc) else type(exc).__name__


class JitFunction:
    """A CasADi function in the fastest build available now (:attr:`function`, :attr:`tier`),
    upgraded to gcc's build by :meth:`upgrade` once a background compile has written it. Every
    build gives the interpreted function's numbers bit for bit, so a caller may switch at any time
    it can rebind its buffers (between runs)."""

    def __init__(self, f: ca.Function) -> None:
        self.interpreted = f
        self.function = f
        self.tier: Tier = "interpreted"
        self._background: _Build | None = None
        self._next_poll = 0.0
        mode = jit_mode()
        if mode == "off":
            return
        source = _source(f)
        gcc = find_compiler()
        optimised = _Build(f.name(), source, gcc, CFLAGS) if gcc is not None else None
        if mode == "gcc" or (mode == "auto" and optimised is not None and optimised.library.is_file()):
            if optimised is None:
                _note("no C compiler found: interpreted")
            else:
                self._load(optimised, "gcc", wait=True)
            return
        tcc = find_tcc()
        if tcc is None:
            _note("no tcc found: interpreted" + ("" if mode == "tcc" else " until gcc's build is ready"))
        elif mode == "tcc" or len(source) < TCC_MAX_SOURCE_BYTES:
            self._load(_Build(f.name(), source, tcc, TCC_FLAGS), "tcc", wait=True)
        if mode == "auto":
            if optimised is None:
                _note("no C compiler found for the optimised build")
            else:
                self._background = optimised
                self.upgrade()

    @property
    def compiled(self) -> bool:
        return self.tier != "interpreted"

    def _load(self, build: _Build, tier: Tier, wait: bool) -> bool:
        """Take up ``build`` (compiling it first if ``wait``)."""
        try:
            if wait:
                build.compile_now()
            self.function = ca.external(self.interpreted.name(), str(build.library))
        except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
            _note(f"compiling {self.interpreted.name()} with {Path(build.compiler).name} failed ({_failure(exc)})")
            return False
        self.tier = tier
        return True

    def upgrade(self) -> bool:
        """Take up gcc's background build if it is there now (True: :attr:`function` changed);
        start that build if no other compile holds the machine's slot. Cheap: it looks at the
        disk at most once per :data:`POLL_INTERVAL_S`."""
        build = self._background
        if build is None or time.monotonic() < self._next_poll:
            return False
        self._next_poll = time.monotonic() + POLL_INTERVAL_S
        if build.library.is_file():
            self._background = None
            return self._load(build, "gcc", wait=False)
        if build.failed.is_file():
            self._background = None
            _note(f"gcc's build of {self.interpreted.name()} failed earlier ({build.failed})")
            return False
        if not build.running():
            try:
                build.start()
            except OSError as exc:
                self._background = None
                _note(f"starting gcc for {self.interpreted.name()} failed ({_failure(exc)})")
        return False


def compiled(f: ca.Function) -> JitFunction:
    """``f`` in its fastest build available now (see :class:`JitFunction`)."""
    return JitFunction(f)


def _source(f: ca.Function) -> str:
    """``f`` as C, without a header; temporaries in the work vector (CasADi's default of stack
    temporaries made gcc take minutes)."""
    gen = ca.CodeGenerator(f"igtbench_{f.name()}.c", {"with_header": False, "avoid_stack": True})
    gen.add(f)
    return gen.dump()


class _Build:
    """One library in the cache: the C source of a function, its compiler and flags."""

    def __init__(self, name: str, source: str, compiler: str, flags: tuple[str, ...]) -> None:
        self.stem = f"igtbench_{name}"
        self.source = source
        self.compiler = compiler
        self.flags = flags
        key = hashlib.sha256("\n".join([source, ca.CasadiMeta.version(), Path(compiler).name, *flags]).encode())
        self.folder = cache_dir()
        self.library = self.folder / f"{self.stem}_{key.hexdigest()[:24]}.so"
        self.failed = self.library.with_suffix(".failed")
        self._process: subprocess.Popen[bytes] | None = None

    def compile_now(self) -> None:
        """Compile into the cache and wait (nothing to do when the library is there)."""
        if self.library.is_file():
            return
        self.folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=self.folder, prefix=".build-") as tmp:
            c_file = Path(tmp) / f"{self.stem}.c"
            c_file.write_text(self.source)
            out = Path(tmp) / self.library.name
            proc = subprocess.run([self.compiler, *self.flags, str(c_file), "-o", str(out), "-lm"],
                                  capture_output=True, text=True, timeout=COMPILE_TIMEOUT_S, check=False)
            if proc.returncode != 0:
                raise RuntimeError(f"{Path(self.compiler).name} exited with {proc.returncode}: "
                                   f"{proc.stderr.strip()[:200]}")
            os.replace(out, self.library)  # atomic: a concurrent compile of the same source writes the same file

    def running(self) -> bool:
        """Whether this process's background compile of it is still going."""
        return self._process is not None and self._process.poll() is None

    def start(self) -> None:
        """Start the compile in a niced child process that renames the library into place (or
        writes ``.failed``) and frees the machine's slot, even after this process has ended. Does
        nothing while another compile holds the slot."""
        self.folder.mkdir(parents=True, exist_ok=True)
        slot = self.folder / SLOT_NAME
        if not _take_slot(slot):
            return
        try:
            tmp = Path(tempfile.mkdtemp(dir=self.folder, prefix=".build-"))
            c_file = tmp / f"{self.stem}.c"
            c_file.write_text(self.source)
            script = ('cc=$1 src=$2 out=$3 lib=$4 failed=$5 build=$6 slot=$7; shift 7; '
                      'trap \'rm -rf "$build"; rm -f "$slot"\' EXIT; trap "exit 1" HUP INT TERM; '
                      'if "$cc" "$@" "$src" -o "$out" -lm 2> "$build/log"; then mv -f "$out" "$lib"; '
                      'else cp "$build/log" "$failed"; fi')
            nice = shutil.which("nice")  # the command, not preexec_fn: a worker may run threads
            self._process = subprocess.Popen(
                [*([nice, "-n", str(BACKGROUND_NICE)] if nice else []), "sh", "-c", script, "sh", self.compiler,
                 str(c_file), str(tmp / self.library.name), str(self.library), str(self.failed), str(tmp), str(slot),
                 *self.flags],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        except BaseException:
            slot.unlink(missing_ok=True)
            raise
        slot.write_text(str(self._process.pid))
        log.info("compiling %s with %s in the background", self.library.name, Path(self.compiler).name)


def _take_slot(slot: Path) -> bool:
    """Hold the cache folder's one background-compile slot (a file naming its compile's process),
    clearing it first when that process is gone."""
    for _ in range(2):
        try:
            fd = os.open(slot, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            if not _slot_is_stale(slot):
                return False
            slot.unlink(missing_ok=True)
            continue
        os.write(fd, str(os.getpid()).encode())
        os.close(fd)
        return True
    return False


def _slot_is_stale(slot: Path) -> bool:
    """Whether the slot's compile is gone: its process has ended (a live one is never stale, however
    long a nice-19 compile takes on a busy machine), or the file never got a process (older than a
    minute and empty)."""
    try:
        text, age = slot.read_text().strip(), time.time() - slot.stat().st_mtime
    except OSError:
        return False  # gone already: the next attempt takes it
    try:
        os.kill(int(text), 0)
    except ValueError:
        return age > 60.0  # being written
    except ProcessLookupError:
        return True
    except PermissionError:
        return False  # another user's live process
    return False
