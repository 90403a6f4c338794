"""Bayesian optimisation of (N, S, eps_ub) with scikit-optimize (Table II), checkpointed.

Each call evaluates one parameter set on all tuning movements (in parallel) and is appended to
``DIR/calls.jsonl`` the moment it finishes. Resuming replays the recorded calls through a fresh
optimiser with the same random state, asking again before each tell so the optimiser's random
stream is exactly where an uninterrupted tune would have it; the replayed asks are checked
against the record. Only computation time (t_c) is not reproducible between runs; give it weight
0 in the metrics config for a tune whose every number repeats.

Two objectives: ``paper`` (Table II) is the mean Table I cost over the tuning movements on one
scene; ``safe`` (:class:`SafeObjective`) is the same cost over the movements on every scene of a
tuning set, subject to an exact upper confidence bound on the rate of runs that collided or
breached their margin.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal, NotRequired

import numpy as np
import pandas as pd
import yaml
from pydantic import Field, ValidationError, model_validator

from igtbench.config import ConfigError, StrictModel, config_digest, load_model, validation_message
from igtbench.control.controllers import ControllerParams
from igtbench.control.registry import PluginDigests, add_plugin_digests, entry, names
from igtbench.defaults import CONFIG_DIR
from igtbench.experiments.margins import check_start_outside_margins, margin_of
from igtbench.experiments.metrics import MetricsConfig, metric_names, weighted_cost
from igtbench.experiments.parallel import Runner
from igtbench.experiments.task import RunTask
from igtbench.experiments.tune_summary import SafeOutcome, TunedParams, TuneSummary
from igtbench.folder import RunFolder, Stage
from igtbench.io import CommandSettings, named_os_errors, write_atomic
from igtbench.limits import at_most
from igtbench.model.specs import DEFAULT_ROBOT, DEFAULT_SCENARIO
from igtbench.model.world import load_world
from igtbench.sim.simulator import source_from_json

if TYPE_CHECKING:
    from igtbench.experiments.scene_sets import SceneSetJSON, StageInputsJSON
    from igtbench.sim.simulator import SourceJSON

DEFAULT_TUNING_CONFIG = CONFIG_DIR / "tuning.yaml"
PARAM_NAMES = ("N", "S", "eps_ub")
# A tune's checkpoint is its call log, calls.jsonl (replayed on --resume), not per-run files.
TUNE = Stage("tune", "tune.json", ("tune.json", "calls.jsonl"), precedence=20,
             rerun_hint="--resume needs the same command and the same files",
             spec_hint="delete the tune folder to start again")


class Bounds(StrictModel):
    low: float
    high: float

    @model_validator(mode="after")
    def _ordered(self) -> Bounds:
        if not 0.0 < self.low <= self.high:
            raise ValueError("need 0 < low <= high")
        return self

    @property
    def fixed(self) -> bool:
        """low == high: the parameter is held at that value and is not searched."""
        return self.low == self.high


class SearchSpace(StrictModel):
    N: Bounds
    S: Bounds
    eps_ub: Bounds


class TuningConfig(StrictModel):
    calls: Annotated[int, Field(ge=1), at_most("MAX_TUNING_CALLS")] = 40
    n_initial_points: Annotated[int, Field(ge=1), at_most("MAX_TUNING_CALLS")] = 10
    acq_func: Literal["EI", "PI", "LCB", "gp_hedge"] = "EI"
    random_state: Annotated[int, Field(ge=0), at_most("MAX_RANDOM_STATE")] = 0
    search: SearchSpace
    initial_points: dict[str, list[tuple[float, float, float]]] = Field(default_factory=dict)
    fixed: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _valid(self) -> TuningConfig:
        n = self.search.N
        if n.low != int(n.low) or n.high != int(n.high):
            raise ValueError(f"search.N: the horizon bounds must be whole numbers, got [{n.low:g}, {n.high:g}]")
        unknown = set(self.fixed) - set(ControllerParams.model_fields)
        if unknown:
            raise ValueError(f"fixed: unknown parameter(s) {', '.join(sorted(unknown))} "
                             f"(keys of ControllerParams: {', '.join(ControllerParams.model_fields)})")
        for corner in ((n.low, self.search.S.low, self.search.eps_ub.low), (n.high, self.search.S.high, self.search.eps_ub.high)):
            values = dict(self.fixed) | {"N": int(corner[0]), "S": corner[1], "eps_ub": corner[2]}
            try:
                ControllerParams.model_validate(values)
            except ValidationError as err:
                raise ValueError(f"search: N, S, eps_ub = {corner[0]:g}, {corner[1]:g}, {corner[2]:g} with fixed "
                                 f"{dict(self.fixed)} is not a valid parameter set "
                                 f"({validation_message(err, 'parameters')})") from None
        bad = set(self.initial_points) - set(names())
        if bad:
            raise ValueError(f"initial_points: unknown controller(s) {', '.join(sorted(bad))} (known: {', '.join(names())})")
        if all(getattr(self.search, n).fixed for n in PARAM_NAMES):
            raise ValueError("search: N, S and eps_ub are all fixed (low == high); nothing is left to tune")
        clash = set(self.fixed) & set(PARAM_NAMES)
        if clash:
            raise ValueError(f"fixed: {', '.join(sorted(clash))} are tuned and cannot be fixed")
        for ctrl, points in self.initial_points.items():
            for p in points:
                for name, v in zip(PARAM_NAMES, p, strict=False):
                    b = getattr(self.search, name)
                    if not b.low <= v <= b.high:
                        raise ValueError(f"initial_points.{ctrl}: {name} = {v} is outside [{b.low}, {b.high}]")
        return self


def load_tuning_config(path: Path | str | None = None) -> TuningConfig:
    return load_model(TuningConfig, path or DEFAULT_TUNING_CONFIG)


def _space(cfg: TuningConfig) -> list[Any]:
    """The searched dimensions: those of N, S and eps_ub whose bounds differ (a fixed one, low ==
    high, is not searched; :func:`_full` puts it back)."""
    from skopt.space import Integer, Real

    s = cfg.search
    dims = {"N": lambda: Integer(int(s.N.low), int(s.N.high), name="N"),
            "S": lambda: Real(s.S.low, s.S.high, prior="log-uniform", name="S"),
            "eps_ub": lambda: Real(s.eps_ub.low, s.eps_ub.high, prior="log-uniform", name="eps_ub")}
    return [dims[n]() for n in PARAM_NAMES if not getattr(s, n).fixed]


def _full(cfg: TuningConfig, searched: list[Any]) -> list[Any]:
    """(N, S, eps_ub) from a point of the searched dimensions."""
    it = iter(searched)
    return [getattr(cfg.search, n).low if getattr(cfg.search, n).fixed else next(it) for n in PARAM_NAMES]


def _searched(cfg: TuningConfig, x: list[Any]) -> list[Any]:
    """The searched dimensions of (N, S, eps_ub)."""
    return [v for n, v in zip(PARAM_NAMES, x, strict=True) if not getattr(cfg.search, n).fixed]


def _plain(x: list[Any]) -> list[float | int]:
    """skopt returns numpy scalars; cast them before they reach YAML or JSON."""
    return [int(x[0]), float(x[1]), float(x[2])]


def check_tunable(controller: str) -> None:
    """Table II's search needs N, S and eps_ub: a controller without them is a one-line error."""
    if not entry(controller).tunable:
        raise ConfigError(f"controller '{controller}' has no N, S and eps_ub to tune "
                          f"(its parameters are {entry(controller).params_model.__name__})")


