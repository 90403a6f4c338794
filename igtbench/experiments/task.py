"""What one closed-loop run is: a self-contained, typed task and its typed record.

A :class:`RunTask` names everything a run needs (robot and scenario paths, controller name and
parameters, the movement or operator trial, which Fig. 5 point models to score), so any worker
process, local or on a cluster, can run it; it pickles with the plug-in files it needs, which a
worker loads before it reads the parameters. A worker keeps its worlds and its last few
controllers between tasks, because building a controller's symbolic functions costs far more
than a run. :func:`run_task` returns a :class:`RunRecord`: the run's metrics, the operator
trial's outcome and the prediction-error sums; its :meth:`RunRecord.row` is what the run's
checkpoint holds.
"""

from __future__ import annotations

import contextlib
import pickle
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypeVar, cast

import numpy as np

from igtbench.config import ConfigError
from igtbench.control.registry import load_plugins, plugin_files
from igtbench.defaults import NEAR_OBSTACLE_M
from igtbench.experiments.records import Column, ErrorSums, RunRow
from igtbench.sim.simulator import SourceSpec

if TYPE_CHECKING:
    from pydantic import BaseModel

    from igtbench.control.controllers import Controller
    from igtbench.control.points import PointModel
    from igtbench.model.world import World
    from igtbench.sim.operators import TrialOutcome


@dataclass(frozen=True)
class RunTask:
    controller: str
    params: Any  # the controller's parameter model (ControllerParams for the MPCs)
    source: SourceSpec  # a Movement or an operator TrialSpec
    robot: str | None = None
    scenario: str | None = None
    d_min_m: float = NEAR_OBSTACLE_M  # of the metric t_ob
    # Fig. 5: None skips the prediction error; otherwise the run's own point model is scored on its
    # plans, and so is every point model named here (controller name -> its parameters).
    point_models: dict[str, BaseModel] | None = None
    tag: dict[str, Column] = field(default_factory=dict)  # caller's bookkeeping, returned as is
    plugins: tuple[str, ...] = field(default_factory=plugin_files)  # plug-in files to load first
    plant: Any = None  # a PlantConfig the controller does not know (igtbench.sim.plant); None: the exact plant

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # The parameters may be a plug-in's model: pickle them apart, so that a worker loads the
        # plug-ins before it unpickles them.
        fields = (self.controller, self.params, self.source, self.robot, self.scenario, self.d_min_m,
                  self.point_models, self.tag, self.plant)
        return _rebuild_task, (self.plugins, pickle.dumps(fields))


def _rebuild_task(plugins: tuple[str, ...], fields: bytes) -> RunTask:
    load_plugins(plugins)
    controller, params, source, robot, scenario, d_min_m, point_models, tag, plant = pickle.loads(fields)
    return RunTask(controller, params, source, robot, scenario, d_min_m, point_models, tag, plugins, plant)


@dataclass
class RunRecord:
    """What one run returns: its metrics (the six of Table I and the extras), the operator
    trial's identity and outcome, the Fig. 5 sums, and the task's tag."""

    controller: str
    movement: int
    metrics: dict[str, float | int | bool]
    outcome: TrialOutcome | None = None  # operator trials: reached, time_to_target_s, final_error_rad
    pe: dict[str, ErrorSums] | None = None  # Fig. 5: point model -> its error sums (prediction.error_sums)
    tag: dict[str, Column] = field(default_factory=dict)
    identity: dict[str, int] = field(default_factory=dict)  # operator trials: participant, trial

    def row(self) -> RunRow:
        """The checkpoint's row: the metrics, then a trial's identity and outcome; ``pe`` empty
        where no point model was scored (none asked, or none to score)."""
        columns: dict[str, Column] = {**self.metrics}
        if self.outcome is not None:
            columns |= self.identity
            columns |= {"reached": self.outcome["reached"], "time_to_target_s": self.outcome["time_to_target_s"],
                        "final_error_rad": self.outcome["final_error_rad"]}
        return RunRow(self.controller, self.movement, columns, self.pe or {})


_WORLDS: dict[str, World] = {}  # robot, scenario (and a plant's obstacle offset) -> the world, kept
_BUILT: dict[str, Controller | PointModel] = {}  # controllers and point models, least recently used first
Built = TypeVar("Built", "Controller", "PointModel")


def _world(robot: str | None, scenario: str | None) -> World:
    from igtbench.model.world import load_world

    key = f"{robot}|{scenario}"
    if key not in _WORLDS:
        _WORLDS[key] = load_world(robot, scenario)
    return _WORLDS[key]


CACHE_SIZE = 12  # controllers and point models kept per worker (an evaluation of k MPCs uses k * k)


