"""The run-folder protocol every stage shares: evaluate, study, tune, ablate, reproduce and the
human study of ``igtbench teleop --study``.

A stage declares a :class:`Stage`: its kind, its spec file, the files that mark a folder of its
kind, how its checkpoints are named and which fields each must hold. A :class:`RunFolder` is one
such folder on disk, and owns everything a resume depends on:

- **one writer**: :meth:`RunFolder.open` takes an fcntl advisory lock on ``DIR/.igtbench.lock``
  (holding the holder's PID). A second command on the folder is refused in one line naming that
  PID; the lock of a command that died (kill -9, power cut) is released by the kernel with it, so
  the next command takes it over.
- **spec identity**: the spec (a JSON-able dict) is stored in the stage's spec file; a rerun with
  another spec is refused in one line naming what changed (``params.baseline.N: 16 -> 12``) and
  the way out; ``force`` starts the folder afresh.
- **checkpoints**: one JSON record per key (a dict of the run's key values: controller,
  movement, ...), written atomically to ``DIR/runs/``. The file is named by the stage (a readable
  name that is a one-to-one function of the key) or else by a digest of the full key values, and
  the record holds the key's values itself: a read checks that the record is a JSON object, that it
  matches the key it is stored under, and that its declared numbers are finite. Anything else is
  one line naming the file and the way out.
- the kept robot/scenario files (their sha256 is part of the spec, so a resume refuses edited
  files), the manifest, and "finished with this spec?".

Names that end up in file names (scenes, variants) must match :func:`check_name`; every path the
folder writes is checked to lie inside it.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import math
import os
import re
import stat
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from igtbench.config import ConfigError
from igtbench.io import check_writable, jsonable, keep_configs, manifest, write_json
from igtbench.registry import Registry

LOCK_FILE = ".igtbench.lock"
RUNS = "runs"
MANIFEST = "manifest.json"

# --------------------------------------------------------------------------- names

_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}")
_FILE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,199}")


def check_name(name: Any, what: str) -> str:
    """A name that becomes part of a file name: 1-64 letters, digits, '_' or '-', starting with a
    letter or digit, without '__' (so names joined with '__' stay apart)."""
    if not isinstance(name, str) or not _NAME.fullmatch(name) or "__" in name:
        raise ConfigError(f"{what}: '{name}' must be 1-64 letters, digits, '_' or '-', start with a letter or digit "
                          "and hold no '__'")
    return name


def check_unique(values: Iterable[Any], what: str) -> None:
    """No value listed twice (equal as JSON: 16 and 16.0 are the same number)."""
    seen: set[str] = set()
    for v in values:
        text = json.dumps(v, sort_keys=True)
        if text in seen:
            raise ConfigError(f"{what}: {text} is listed twice")
        seen.add(text)


CONTENT = "run_sha256"  # the key field that holds the digest of what a run ran

KeyValue = str | int | float  # one value of a run's key: a name, an index, a cell's parameter
RunKey = dict[str, KeyValue]  # what names one run: controller, movement, ..., and its CONTENT digest


def key_digest(key: RunKey) -> str:
    """sha256 of the key's full values (floats to every digit, as JSON writes them)."""
    text = json.dumps(key, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def content_key(key: RunKey, **content: Any) -> RunKey:
    """``key`` with the digest of what its run ran (the movement, the scene's files, the
    parameters): a checkpoint copied from another folder whose key values match (controller and
    movement index) but whose run was another is refused on resume. File names leave it out."""
    return key | {CONTENT: key_digest(json.loads(json.dumps(content, default=str)))}


def controller_run_name(key: RunKey) -> str:
    """``<controller>_<movement:04d>``: one-to-one for safe controller names and whole indices."""
    return f"{check_name(key['controller'], 'controller')}_{int(key['movement']):04d}"


# --------------------------------------------------------------------------- stages

@dataclass(frozen=True)
class Stage:
    """What a stage's folders hold.

    ``markers`` are the files whose presence names a folder of this kind (the spec file among
    them when no other stage shares it). ``precedence`` orders the kind detection: a folder of
    one stage may also hold the files of a stage with a higher number (a study writes an
    evaluation's metrics.csv), so it is looked for first. ``run_name`` names a checkpoint from
    its key (default: the key's digest); ``numbers``, ``flags`` and ``objects`` are the fields
    every checkpoint must hold as finite numbers, booleans and JSON objects.

    Declaring a stage registers it in :data:`STAGES`."""

    kind: str
    spec_file: str | None
    markers: tuple[str, ...] = ()
    precedence: int = 50
    noun: str = ""
    rerun_hint: str = "rerun the same command with the same files, or choose another --out, or pass --force"
    spec_hint: str = "delete it or pass --force"
    run_hint: str = "delete it to redo that run, or pass --force"
    run_name: Callable[[RunKey], str] | None = None
    numbers: tuple[str, ...] = ()
    flags: tuple[str, ...] = ()
    objects: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        STAGES.register(self)

    @property
    def name(self) -> str:
        return self.noun or self.kind.replace("-", " ")


# Every stage, by kind. The modules that declare them sit above this one: the command line adds a
# loader that imports the built-in ones, a package adds its own through the entry-point group
# igtbench.stages.
STAGES: Registry[Stage] = Registry("stage", Stage, lambda s: s.kind, group="igtbench.stages")


def stages() -> list[Stage]:
    """Every registered stage, in detection order."""
    return sorted(STAGES.values(), key=lambda s: s.precedence)


def stage_of(folder: Path) -> Stage | None:
    """The stage whose folder ``folder`` is (by its markers), None for a folder that holds no run."""
    found = folder_kind(folder)
    return STAGES.get(found[0]) if found else None


def folder_kind(folder: Path) -> tuple[str, str] | None:
    """(kind, marker file) of a results folder, or None for a folder that holds no run."""
    for stage in stages():
        for name in stage.markers:
            if (folder / name).exists():
                return stage.kind, name
    return None


# --------------------------------------------------------------------------- spec differences


def _short(value: Any) -> str:
    text = json.dumps(value)
    return text if len(text) <= 24 else text[:20] + "..."


def spec_changes(old: Any, new: Any, path: str = "") -> list[str]:
    """What differs between two specs, as dotted paths with the old and new values."""
    here = path or "spec"
    if isinstance(old, dict) and isinstance(new, dict):
        out: list[str] = []
        for k in list(new) + [k for k in old if k not in new]:
            sub = f"{path}.{k}" if path else str(k)
            if k not in old:
                out.append(f"{sub}: added")
            elif k not in new:
                out.append(f"{sub}: removed")
            else:
                out += spec_changes(old[k], new[k], sub)
        return out
    if isinstance(old, list) and isinstance(new, list):
        if len(old) != len(new):
            return [f"{here}: {len(old)} -> {len(new)} entries"]
        return [c for i, (a, b) in enumerate(zip(old, new, strict=True)) for c in spec_changes(a, b, f"{here}.{i}")]
    if json.dumps(old) == json.dumps(new):
        return []
    return [f"{here}: {_short(old)} -> {_short(new)}"]


def _listed(changes: list[str], most: int = 3) -> str:
    shown = "; ".join(changes[:most])
    return shown + (f"; and {len(changes) - most} more" if len(changes) > most else "")


def _plain(obj: Any) -> Any:
    return json.loads(json.dumps(jsonable(obj)))


def _type_name(value: Any) -> str:
    return {type(None): "null", list: "array", str: "string", bool: "boolean", int: "number",
            float: "number", dict: "object"}.get(type(value), type(value).__name__)


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


# --------------------------------------------------------------------------- the lock

_HELD: dict[str, list[int]] = {}  # lock file -> [fd, holds]: one fd per file (closing another drops a POSIX lock)


def _read_holder(fd: int) -> str:
    try:
        text = os.pread(fd, 4096, 0).decode("utf-8", "replace").split()
    except OSError:
        return "unknown"
    return text[0] if text and text[0].isdigit() else "unknown"


def _open_lock(path: Path) -> int:
    """The lock file's descriptor, opened without following a link (a link there could point the
    truncation at a file outside the folder, or create its dangling target) and only if it is a
    regular file (a FIFO or a device would block or refuse the lock)."""
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | os.O_NOFOLLOW | os.O_NONBLOCK, 0o666)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise ConfigError(f"{path}: the folder's lock is a symbolic link; igtbench writes through no link: "
                              "remove it") from None
        raise ConfigError(f"{path}: cannot open the folder's lock ({exc.strerror or exc})") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise ConfigError(f"{path}: the folder's lock is not a regular file (a FIFO, device or folder?); remove it")
    return fd