def params_for(x: list[float | int], fixed: dict[str, Any], controller: str = "baseline") -> ControllerParams:
    """``controller``'s parameters at the search point ``x`` (N, S, eps_ub) with the fixed ones."""
    values = dict(fixed) | dict(zip(PARAM_NAMES, _plain(x), strict=True))
    return entry(controller).params_with(values)


OBJECTIVES = ("paper", "safe")
SAFE_COLUMNS = ("runs", "events", "event_ucb", "feasible", "table_i_cost")


@dataclass(frozen=True)
class SafeCall:
    """A safe-objective call: its runs, events (collision or breach), their bound, whether the
    bound is met, and its Table I cost (its ``cost`` is the penalised one)."""

    runs: int
    events: int
    event_ucb: float
    feasible: bool
    table_i_cost: float


CallLine = dict[str, float | int | bool]  # a line of calls.jsonl: call, N, S, eps_ub, the means, counts, cost


@dataclass(frozen=True)
class TuneCall:
    """One objective call: N, S and eps_ub, each metric's mean over the runs, the counts and the
    cost. A line of ``calls.jsonl`` (:meth:`to_json`, :meth:`from_json`) and a row of history.csv."""

    call: int
    N: int
    S: float
    eps_ub: float
    means: Mapping[str, float]  # metric of Table I -> its mean over the call's runs
    collisions: int
    qp_failures: int
    qp_fallbacks: int
    min_distance_m: float
    cost: float
    wall_time_s: float
    safe: SafeCall | None = None  # None: the paper's objective

    @property
    def x(self) -> list[float | int]:
        return [self.N, self.S, self.eps_ub]

    def to_json(self) -> CallLine:
        """The line of calls.jsonl (a safe call's outcome after its cost)."""
        line: CallLine = {"call": self.call, "N": self.N, "S": self.S, "eps_ub": self.eps_ub, **self.means,
                                "collisions": self.collisions, "qp_failures": self.qp_failures,
                                "qp_fallbacks": self.qp_fallbacks, "min_distance_m": self.min_distance_m, "cost": self.cost}
        return line | ({} if self.safe is None else vars(self.safe)) | {"wall_time_s": self.wall_time_s}

    @classmethod
    def from_json(cls, line: CallLine) -> TuneCall:
        """The call of a line of calls.jsonl; KeyError, TypeError or ValueError if it is none."""
        safe = None if "events" not in line else SafeCall(
            int(line["runs"]), int(line["events"]), float(line["event_ucb"]), bool(line["feasible"]),
            float(line["table_i_cost"]))
        return cls(int(line["call"]), int(line["N"]), float(line["S"]), float(line["eps_ub"]),
                   {m: float(line[m]) for m in metric_names() if m in line}, int(line["collisions"]), int(line["qp_failures"]),
                   int(line["qp_fallbacks"]), float(line["min_distance_m"]), float(line["cost"]),
                   float(line["wall_time_s"]), safe)