def _cached(key: str, build: Callable[[], Built]) -> Built:
    """The built object of ``key`` (a controller's or a point model's), least recently used first
    out: a tune visits many parameter sets, an evaluation the same few for every movement."""
    if key in _BUILT:
        _BUILT[key] = _BUILT.pop(key)  # now the most recently used
        return cast(Built, _BUILT[key])  # the key names the kind
    for old in list(_BUILT)[:-(CACHE_SIZE - 1)]:
        del _BUILT[old]
    built = build()
    _BUILT[key] = built
    return built


def _controller(name: str, params: Any, task: RunTask, world: World) -> Controller:
    from igtbench.control.jit import jit_mode
    from igtbench.control.registry import make_controller

    # The build mode too: a process that switches it (the bench) must not run another mode's build.
    key = f"ctrl|{jit_mode()}|{task.robot}|{task.scenario}|{name}|{params.model_dump_json()}"
    return _cached(key, lambda: make_controller(name, world, params))


def _point_model(name: str, params: Any, horizon: int, task: RunTask, world: World) -> PointModel:
    from igtbench.control.jit import jit_mode
    from igtbench.control.points import PointModel
    from igtbench.control.registry import entry
    from igtbench.experiments.prediction import point_model_params

    points = entry(name).point_selection(params)
    if points is None:
        raise ValueError(f"controller '{name}' has no point model to replay")
    p = point_model_params(params, horizon)
    key = f"points|{jit_mode()}|{task.robot}|{task.scenario}|{points}|{p.model_dump_json()}"
    return _cached(key, lambda: PointModel.build(points, world, p))


def _true_world(task: RunTask, world: World) -> World:
    """The world the plant lives in: the controller's, or its obstacles moved by the plant's pose error."""
    offset = tuple(task.plant.obstacle_offset_m)
    if not any(offset):
        return world
    from igtbench.sim.plant import offset_world

    key = f"{task.robot}|{task.scenario}|offset {offset}"
    if key not in _WORLDS:
        _WORLDS[key] = offset_world(world, offset)
    return _WORLDS[key]


@contextlib.contextmanager
def failures_named(controller: str, run: str) -> Iterator[None]:
    """A plug-in controller that raises while it is built or run, and any controller whose input
    turns NaN or infinite (stopped before fcl), end the command in one line naming the controller
    and the ``run``, not in a traceback."""
    from igtbench.control.registry import is_plugin
    from igtbench.model.distance import NonFiniteInput

    try:
        yield
    except ConfigError:
        raise
    except Exception as exc:
        if not (is_plugin(controller) or isinstance(exc, NonFiniteInput)):
            raise
        what = " (a plug-in)" if is_plugin(controller) else ""
        detail = " ".join(str(exc).split())
        raise ConfigError(f"controller '{controller}'{what}, {run}: {type(exc).__name__}: {detail}") from None


def _run_name(task: RunTask) -> str:
    return ", ".join(f"{k} {v}" for k, v in ({"movement": task.source.index} | task.source.identity()).items())


def run_task(task: RunTask) -> RunRecord:
    """Simulate one task (in a process whose BLAS has one thread); return its :class:`RunRecord`."""
    from igtbench.control.qp import quiet_stdout
    from igtbench.experiments.metrics import trajectory_metrics
    from igtbench.sim.simulator import simulate
    from igtbench.threads import one_blas_thread

    one_blas_thread()
    load_plugins(task.plugins)
    world = _world(task.robot, task.scenario)
    with failures_named(task.controller, _run_name(task)):
        ctrl = _controller(task.controller, task.params, task, world)
        source = task.source.source(world.robot, ctrl.ts_s)
        with quiet_stdout():  # qpOASES prints every infeasible QP to stdout, whatever its print level
            if task.plant is None or task.plant.exact:
                traj = simulate(world, ctrl, source)
            else:
                from igtbench.sim.plant import simulate_with_plant

                traj = simulate_with_plant(_true_world(task, world), ctrl, source, task.plant)
    record = RunRecord(task.controller, source.index, trajectory_metrics(traj, task.d_min_m), tag=task.tag)
    outcome = source.outcome()
    if outcome is not None:
        record.outcome, record.identity = outcome, task.source.identity()
    if task.point_models is not None and traj.predicted_min_distance_m is not None:
        from igtbench.control.margins import margins_of
        from igtbench.experiments.prediction import run_error_sums

        horizon = traj.plans.shape[1]
        models = {name: _point_model(name, params, horizon, task, world) for name, params in task.point_models.items()}
        own = margins_of(ctrl.params)
        record.pe = run_error_sums(world, traj, models, np.nan if own is None else own.eps_ub_m, task.controller)
    return record