def _acquire(root: Path, option: str) -> str:
    path = root / LOCK_FILE
    key = str(path.resolve())
    if key in _HELD:  # this process holds it already (a POSIX lock is the process's)
        _HELD[key][1] += 1
        return key
    fd = _open_lock(path)
    try:
        fcntl.lockf(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        holder = _read_holder(fd)
        os.close(fd)
        if exc.errno in (errno.EACCES, errno.EAGAIN):
            raise ConfigError(f"{option}: {root} is in use by another igtbench command (PID {holder}); "
                              "wait for it to end, or choose another --out") from None
        raise ConfigError(f"{path}: cannot lock the folder ({exc.strerror or exc})") from None
    # Ours now; a PID left in the file is a stale lock's (its command died), taken over.
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()} {' '.join(['igtbench', *sys.argv[1:]])}\n".encode(), 0)
    _HELD[key] = [fd, 1]
    return key


def _release(key: str) -> None:
    held = _HELD.get(key)
    if held is None:
        return
    held[1] -= 1
    if held[1] > 0:
        return
    del _HELD[key]
    try:
        os.ftruncate(held[0], 0)  # no holder
    finally:
        os.close(held[0])  # releases the lock


# --------------------------------------------------------------------------- the folder


class RunFolder:
    """One stage's folder. Use as a context manager around :meth:`open` (``with
    RunFolder(stage, out).open(spec) as folder: ...``): the lock is held until the block ends."""

    def __init__(self, stage: Stage, root: Path | str, option: str = "--out") -> None:
        self.stage, self.root, self.option = stage, Path(root), option
        self._lock: str | None = None

    # ------------------------------------------------------------------ paths

    def path(self, *parts: str) -> Path:
        """A path inside the folder (refused if the parts would lead out of it)."""
        p = self.root.joinpath(*parts)
        if not p.resolve().is_relative_to(self.root.resolve()):
            raise ConfigError(f"{self.option}: {p} lies outside {self.root}")
        return p

    @property
    def spec_path(self) -> Path | None:
        return self.root / self.stage.spec_file if self.stage.spec_file else None

    def run_path(self, key: RunKey) -> Path:
        """The checkpoint file of ``key``."""
        key = {k: v for k, v in key.items() if k != CONTENT}
        name = self.stage.run_name(key) if self.stage.run_name else key_digest(key)[:24]
        if not _FILE_NAME.fullmatch(name) or ".." in name:
            raise ConfigError(f"{self.option}: '{name}' cannot name a checkpoint file")
        return self.path(RUNS, f"{name}.json")

    def finished_runs(self) -> int:
        runs = self.root / RUNS
        return len(list(runs.glob("*.json"))) if runs.is_dir() else 0

    @property
    def has_manifest(self) -> bool:
        return (self.root / MANIFEST).is_file()

    # ------------------------------------------------------------------ spec

    def stored_spec(self) -> dict[str, Any] | None:
        """The spec stored in the folder, None if there is none; a damaged one is a one-line error."""
        if self.spec_path is None or not self.spec_path.exists():
            return None
        spec = self.load(self.spec_path, self.stage.spec_hint)
        if not isinstance(spec, dict):
            raise ConfigError(f"{self.spec_path}: damaged checkpoint (a JSON {_type_name(spec)}, not an object); "
                              f"{self.stage.spec_hint}")
        return spec

    def finished(self, spec: Mapping[str, object], keys: Sequence[RunKey] = ()) -> bool:
        """Did the stage finish here with exactly ``spec``, every checkpoint of ``keys`` present?
        (The committed results hold no checkpoints, so a fresh clone recomputes every stage.)"""
        if not self.has_manifest or self.stored_spec() != _plain(spec):
            return False
        return all(self.run_path(k).is_file() for k in keys)

    def _check(self, spec: Mapping[str, object], keys: Sequence[RunKey], resume: bool, refuse_finished: bool) -> None:
        """Everything a resume must satisfy, read-only."""
        for name in (MANIFEST, LOCK_FILE, *([self.stage.spec_file] if self.stage.spec_file else [])):
            p = self.root / name  # a folder or a FIFO there would stop the run only after its work
            if os.path.lexists(p) and not (p.is_file() or p.is_symlink()):
                raise ConfigError(f"{p}: not a regular file (a folder or a FIFO?); remove it, or choose another --out")
        runs = self.root / RUNS
        for f in sorted(runs.glob("*.json")) if runs.is_dir() else []:  # a damaged one stops the run first
            self.load(f, self.stage.run_hint)
        old = self.stored_spec()
        if old is None:
            return
        if not resume:
            raise ConfigError(f"{self.root}: holds a {self.stage.name} already; pass --resume to continue it or "
                              "choose another --out")
        changes = spec_changes(old, _plain(spec))
        if changes:
            article = "an" if self.stage.name[0] in "aeiou" else "a"
            raise ConfigError(f"{self.root}: holds {article} {self.stage.name} with other settings "
                              f"({_listed(changes)}); {self.stage.rerun_hint}")
        if refuse_finished and self.has_manifest:
            raise ConfigError(f"{self.root}: {self.stage.name} already finished; pass --force to run it again")
        for k in keys:
            if self.run_path(k).exists():
                self.read(k)

    def open(
        self,
        spec: Mapping[str, object],
        keys: Sequence[RunKey] = (),
        *,
        force: bool = False,
        resume: bool = True,
        refuse_finished: bool = True,
        before_spec: Callable[[], None] | None = None,
        configs: tuple[Path | str, Path | str] | None = None,
    ) -> RunFolder:
        """Create the folder, or check that it holds this spec (a resume), and lock it.

        Without ``force``, every checkpoint must be readable, a stored spec must equal ``spec``
        (and, with ``resume`` False, must not exist), a finished folder is refused (unless
        ``refuse_finished`` is False), and the checkpoints of ``keys`` must be valid. With
        ``force`` the checkpoints and the manifest are deleted. The checks run before anything
        is written (a refused command leaves the folder as it was), and again under the lock.
        ``before_spec`` writes the stage's own marker files before the spec (so a folder stopped
        right after its spec is still recognised); ``configs`` (robot, scenario) are kept."""
        if not force:
            self._check(spec, keys, resume, refuse_finished)
        try:
            self.root.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"{self.option}: {self.root}: {exc.strerror or exc}") from None
        self._lock = _acquire(self.root, self.option)
        try:
            if not force:
                self._check(spec, keys, resume, refuse_finished)  # another command may have ended meanwhile
            else:
                runs = self.root / RUNS
                for f in runs.glob("*.json") if runs.is_dir() else []:
                    f.unlink()
                (self.root / MANIFEST).unlink(missing_ok=True)
            (self.root / RUNS).mkdir(exist_ok=True)
            if before_spec:
                before_spec()
            if self.spec_path is not None:
                write_json(self.spec_path, spec)
            if configs is not None:
                self.keep(*configs)
        except BaseException:
            self.close()
            raise
        return self

    def lock(self) -> RunFolder:
        """Only the lock (a folder whose stages keep their own specs)."""
        try:
            self.root.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"{self.option}: {self.root}: {exc.strerror or exc}") from None
        self._lock = _acquire(self.root, self.option)
        return self

    def close(self) -> None:
        if self._lock is not None:
            _release(self._lock)
            self._lock = None

    def __enter__(self) -> RunFolder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ checkpoints

    @staticmethod
    def load(path: Path, hint: str) -> Any:
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise ConfigError(f"{path}: damaged checkpoint (not JSON); {hint}") from None
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read ({exc.strerror or exc})") from None

    def check_record(self, path: Path, key: RunKey, record: Any, hint: str | None = None) -> dict[str, Any]:
        """``record`` is a run record of ``key``: a JSON object holding the key's values and the
        stage's fields; else a one-line error naming ``path`` and the way out (``hint``, default
        the stage's)."""
        hint = hint or self.stage.run_hint
        if not isinstance(record, dict):
            raise ConfigError(f"{path}: not a run record (a JSON {_type_name(record)}, not an object); {hint}")
        wrong = [k for k, v in key.items() if json.dumps(record.get(k)) != json.dumps(v)]
        if wrong == [CONTENT]:
            shown = ", ".join(f"{k} {json.dumps(v)}" for k, v in key.items() if k != CONTENT)
            raise ConfigError(f"{path}: holds a run of {shown} on other content (another movement, scene or "
                              f"parameters, or written by an older version); {hint}")
        if wrong:  # the key's values first: the content differs with them
            wrong = [k for k in wrong if k != CONTENT]
            found = ", ".join(f"{k} {json.dumps(record[k]) if k in record else '(none)'}" for k in wrong)
            wanted = ", ".join(f"{k} {json.dumps(key[k])}" for k in wrong)
            raise ConfigError(f"{path}: holds the run of {found}, not of {wanted}; {hint}")
        for name in self.stage.numbers:
            if not _is_number(record.get(name)):
                shown = json.dumps(record[name]) if name in record else "missing"
                raise ConfigError(f"{path}: {name} is {shown}, not a finite number; {hint}")
        for name in self.stage.flags:
            if not isinstance(record.get(name), bool):
                raise ConfigError(f"{path}: {name} is {json.dumps(record.get(name))}, not true or false; {hint}")
        for name in self.stage.objects:
            if not isinstance(record.get(name), dict):
                raise ConfigError(f"{path}: {name} is not a JSON object; {hint}")
        return record

    def read(self, key: RunKey) -> dict[str, Any]:
        """The checked record of ``key``."""
        path = self.run_path(key)
        return self.check_record(path, key, self.load(path, self.stage.run_hint))

    def records(self, keys: Iterable[RunKey]) -> list[dict[str, Any]]:
        return [self.read(k) for k in keys]

    def done(self, key: RunKey) -> bool:
        return self.run_path(key).exists()

    def write(self, key: RunKey, record: dict[str, Any]) -> None:
        """Checkpoint ``record`` under ``key`` (atomically); a record that a resume would refuse
        (a NaN metric, say) is a one-line error instead, and is not written."""
        path = self.run_path(key)
        write_json(path, self.check_record(path, key, _plain(record | {k: v for k, v in key.items() if k == CONTENT}),
                                           hint="the run was not checkpointed"))

    # ------------------------------------------------------------------ kept files, manifest

    def keep(self, robot: Path | str, scenario: Path | str, under: str | None = None) -> dict[str, str]:
        """Keep the resolved robot and scenario files (in ``under``, a safe name); their sha256."""
        return keep_configs(self.path(under) if under else self.root, robot, scenario)

    def write_manifest(self, config: dict[str, Any], seed: int | None = None, **extra: Any) -> None:
        write_json(self.root / MANIFEST, manifest(config, seed=seed, **extra))


# --------------------------------------------------------------------------- before any work

def check_out_dir(out: Path, kind: str, force: bool = False, must_be_empty: bool = False, option: str = "--out") -> None:
    """Before any work: ``out`` can hold this ``kind`` of run. It must be a folder (or not exist
    yet, with a writable parent); a folder of another kind of run is refused, even with --force
    (a folder holds one kind of run); a non-empty folder that holds no run (or, with
    ``must_be_empty``, any non-empty folder) is refused without --force."""
    try:
        if out.exists() and not out.is_dir():
            raise ConfigError(f"{option}: {out} is a file, not a folder")
        if out.is_dir():
            found = folder_kind(out)
            if found and found[0] != kind:
                article = "an" if found[0][0] in "aeiou" else "a"
                raise ConfigError(f"{option}: {out} holds {article} {found[0]} run ({found[1]}); choose another folder")
            visible = [p for p in out.iterdir() if not p.name.startswith(".")]
            if visible and not force and (must_be_empty or found is None):
                raise ConfigError(f"{option}: {out} is not empty; pass --force to write there anyway, or choose another folder")
        check_writable(out, option)
    except OSError as exc:
        raise ConfigError(f"{option}: {out}: {exc.strerror or exc}") from None