@dataclass(frozen=True)
class SafeObjective:
    """The Table I cost subject to ``ucb <= max_rate``, where ucb is the exact (Clopper-Pearson)
    one-sided upper confidence bound at ``level`` on the rate of runs that collided or breached
    their margin (minimum distance below d_lb by more than the breach tolerance). A call that
    misses it costs ``penalty + 100 (ucb - max_rate) + its Table I cost``: above every feasible
    call whose cost is below ``penalty`` (a feasible call at or above it ends the tune), and
    graded, so the optimiser is led back to the feasible region."""

    max_rate: float = 0.10
    level: float = 0.95
    penalty: float = 100.0

    def __post_init__(self) -> None:
        if not 0.0 < self.max_rate < 1.0:
            raise ConfigError(f"--max-rate: must lie in (0, 1), got {self.max_rate:g}")
        if not 0.5 <= self.level < 1.0:
            raise ConfigError(f"--level: must lie in [0.5, 1), got {self.level:g}")

    def upper(self, events: int, runs: int) -> float:
        """The one-sided upper bound at ``level`` on the event rate."""
        from igtbench.experiments.stats import clopper_pearson

        return clopper_pearson(events, runs, 2.0 * self.level - 1.0)[1]

    def most_events(self, runs: int) -> int:
        """The most events in ``runs`` that still meet the bound (-1: none does)."""
        return max((k for k in range(runs + 1) if self.upper(k, runs) <= self.max_rate), default=-1)

    def cost(self, table_i: float, events: int, runs: int) -> tuple[float, float, bool]:
        """(the call's cost, the bound, whether it is met)."""
        ucb = self.upper(events, runs)
        feasible = ucb <= self.max_rate
        if feasible and table_i >= self.penalty:
            raise ConfigError(f"safe objective: a feasible call costs {table_i:.4g}, at or above the penalty "
                              f"{self.penalty:g} of an infeasible one; raise the penalty")
        return (table_i if feasible else self.penalty + 100.0 * (ucb - self.max_rate) + table_i), ucb, feasible


