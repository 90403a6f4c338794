"""CasADi functions compiled to machine code with the system C compiler, cached on disk.

Why: the linearisation is an SX function of about 10^5 scalar operations at N = 16, which
CasADi's virtual machine interprets on every control step. The same operations in the same order,
compiled as C (IEEE doubles, no fast-math, no contracted multiply-adds), give bit-identical
results about three times faster.

The C source is generated once per function; the shared library is named by a hash of that
source, the compiler, its flags and the CasADi version, so it is compiled once per machine and
then loaded (``ca.external``) in milliseconds, by every process. It is written under a temporary
name and renamed into place, so processes compiling the same function at once do not clash.

Off by default: a compile costs seconds at N = 16 and minutes at N = 32 per problem structure (robot,
N, tracked points), against about 0.1 ms saved per control step, so it pays only for long runs of one
structure (a cluster's factorial, a long live session); a tune with N free, or a first run on a
fresh machine, would spend most of its time in the compiler. ``IGTBENCH_JIT=1`` turns it on
(``IGTBENCH_JIT=0`` or unset keeps the interpreted functions); ``IGTBENCH_CACHE_DIR`` sets the
cache folder (default ``$XDG_CACHE_HOME/igtbench`` or ``~/.cache/igtbench``); ``CC`` names the
compiler (default gcc, then cc). Without a compiler, or when compiling fails, the interpreted
function is used, with one log message per process saying why.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from pathlib import Path

import casadi as ca

from igtbench.config import ConfigError

log = logging.getLogger(__name__)

ENV_JIT = "IGTBENCH_JIT"
ENV_CACHE = "IGTBENCH_CACHE_DIR"
# -O1 on the generated straight-line code: about 3x the virtual machine's speed and a fraction of
# -O2's compile time (-O2 adds about 25 % speed for 3x the compile time). No -ffast-math, and
# no contraction into fused multiply-adds: the results must equal the interpreted ones bit for bit.
CFLAGS = ("-O1", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math")
COMPILE_TIMEOUT_S = 1800.0

_forced: bool | None = None  # set by forced(); overrides the environment
_noted: set[str] = set()  # the fallback reasons already logged in this process


def jit_requested() -> bool:
    """Whether compiled functions are wanted: :func:`forced`, else ``IGTBENCH_JIT`` (default off)."""
    if _forced is not None:
        return _forced
    value = os.environ.get(ENV_JIT, "0").strip().lower()
    if value in ("1", "true", "yes", "on"):
        return True
    if value in ("0", "false", "no", "off", ""):
        return False
    raise ConfigError(f"{ENV_JIT}: must be 0 or 1, got '{value}'")


@contextlib.contextmanager
def forced(enabled: bool) -> Iterator[None]:
    """Build with (True) or without (False) compiled functions inside the block, whatever the
    environment says: the bench and the tests build both paths in one process."""
    global _forced
    saved, _forced = _forced, enabled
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
    """The C compiler: ``CC`` if set (and found), else gcc, else cc; None when there is none."""
    names = [os.environ["CC"]] if os.environ.get("CC") else ["gcc", "cc"]
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    return None


def _note(reason: str) -> None:
    """Log why a function stays interpreted, once per reason and process."""
    if reason not in _noted:
        _noted.add(reason)
        log.info("CasADi functions run interpreted: %s", reason)


def compiled(f: ca.Function) -> tuple[ca.Function, bool]:
    """``f`` as a compiled function loaded from the cache (compiling it first if needed), and
    True; or ``f`` itself and False when compiling is off, impossible or failed."""
    if not jit_requested():  # the default: nothing to say
        return f, False
    cc = find_compiler()
    if cc is None:
        _note("no C compiler found")
        return f, False
    try:
        library = _library(f, cc)
        return ca.external(f.name(), str(library)), True
    except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
        _note(f"compiling {f.name()} failed ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})")
        return f, False


def _library(f: ca.Function, cc: str) -> Path:
    """The cached shared library of ``f``, compiled now if it is not there yet."""
    stem = f"igtbench_{f.name()}"
    gen = ca.CodeGenerator(f"{stem}.c", {"with_header": False, "avoid_stack": True})
    gen.add(f)
    source = gen.dump()
    key = hashlib.sha256("\n".join([source, ca.CasadiMeta.version(), cc, *CFLAGS]).encode()).hexdigest()[:24]
    folder = cache_dir()
    library = folder / f"{stem}_{key}.so"
    if library.is_file():
        return library
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as tmp:
        c_file = Path(tmp) / f"{stem}.c"
        c_file.write_text(source)
        out = Path(tmp) / library.name
        proc = subprocess.run([cc, *CFLAGS, str(c_file), "-o", str(out), "-lm"], capture_output=True, text=True,
                              timeout=COMPILE_TIMEOUT_S, check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"{Path(cc).name} exited with {proc.returncode}: {proc.stderr.strip()[:200]}")
        os.replace(out, library)  # atomic: a concurrent compile of the same source writes the same file
    return library
