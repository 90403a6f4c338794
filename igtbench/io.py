"""Writing results: atomic files, JSON, and the manifest every results folder carries."""

from __future__ import annotations

import contextlib
import json
import os
import platform
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from igtbench.config import ConfigError
from igtbench.defaults import REPO_ROOT

PACKAGES = ("igtbench", "casadi", "python-fcl", "numpy", "scipy", "pandas", "scikit-optimize", "pydantic", "typer")


_UMASK = os.umask(0)
os.umask(_UMASK)


def write_atomic(path: Path | str, data: str | bytes) -> None:
    """Write a file atomically (temporary file in the same folder + rename). An OS error (a full
    disk, a folder without write permission) names ``path``, the file that was being written."""
    path = Path(path)
    with named_os_errors(path):
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data.encode("utf-8") if isinstance(data, str) else data)
            os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp creates 0600; give the file the usual mode
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise


@contextlib.contextmanager
def named_os_errors(path: Path | str) -> Iterator[None]:
    """An OSError in the block names ``path`` (ENOSPC from a write names no file by itself)."""
    try:
        yield
    except OSError as exc:
        if exc.filename is not None and str(exc.filename) == str(path):
            raise
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc


def jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return float(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(path: Path | str, obj: Any) -> None:
    write_atomic(path, json.dumps(jsonable(obj), indent=2, sort_keys=False) + "\n")


def git_commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=Path(__file__).resolve().parent, capture_output=True, text=True, timeout=5
        )
        if out.returncode != 0:
            return None
        # "-dirty" when tracked source differs from HEAD; the committed results/ folders are
        # outputs (being rewritten by this very run), not source, so they do not count.
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", ".", ":(exclude)results"], cwd=REPO_ROOT,
            capture_output=True, text=True, timeout=5,
        ).stdout.strip()
        return out.stdout.strip() + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return None


def cpu_model() -> str:
    """The CPU's model name (Linux's /proc/cpuinfo), else what the platform reports: benchmarks
    print it, and the golden file records it (its 1e-12 holds on the CPU it was made on)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def package_versions() -> dict[str, str]:
    versions = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def manifest(config: dict[str, Any], seed: int | None = None, **extra: Any) -> dict[str, Any]:
    """What reproduces a results folder: resolved config, command, seed, commit, versions."""
    return {
        "command": " ".join(["igtbench", *sys.argv[1:]]),
        "seed": seed,
        "git_commit": git_commit(),
        "versions": package_versions(),
        "platform": platform.platform(),
        "config": config,
        **extra,
    }


# --------------------------------------------------------------------------- output files


def check_writable(path: Path, option: str) -> None:
    """``path`` (a folder, existing or not) can be created or written in: its nearest existing
    ancestor is a writable folder."""
    base = path.absolute()
    while not base.exists():
        base = base.parent
    if not base.is_dir() or not os.access(base, os.W_OK | os.X_OK):
        raise ConfigError(f"{option}: cannot write in {base}")


def check_out_file(out: Path, suffixes: tuple[str, ...], option: str = "--out") -> None:
    """Before any work: ``out`` is a file name with one of ``suffixes`` in a writable place."""
    try:
        if out.suffix.lower() not in suffixes:
            raise ConfigError(f"{option}: expected a {' or '.join(suffixes)} file, got '{out}'")
        if out.is_dir():
            raise ConfigError(f"{option}: {out} is a folder, not a file")
        check_writable(out.parent, option)
    except OSError as exc:
        raise ConfigError(f"{option}: {out}: {exc.strerror or exc}") from None


KEPT_ROBOT, KEPT_SCENARIO = "robot.yaml", "scenario.yaml"


def keep_configs(folder: Path, robot: Path | str, scenario: Path | str) -> dict[str, str]:
    """Copy the resolved robot and scenario files (``extends`` followed) into a run folder, so the
    folder can be replayed and rerun after the configs have moved on; return their sha256 (of the
    resolved content, as :func:`igtbench.config.config_digest`)."""
    from igtbench.config import config_digest, dump_yaml, read_config

    folder.mkdir(parents=True, exist_ok=True)
    digests = {}
    for name, path in ((KEPT_ROBOT, robot), (KEPT_SCENARIO, scenario)):
        header = f"# resolved copy of {_shown(Path(path))} (sha256 {config_digest(path)}), kept with the run\n"
        write_atomic(folder / name, header + dump_yaml(read_config(path)))
        digests[name.removesuffix(".yaml") + "_sha256"] = config_digest(path)
    return digests


def portable_path(path: Path | str) -> str:
    """A file path for a spec that workers read and results keep: relative to the working folder
    when the file is under it (no machine's absolute path in committed results; the worker
    processes share that folder), else absolute."""
    resolved = Path(path).resolve()
    try:
        return str(resolved.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(resolved)


def _shown(path: Path) -> str:
    """A config path as results show it: relative to the repository for the shipped configs (no
    machine's absolute paths in committed results), else as given."""
    from igtbench.defaults import CONFIG_DIR

    try:
        return str(path.resolve().relative_to(CONFIG_DIR.parent))
    except ValueError:
        return str(path)


def kept_configs(folder: Path) -> tuple[Path | None, Path | None]:
    """The robot and scenario copies a run folder keeps (None where it keeps none)."""
    robot, scenario = folder / KEPT_ROBOT, folder / KEPT_SCENARIO
    return (robot if robot.is_file() else None), (scenario if scenario.is_file() else None)