class TuneSpec(PluginDigests):
    """What must match for a tune's resume to be valid (DIR's spec; more calls may be asked for).
    A tune of the paper's objective on one scene keeps the spec it always had: no objective,
    safe or scenes."""

    controller: str
    config: dict[str, Any]  # the TuningConfig's dump, without its calls
    metrics: dict[str, Any]  # the MetricsConfig's dump
    movements: list[SourceJSON]
    robot: str | None
    scenario: str | None
    robot_sha256: str
    scenario_sha256: str
    objective: NotRequired[str]
    safe: NotRequired[dict[str, float] | None]
    scenes_sha256: NotRequired[list[str]]


@dataclass
class TuneSetup:
    controller: str
    config: TuningConfig
    metrics: MetricsConfig
    movements: list[SourceJSON]
    robot: str | None = None
    scenario: str | None = None
    scenes: list[str] | None = None  # the tuning scenes' scenario files (every movement on each); None: ``scenario``
    safe: SafeObjective | None = None  # None: the paper's objective
    scene_sets: list[SceneSetJSON] | None = None  # how the scenes were drawn (for the manifest)

    def __post_init__(self) -> None:
        check_tunable(self.controller)
        if self.scenes is not None and not self.scenes:
            raise ConfigError("tune: the list of tuning scenes is empty")

    @property
    def objective(self) -> str:
        return "paper" if self.safe is None else "safe"

    def scenario_files(self) -> list[str | None]:
        return list(self.scenes) if self.scenes is not None else [self.scenario]

    def identity(self) -> TuneSpec:
        """What must match for a resume to be valid (more calls may be asked for)."""
        ident: TuneSpec = {
            "controller": self.controller, "config": self.config.model_dump(exclude={"calls"}),
            "metrics": self.metrics.model_dump(),
            "movements": self.movements, "robot": self.robot, "scenario": self.scenario,
            "robot_sha256": config_digest(self.robot or DEFAULT_ROBOT),
            "scenario_sha256": config_digest(self.scenario or DEFAULT_SCENARIO),
        }
        if self.safe is not None or self.scenes is not None:  # a paper tune keeps the identity it always had
            ident["objective"] = self.objective
            ident["safe"] = None if self.safe is None else vars(self.safe)
            ident["scenes_sha256"] = [config_digest(f or DEFAULT_SCENARIO) for f in self.scenario_files()]
        add_plugin_digests(ident)
        return json.loads(json.dumps(ident))

    def stage_inputs(self, movement_seed: int | None) -> StageInputsJSON:
        """The scenes (by content) and the movement seed this tune used (the manifest's stage_inputs)."""
        from igtbench.experiments.scene_sets import StageInputs

        files = [f or str(DEFAULT_SCENARIO) for f in self.scenario_files()]
        return StageInputs.of_files(f"tune {self.controller} ({self.objective} objective)", files, movement_seed,
                                    self.scene_sets).to_json()


