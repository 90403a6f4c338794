"""The bench's before and after: the control step with every fast path off, with the default's,
and with the opt-in dense solve, side by side in one run.

Three configurations of the same controllers (:func:`configurations`):

- **fallbacks**: the linearisation interpreted (``IGTBENCH_JIT=off``), the distance pass's and the
  screen's numpy forms (``IGTBENCH_NUMBA=0``), qpOASES on the full QP: what every fast path falls
  back to where its compiler is missing, and the step as it was before them;
- **default**: the linearisation compiled (the bench's ``--compiled`` build), the compiled
  distance pass, qpOASES: the numbers of every committed result, bit for bit;
- **dense**: the default with quadprog on the exactly screened QP (``solver: quadprog``, opt-in).

Per scene, controller and N, the configurations run each movement in turn (the order rotating
from one movement to the next, so that the machine's noise hits all alike): the median step, its
parts, and the largest joint difference from the fallbacks' closed loop. Per configuration, an
evaluation's wall time per simulated step (the runs as ``igtbench evaluate`` makes them: both
controllers, Fig. 5's scoring of the other's point model on, the metrics) against its mean t_c.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, TypedDict

import numpy as np

from igtbench.control import jit
from igtbench.control.controllers import MPCController
from igtbench.control.registry import BUILT_IN, load_params
from igtbench.experiments.bench_runs import in_turn, max_abs_dq, median_step, side_by_side
from igtbench.experiments.bench_screen import mpc, numpy_forms
from igtbench.experiments.task import RunTask, run_task
from igtbench.model.world import World
from igtbench.report.tables import Table
from igtbench.sim.movements import Movement
from igtbench.sim.simulator import Trajectory

CONTROLLERS = BUILT_IN


@dataclass(frozen=True)
class PathConfig:
    """One configuration of the step's paths: the linearisation's build, the numba kernels, the solver."""

    name: str
    jit: jit.JitMode
    numba: bool
    solver: str

    @contextlib.contextmanager
    def applied(self) -> Iterator[None]:
        """Inside the block, controllers are built and run in this configuration."""
        with jit.forced(self.jit), (contextlib.nullcontext() if self.numba else numpy_forms()):
            yield


def configurations(with_compiled: jit.JitMode) -> tuple[PathConfig, ...]:
    """fallbacks, default and dense (module doc); ``with_compiled``: the compiled linearisation's
    build (tcc or gcc; off makes the default's linearisation interpreted too)."""
    return (PathConfig("fallbacks", "off", False, "qpoases"), PathConfig("default", with_compiled, True, "qpoases"),
            PathConfig("dense", with_compiled, True, "quadprog"))


class PathSteps(TypedDict):
    """One configuration's closed loops of one controller and N (medians per step, ms)."""

    step_ms: float
    distances_ms: float
    alg_1_3_ms: float
    qp_ms: float  # the fused linearisation, QP assembly and solve
    max_abs_dq_rad: float  # against the fallbacks' closed loops
    qp_fallbacks: int


class EvaluationWall(TypedDict):
    """One configuration's evaluation runs: wall per simulated step against the mean control step
    (medians over the runs, so that a burst of the machine's other work in one run does not count)."""

    runs: int
    steps: int
    wall_per_step_ms: float
    t_c_ms: float
    ratio: float


PathsResult = dict[str, dict[str, dict[int, dict[str, PathSteps]]]]  # scene -> controller -> N -> config


def _median_part(trajs: list[Trajectory], part: int) -> float:
    """The median over every step of ``trajs`` of one part of its timings (:class:`StepTimings`' order) [ms]."""
    return float(np.median(np.vstack([t.timings_ms for t in trajs])[:, part]))


def path_steps(world: World, movements: list[Movement], horizons: tuple[int, ...], configs: tuple[PathConfig, ...],
               say: Callable[[str], None] = print, **overrides: Any) -> dict[str, dict[int, dict[str, PathSteps]]]:
    """Every configuration's closed loops per controller and N on ``movements``, in turn;
    ``overrides``: MPC parameters (the scene's)."""
    out: dict[str, dict[int, dict[str, PathSteps]]] = {}
    for n in horizons:
        for name in CONTROLLERS:
            say(f"  {name}, N = {n}: {', '.join(c.name for c in configs)} ...")
            ctrls: dict[str, MPCController] = {}
            for c in configs:
                with c.applied():
                    ctrls[c.name] = mpc(world, name, N=n, solver=c.solver, **overrides)
            trajs = side_by_side(world, [ctrls[c.name] for c in configs], movements, [c.applied for c in configs])
            runs = {c.name: r for c, r in zip(configs, trajs, strict=True)}
            first = runs[configs[0].name]
            out.setdefault(name, {})[n] = {
                c.name: {"step_ms": median_step(runs[c.name]), "distances_ms": _median_part(runs[c.name], 0),
                         "alg_1_3_ms": _median_part(runs[c.name], 1), "qp_ms": _median_part(runs[c.name], 3),
                         "max_abs_dq_rad": max_abs_dq(runs[c.name], first),
                         "qp_fallbacks": int(sum(t.qp_fallbacks for t in runs[c.name]))}
                for c in configs}
    return out


def evaluation_wall(robot: str | None, scenario: str | None, movements: list[Movement],
                    configs: tuple[PathConfig, ...], say: Callable[[str], None] = print,
                    **overrides: Any) -> dict[str, EvaluationWall]:
    """Each configuration's evaluation runs (both controllers on every movement, each scoring the
    other's point model, as ``igtbench evaluate``), timed run by run in this process after one
    untimed run per controller (the worker's controllers and point models built, as an evaluation's
    first runs build them); the configurations take each movement in turn. Per run: its wall time
    per step, its t_c (the mean step) and their ratio; medians over the runs."""
    params = {c.name: {n: load_params(None, n, solver=c.solver, **overrides) for n in CONTROLLERS} for c in configs}

    def task(c: PathConfig, name: str, movement: Movement) -> RunTask:
        others = {o: p for o, p in params[c.name].items() if o != name}
        return RunTask(name, params[c.name][name], movement, robot, scenario, point_models=others)

    for c in configs:
        say(f"  evaluation runs, {c.name}: building ...")
        with c.applied():
            for name in CONTROLLERS:
                run_task(task(c, name, movements[0]))
    per_run: dict[str, list[tuple[float, float, int]]] = {c.name: [] for c in configs}  # wall [s], t_c [ms], steps
    for k, movement in enumerate(movements):
        for c in in_turn(configs, k):
            with c.applied():
                for name in CONTROLLERS:
                    t = task(c, name, movement)
                    t0 = time.perf_counter()
                    rec = run_task(t)
                    per_run[c.name].append((time.perf_counter() - t0, float(rec.metrics["t_c_ms"]),
                                            movement.n_steps(t.params.ts_s)))
    out: dict[str, EvaluationWall] = {}
    for c in configs:
        wall_s, t_c, steps = (np.array(v) for v in zip(*per_run[c.name], strict=True))
        per_step = 1e3 * wall_s / steps
        out[c.name] = {"runs": len(steps), "steps": int(steps.sum()), "wall_per_step_ms": float(np.median(per_step)),
                       "t_c_ms": float(np.median(t_c)), "ratio": float(np.median(per_step / t_c))}
    return out


def paths_tables(steps: PathsResult, evaluation: dict[str, EvaluationWall]) -> tuple[Table, Table]:
    """The step table (per scene, controller, N and configuration, with the ratio to the
    fallbacks) and the evaluation table."""
    step = Table(["scene", "controller", "N", "configuration", "step [ms]", "/ fallbacks", "distances + Alg. 1-3",
                  "linearisation + QP", "max abs dq to fallbacks [rad]", "QP fallbacks"])
    for scene, by_ctrl in steps.items():
        for name, by_n in by_ctrl.items():
            for n, by_config in sorted(by_n.items(), key=lambda kv: int(kv[0])):
                base = next(iter(by_config.values()))["step_ms"]
                for config, r in by_config.items():
                    step.add(scene, name, str(n), config, f"{r['step_ms']:.3f}", f"{r['step_ms'] / base:.2f}",
                             f"{r['distances_ms'] + r['alg_1_3_ms']:.3f}", f"{r['qp_ms']:.3f}",
                             f"{r['max_abs_dq_rad']:.1e}", str(r["qp_fallbacks"]))
    ev = Table(["configuration", "runs", "steps", "wall per step [ms]", "mean t_c [ms]", "wall / t_c", "/ fallbacks"])
    base_wall = next(iter(evaluation.values()))["wall_per_step_ms"] if evaluation else 1.0
    for config, e in evaluation.items():
        ev.add(config, str(e["runs"]), str(e["steps"]), f"{e['wall_per_step_ms']:.3f}", f"{e['t_c_ms']:.3f}",
               f"{e['ratio']:.2f}", f"{e['wall_per_step_ms'] / base_wall:.2f}")
    return step, ev
