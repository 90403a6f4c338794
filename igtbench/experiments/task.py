"""What one closed-loop run is: a self-contained task, its world and controller, and its record.

A :class:`RunTask` names everything a run needs (robot and scenario paths, controller name and
parameters, the movement or operator trial, which Fig. 5 point models to score), so any worker
process, local or on a cluster, can run it. A worker keeps its worlds and its last few
controllers between tasks, because building a controller's symbolic functions costs far more
than a run. :func:`run_task` returns the run's record: its metrics, the operator trial's outcome,
and the prediction-error sums.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from igtbench.defaults import NEAR_OBSTACLE_M


@dataclass(frozen=True)
class RunTask:
    controller: str
    params: dict[str, Any]  # ControllerParams dump
    movement: dict[str, Any]  # index, segments_rad_s, segment_duration_s; or an operator trial record
    robot: str | None = None
    scenario: str | None = None
    d_min_m: float = NEAR_OBSTACLE_M  # of the metric t_ob
    # Fig. 5: None skips the prediction error; otherwise the run's own point model is scored on its
    # plans, and so is every point model named here (name -> its controller's parameters).
    point_models: dict[str, dict[str, Any]] | None = None
    tag: dict[str, Any] = field(default_factory=dict)  # caller's bookkeeping, returned as is


_CACHE: dict[str, Any] = {}


def _world(robot: str | None, scenario: str | None):
    from igtbench.model.world import load_world

    key = f"world|{robot}|{scenario}"
    if key not in _CACHE:
        _CACHE[key] = load_world(robot, scenario)
    return _CACHE[key]


def _controller(name: str, params: dict[str, Any], task: RunTask, world):
    from igtbench.control.controllers import ControllerParams, make_controller

    key = f"ctrl|{task.robot}|{task.scenario}|{name}|{json.dumps(params, sort_keys=True)}"
    if key not in _CACHE:
        # Keep a few controllers only: a tune visits many parameter sets.
        for old in [k for k in _CACHE if k.startswith("ctrl|")][:-5]:
            del _CACHE[old]
        _CACHE[key] = make_controller(name, world, ControllerParams.model_validate(params))
    return _CACHE[key]


def run_task(task: RunTask) -> dict[str, Any]:
    """Simulate one task; return its metrics (and prediction-error sums), plus the task's tag."""
    from igtbench.control.qp import quiet_stdout
    from igtbench.experiments.metrics import trajectory_metrics
    from igtbench.sim.simulator import input_source, simulate

    world = _world(task.robot, task.scenario)
    ctrl = _controller(task.controller, task.params, task, world)
    rec = task.movement
    source = input_source(rec, world.robot, ctrl.params.ts_s)
    with quiet_stdout():  # qpOASES prints every infeasible QP to stdout, whatever its print level
        traj = simulate(world, ctrl, source)
    out: dict[str, Any] = {"controller": task.controller, "movement": source.index,
                           **trajectory_metrics(traj, task.d_min_m)}
    if rec.get("kind") == "operator":
        from igtbench.sim.operators import OperatorTrial

        assert isinstance(source, OperatorTrial)
        out |= {"participant": rec["participant"], "trial": rec["trial"], **source.outcome()}
    if task.point_models is not None:
        from igtbench.experiments.prediction import point_model_params, run_error_sums

        models = {name: _controller(name, point_model_params(params, ctrl.params.N).model_dump(), task, world)
                  for name, params in task.point_models.items()}
        out["pe"] = run_error_sums(world, traj, models)
    out["tag"] = task.tag
    return out