def evaluate_params(setup: TuneSetup, x: list[Any], runner: Runner, call: int) -> TuneCall:
    """Objective call number ``call``: all tuning movements (on every tuning scene) with parameters
    x; mean metrics and cost (the safe objective's: with the runs, events, their bound and whether
    it is met)."""
    from igtbench.experiments.stats import BREACH_TOL_M

    params = params_for(x, setup.config.fixed, setup.controller)
    tasks = [RunTask(setup.controller, params, source_from_json(m), setup.robot, scene, setup.metrics.d_min_m)
             for scene in setup.scenario_files() for m in setup.movements]
    t0 = time.time()
    results = [r.metrics for r in runner.run(tasks)]
    costs = [weighted_cost(r, setup.metrics) for r in results]
    n, s, eps_ub = _plain(x)
    cost, safe = float(np.mean(costs)), None
    if setup.safe is not None:
        d_lb = margin_of(params) or 0.0
        events = int(sum(bool(r["collided"]) or r["min_distance_m"] < d_lb - BREACH_TOL_M for r in results))
        table_i, (cost, ucb, feasible) = cost, setup.safe.cost(cost, events, len(results))
        safe = SafeCall(len(results), events, ucb, feasible, table_i)
    return TuneCall(call, int(n), float(s), float(eps_ub), {m: float(np.mean([r[m] for r in results])) for m in metric_names()},
                    int(sum(bool(r["collided"]) for r in results)), int(sum(int(r["qp_failures"]) for r in results)),
                    int(sum(int(r["qp_fallbacks"]) for r in results)), float(min(r["min_distance_m"] for r in results)),
                    cost, time.time() - t0, safe)


