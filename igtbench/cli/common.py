"""What every command shares: the Typer app, its console, and the helpers that check options
(the options themselves: :mod:`igtbench.cli.options`)."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
import typer
from pydantic import BaseModel
from rich.console import Console

from igtbench.config import ConfigError, validated

if TYPE_CHECKING:
    from igtbench.model.world import World
    from igtbench.sim.movements import MovementSet

ModelT = TypeVar("ModelT", bound=BaseModel)

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="MPC collision avoidance with predicted closest points (C-arm benchmark).")
robot_app = typer.Typer(no_args_is_help=True, help="Inspect the robot model and scenario.")
app.add_typer(robot_app, name="robot")
console = Console()


def parse_q(text: str | None, n: int, default: np.ndarray) -> np.ndarray:
    if text is None:
        return default
    try:
        q = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ConfigError(f"--q: expected {n} comma-separated numbers, got '{text}'") from None
    if q.shape != (n,):
        raise ConfigError(f"--q: expected {n} comma-separated numbers, got {q.size}")
    return q


def check_jobs(jobs: int, executor: str = "local", scheduler: str | None = None) -> None:
    """The worker options, before any work: a --scheduler needs --executor dask and must answer."""
    from igtbench.experiments.parallel import EXECUTORS

    if jobs < 0:
        raise ConfigError(f"--jobs: must be >= 0, got {jobs}")
    if jobs > 256:
        raise ConfigError(f"--jobs: at most 256 worker processes, got {jobs}")
    if executor not in EXECUTORS:
        raise ConfigError(f"--executor: must be one of {', '.join(EXECUTORS)}, got '{executor}'")
    if scheduler is not None and executor != "dask":
        raise ConfigError(f"--scheduler: only used with --executor dask (the executor is '{executor}')")
    if scheduler is not None:
        check_scheduler(scheduler)


SCHEDULER_TIMEOUT_S = 5.0


def check_scheduler(address: str) -> None:
    """A Dask scheduler's address answers (a TCP connection), before any file is written."""
    import socket
    from urllib.parse import urlsplit

    url = urlsplit(address if "://" in address else f"tcp://{address}")
    if url.scheme not in ("tcp", "tls"):
        return  # another transport (inproc, ucx): Dask checks it when it connects
    try:
        host, port = url.hostname, url.port
    except ValueError:
        host, port = None, None
    if not host or port is None:
        raise ConfigError(f"--scheduler: expected tcp://HOST:PORT, got '{address}'")
    try:
        with socket.create_connection((host, port), timeout=SCHEDULER_TIMEOUT_S):
            pass
    except OSError as exc:
        raise ConfigError(f"--scheduler: cannot connect to '{address}' ({exc.strerror or exc})") from None


def check_family_options(family: Path | None, scenes: int, scene_seed: int, robot: Path | None,
                         scenario: Path | None) -> Any:
    """The scene set of --family, --scenes and --scene-seed (None without --family); the family
    names its robot and base scene, so --robot and --scenario are refused beside it."""
    from igtbench.experiments.scene_sets import SceneSet
    from igtbench.limits import MAX_SEED

    if family is None:
        return None
    for name, value in (("--robot", robot), ("--scenario", scenario)):
        if value is not None:
            raise ConfigError(f"{name}: not used with --family (the family names its robot and base scene)")
    if not family.is_file():
        raise ConfigError(f"--family: {family}: file not found")
    if not 1 <= scenes <= 1000:
        raise ConfigError(f"--scenes: must be in [1, 1000], got {scenes}")
    if not 0 <= scene_seed <= MAX_SEED:
        raise ConfigError(f"--scene-seed: must be in [0, {MAX_SEED}], got {scene_seed}")
    return SceneSet(str(family), scenes, scene_seed)