def _read_calls(path: Path) -> list[TuneCall]:
    """The finished calls. Only the last line may be cut (a kill while it was written: that call
    is redone); a damaged line before it is refused, as dropping it would drop every later call."""
    if not path.exists():
        return []
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: damaged (not UTF-8 text); delete the tune folder to start again") from None
    rows: list[TuneCall] = []
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
            if not isinstance(row, dict) or not {"call", "cost", *PARAM_NAMES} <= set(row):
                raise ValueError
        except ValueError:
            if n == len(lines):
                break  # a line cut by a kill: the call is redone
            raise ConfigError(f"{path}: line {n} is damaged (later calls follow it); repair or delete that line, "
                              f"or delete the tune folder to start again") from None
        bad = [k for k in ("cost", *PARAM_NAMES) if not _finite(row[k])]
        if row["call"] != len(rows) or bad:
            what = f"call {row['call']!r}, expected {len(rows)}" if row["call"] != len(rows) else \
                f"{bad[0]} is {json.dumps(row[bad[0]])}, not a finite number"
            raise ConfigError(f"{path}: line {n} is not the record of call {len(rows)} ({what}); repair or delete "
                              "that line and the ones after it, or delete the tune folder to start again")
        try:
            rows.append(TuneCall.from_json(row))
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{path}: line {n} is not a complete call record ({type(exc).__name__}: {exc}); "
                              "delete the tune folder to start again") from None
    return rows


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _append_call(path: Path, row: CallLine) -> None:
    with named_os_errors(path):  # appended without following a link (O_NOFOLLOW)
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o666)
    with named_os_errors(path), os.fdopen(fd, "a", encoding="utf-8") as fh:
        fh.write(json.dumps(row) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def prepare_tune_dir(out_dir: Path, setup: TuneSetup, resume: bool) -> tuple[RunFolder, list[TuneCall]]:
    """Create DIR or check it for a resume, and lock it; return it and the calls already finished."""
    calls_file = out_dir / "calls.jsonl"
    _read_calls(calls_file)  # a damaged log is refused before anything is written
    folder = RunFolder(TUNE, out_dir)
    resuming = folder.stored_spec() is not None
    folder.open(setup.identity(), resume=resume, refuse_finished=False,
                configs=None if resuming else (setup.robot or DEFAULT_ROBOT, setup.scenario or DEFAULT_SCENARIO))
    try:
        done = _read_calls(calls_file)  # again, under the lock
    except BaseException:
        folder.close()
        raise
    # Rewrite the call log without a trailing partial line (empty for a new tune).
    write_atomic(calls_file, "".join(json.dumps(c.to_json()) + "\n" for c in done) if resuming else "")
    return folder, (done if resuming else [])


CLEARANCE_SHARE = 0.95  # a default search's eps_ub bound above the start clearance is lowered to this share of it


def fit_to_clearance(cfg: TuningConfig, clearance_m: float,
                     controllers: list[str] | None = None) -> tuple[TuningConfig, str | None]:
    """The search with its upper eps_ub bound lowered to ``CLEARANCE_SHARE`` of the scene's start
    clearance where it lies above the clearance (the shipped bound, 0.15 m, is the C-arm scenes'; an arm's scene
    may start closer), or to the largest initial point of the ``controllers`` tuned (default: all)
    where that lies between the two, and a line saying so. Unchanged otherwise, and unchanged
    when an initial point lies at or above the clearance (the start-margin check then names it)."""
    bounds = cfg.search.eps_ub
    cap = CLEARANCE_SHARE * clearance_m
    if bounds.high <= clearance_m or bounds.low > cap:
        return cfg, None
    tuned = cfg.initial_points if controllers is None else {c: cfg.initial_points.get(c, []) for c in controllers}
    highest = max((p[2] for pts in tuned.values() for p in pts), default=0.0)
    if highest >= clearance_m:
        return cfg, None  # an initial point inside the start's margin: the start-margin check refuses it in one line
    cap = max(cap, highest)
    search = cfg.search.model_copy(update={"eps_ub": bounds.model_copy(update={"high": cap})})
    return cfg.model_copy(update={"search": search}), (
        f"eps_ub's search bound {bounds.high:g} m lies above the scene's start clearance {clearance_m:.4g} m: "
        f"searching up to {cap:.4g} m ({CLEARANCE_SHARE:g} of it)")


def search_margins(cfg: TuningConfig, controller: str) -> dict[str, float | None]:
    """The largest margin d_lb a tune of ``controller`` can try: at the search's upper eps_ub
    bound (d_lb = eps_ub unless the fixed parameters set d_lb), and at each initial point."""
    points = {f"{controller} at the search bound eps_ub = {cfg.search.eps_ub.high:g}":
              [cfg.search.N.low, cfg.search.S.low, cfg.search.eps_ub.high]}
    points |= {f"{controller}'s initial point {list(p)}": list(p) for p in cfg.initial_points.get(controller, [])}
    return {name: margin_of(params_for(x, cfg.fixed, controller)) for name, x in points.items()}


def tune(
    setup: TuneSetup,
    out_dir: Path,
    resume: bool = False,
    runner: Runner | None = None,
    on_call: Callable[[int, TuneCall, bool], None] | None = None,
    seed: int | None = None,
    config: CommandSettings | None = None,
) -> pd.DataFrame:
    """The tuning stage: run (or finish) the tune in ``out_dir``; write history.csv, best.yaml,
    convergence.png and the manifest (``seed`` of the movements, ``config`` adds to it)."""
    started = time.time()
    for scene in setup.scenario_files():
        check_start_outside_margins(load_world(setup.robot, scene), search_margins(setup.config, setup.controller),
                                    "tune" if setup.scenes is None else f"tune: scene {Path(str(scene)).stem}")
    folder, done = prepare_tune_dir(out_dir, setup, resume)
    with folder:
        return _run_calls(folder, setup, done, runner or Runner(), on_call, started, seed, config)


def _run_calls(folder: RunFolder, setup: TuneSetup, done: list[TuneCall], runner: Runner,
               on_call: Callable[[int, TuneCall, bool], None] | None, started: float, seed: int | None,
               config: CommandSettings | None) -> pd.DataFrame:
    """Replay the finished calls, run the others, write the outputs and the manifest."""
    from skopt import Optimizer

    out_dir, cfg = folder.root, setup.config
    if len(done) > cfg.calls:
        raise ConfigError(f"{out_dir}: holds {len(done)} calls, more than --calls {cfg.calls}")
    opt = Optimizer(_space(cfg), base_estimator="GP", n_initial_points=cfg.n_initial_points,
                    acq_func=cfg.acq_func, random_state=cfg.random_state)
    initial = cfg.initial_points.get(setup.controller, [])
    calls: list[TuneCall] = []
    for i in range(cfg.calls):
        x = _plain(list(initial[i]) if i < len(initial) else _full(cfg, opt.ask()))
        if i < len(done):
            call = done[i]
            if not np.allclose(call.x, x, rtol=1e-9, atol=0.0):
                raise ConfigError(f"{out_dir}: call {i} of the record does not match the optimiser's replay")
            replayed = True
        else:
            call = evaluate_params(setup, x, runner, i)
            _append_call(out_dir / "calls.jsonl", call.to_json())
            replayed = False
        opt.tell(_searched(cfg, x), call.cost)
        calls.append(call)
        write_outputs(out_dir, calls, setup)
        if on_call:
            on_call(i, call, replayed)
    frame = pd.DataFrame([c.to_json() for c in calls])
    objective_figure(opt, out_dir / "objective.png", setup.controller)
    folder.write_manifest(
        {"controller": setup.controller, "tuning": cfg.model_dump(), "metrics": setup.metrics.model_dump(),
         "robot": setup.robot, "scenario": setup.scenario, "objective": setup.objective,
         "safe": None if setup.safe is None else vars(setup.safe), "stage_inputs": setup.stage_inputs(seed)}
        | (config or {}),
        seed=seed, wall_time_s=time.time() - started, **runner.describe(),
        summary=tuning_summary(frame, cfg, setup.controller).to_json())
    return frame


def history_frame(calls: list[TuneCall]) -> pd.DataFrame:
    """history.csv: one row per call (a safe tune's also with its runs, events, bound, feasibility
    and Table I cost)."""
    safe = list(SAFE_COLUMNS) if calls and calls[0].safe is not None else []
    cols = ["call", *PARAM_NAMES, *metric_names(), "collisions", "qp_failures", "qp_fallbacks", "min_distance_m", *safe,
            "cost", "wall_time_s"]
    frame = pd.DataFrame([c.to_json() for c in calls]).reindex(columns=cols)
    frame["best_cost"] = frame["cost"].cummin()
    return frame


def best_params(calls: list[TuneCall], fixed: dict[str, Any]) -> dict[str, Any]:
    """best.yaml: the fixed parameters and the cheapest call's N, S, eps_ub."""
    best = min(calls, key=lambda c: c.cost)
    return dict(fixed) | {"N": best.N, "S": best.S, "eps_ub": best.eps_ub}


def write_outputs(out_dir: Path, calls: list[TuneCall], setup: TuneSetup) -> None:
    frame = history_frame(calls)
    write_atomic(out_dir / "history.csv", frame.to_csv(index=False, float_format="%.9g"))
    best = best_params(calls, setup.config.fixed)
    header = (f"# {setup.controller} parameters tuned by igtbench tune "
              f"(call {int(frame.cost.idxmin())}, cost {frame.cost.min():.6g})\n")
    write_atomic(out_dir / "best.yaml", header + yaml.safe_dump(best, sort_keys=False))
    convergence_figure(frame, out_dir / "convergence.png", setup.controller, setup.config)


def convergence_figure(frame: pd.DataFrame, path: Path, controller: str, cfg: TuningConfig) -> None:
    """Cost per call and best so far. The y-axis shows the bulk of the calls (up to the median
    plus four times its distance to the best); calls above it are drawn on the top edge as
    triangles, so a few very bad calls do not flatten the improvement that matters."""
    from igtbench.report.plots import plt, save

    fig, ax = plt.subplots(figsize=(7, 3.8))
    n_init = min(len(frame), max(cfg.n_initial_points, len(cfg.initial_points.get(controller, []))))
    cost = frame.cost.to_numpy(float)
    finite = cost[np.isfinite(cost)]
    lo, med = (float(finite.min()), float(np.median(finite))) if len(finite) else (0.0, 1.0)
    top = med + 4.0 * max(med - lo, 1e-3 * max(abs(med), 1e-9))
    shown = np.minimum(cost, top)
    above = ~(cost <= top)
    for sel, colour, label in ((np.arange(len(frame)) < n_init, "#999999", "initial points"),
                               (np.arange(len(frame)) >= n_init, "#4c72b0", "GP-proposed")):
        ax.scatter(frame.call[sel & ~above], shown[sel & ~above], color=colour, s=18, label=label)
        ax.scatter(frame.call[sel & above], shown[sel & above], color=colour, s=30, marker="^")
    ax.step(frame.call, frame.best_cost, where="post", color="#c44e52", label="best so far")
    span = top - lo
    ax.set_ylim(lo - 0.05 * span, top + 0.08 * span)
    if above.any():
        ax.text(0.99, 0.97, f"{int(above.sum())} call(s) above {top:.3g}, drawn at the top (max {np.nanmax(cost):.3g})",
                transform=ax.transAxes, ha="right", va="top", fontsize=7)
    ax.set_xlabel("call")
    ax.set_ylabel("mean weighted cost")
    ax.set_title(f"Bayesian optimisation of {controller}: best cost {frame.cost.min():.4g}")
    ax.legend(fontsize=8, loc="center right")
    save(fig, path)


def objective_figure(opt: Any, path: Path, controller: str) -> None:
    """The cost landscape as the optimiser's last Gaussian process sees it (skopt's
    ``plot_objective``: partial dependence on each searched parameter and on each pair, the
    calls as dots, the best as a star). Nothing is drawn before the GP is fitted (fewer calls
    than initial points)."""
    from skopt.plots import plot_objective

    from igtbench.report.plots import save

    result = opt.get_result()
    if not result.models:
        return
    axes = plot_objective(result, dimensions=[d.name for d in result.space.dimensions], n_points=24)
    fig = np.asarray(axes).ravel()[0].figure if isinstance(axes, np.ndarray) else axes.figure
    fig.suptitle(f"{controller}: cost landscape of the GP after {len(result.x_iters)} calls", fontsize=10)
    save(fig, path)  # closes the figure


def _at_bound(value: float, bounds: Bounds) -> bool:
    """Within 1 % of the (log) search range of either bound: the optimum may lie beyond it."""
    span = math.log(bounds.high / bounds.low)
    return min(abs(math.log(value / bounds.low)), abs(math.log(bounds.high / value))) <= 0.01 * span


def tuning_summary(frame: pd.DataFrame, cfg: TuningConfig, controller: str) -> TuneSummary:
    """Best call, and whether the GP's proposals beat the initial points."""
    best = frame.loc[frame.cost.idxmin()]
    n_init = max(cfg.n_initial_points, len(cfg.initial_points.get(controller, [])))
    init_best = float(frame.cost[:n_init].min())
    gp_best = float(frame.cost[n_init:].min()) if len(frame) > n_init else math.nan
    at_bound = [n for n in PARAM_NAMES if not getattr(cfg.search, n).fixed and _at_bound(float(best[n]), getattr(cfg.search, n))]
    safe = None if "feasible" not in frame else SafeOutcome(
        feasible_calls=int(frame.feasible.astype(bool).sum()), best_feasible=bool(best.feasible),
        best_events=int(best.events), best_runs=int(best.runs), best_event_ucb=float(best.event_ucb),
        best_table_i_cost=float(best.table_i_cost))
    return TuneSummary(best_call=int(best.call), best_cost=float(best.cost),
                       best=TunedParams(N=int(best.N), S=float(best.S), eps_ub=float(best.eps_ub)),
                       at_bound=tuple(at_bound), calls=int(len(frame)), best_initial_cost=init_best,
                       best_gp_cost=gp_best, gp_improved_on_initial_points=bool(gp_best < init_best), safe=safe)