def check_movement_options(movements: Path | None, count: int | None, seed: int | None) -> None:
    """--count and --seed generate a set; with --movements (a set from a file) they would be ignored."""
    given = [name for name, value in (("--count", count), ("--seed", seed)) if value is not None]
    if movements is not None and given:
        raise ConfigError(f"{given[0]}: not used with --movements (the file gives the movements); give one or the other")


@contextlib.contextmanager
def progress(label: str, total: int, completed: int = 0) -> Iterator[Callable[[str], None]]:
    """A progress bar over runs; yields the function to call, with a line about it, as each run finishes."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    with Progress(TextColumn(f"[bold]{label}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  TimeRemainingColumn(), TextColumn("{task.fields[last]}"), console=console) as bar:
        task = bar.add_task(label, total=total, completed=completed, last="")
        yield lambda text: bar.update(task, advance=1, last=text)


def check_segments(mset: MovementSet, sample_times_s: dict[str, float], source: str) -> None:
    """Every step input must last at least one sample of every controller (name -> its ts_s)."""
    for name, ts in sample_times_s.items():
        if mset.settings.segment_duration_s < ts:
            raise ConfigError(f"{source}: settings.segment_duration_s: {mset.settings.segment_duration_s:g} s is shorter "
                              f"than the {name} controller's sample time ts_s = {ts:g} s")


# Config fields set by command-line options whose names differ from the field's.
OPTION_NAMES = {"n_initial_points": "--initial-points", "segment_duration_s": "--segment-s",
                "speed_max_rad_s": "--speed-max"}


def options_of(given: dict) -> dict[str, str]:
    """The command-line option of each config field in ``given``."""
    return {field: OPTION_NAMES.get(field, "--" + field.replace("_", "-")) for field in given}


def with_options(cfg: ModelT, **options: object) -> ModelT:
    """``cfg`` (a config model) with the given command-line values (None: not given), validated."""
    given = {k: v for k, v in options.items() if v is not None}
    if not given:
        return cfg
    return validated(type(cfg), cfg.model_dump() | given, type(cfg).__name__, options_of(given))


def load_plugin_files(plugins: list[Path] | None) -> None:
    """Import every ``--plugin`` file, which registers what it offers (one-line errors)."""
    from igtbench.control.registry import load_plugins

    load_plugins([str(p) for p in plugins or []])


def check_plugin_builds(world: World, params: dict[str, BaseModel]) -> None:
    """Before any work: every plug-in controller among ``params`` (name -> parameters) builds on
    ``world`` and takes a finite first step (:func:`igtbench.control.registry.check_plugin_build`)."""
    from igtbench.control.registry import check_plugin_build

    for name, prm in params.items():
        check_plugin_build(name, world, prm)


def controller_params(controllers: list[str] | None, params: list[str] | None,
                      files: dict[str, Path | None] | None = None) -> dict[str, Any]:
    """The parameters of each controller to run and compare: ``--controller`` names (default the
    paper's two; Table III needs the reference and another), ``--params NAME=FILE`` (and
    ``files``, the per-controller options such as ``--baseline-params``), else each controller's
    defaults."""
    from igtbench.control.registry import BUILT_IN, check_names, entry
    from igtbench.experiments.stats import REFERENCE

    names = check_names(controllers or list(BUILT_IN), "--controller")
    if REFERENCE not in names or len(names) < 2:
        raise ConfigError(f"--controller: Table III compares every controller with the {REFERENCE}: "
                          "run it and at least one other")
    chosen: dict[str, Path] = {k: v for k, v in (files or {}).items() if v is not None}
    for item in params or []:
        name, sep, path = item.partition("=")
        if not sep or not name or not path:
            raise ConfigError(f"--params: expected NAME=FILE.yaml, got '{item}'")
        if name in chosen:
            raise ConfigError(f"--params: parameters of '{name}' given twice")
        chosen[name] = Path(path)
    extra = sorted(set(chosen) - set(names))
    if extra:
        raise ConfigError(f"--params: {', '.join(extra)} is not among the controllers run ({', '.join(names)})")
    return {c: entry(c).params(chosen.get(c)) for c in names}
