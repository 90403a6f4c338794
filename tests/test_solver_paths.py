"""MPCCore's three solver paths behind one interface: which one a step takes, and that the fused
and reference paths give one step's plan alike (the closed loops are compared in
test_optimisations and the golden test)."""

from __future__ import annotations

import numpy as np
import pytest

from igtbench.control.controllers import MPCController, StepTimings
from igtbench.control.mpc import FusedPath, NLPPath, ReferencePath, SolverPath, StepBuffers
from igtbench.control.registry import load_params, make_controller
from igtbench.model.world import World


def _step(ctrl: MPCController, world: World):
    """One step's QP from the start pose with the stick at rest, on the controller's core."""
    q = world.scenario.start_q.astype(float)
    nu, n = world.robot.n_joints, ctrl.params.N
    plan = np.zeros((n, nu))
    points = ctrl.tracked_points(q, plan, StepTimings())
    return ctrl.core.solve(q, np.zeros(world.robot.task_dim), plan, np.zeros(nu), np.zeros(nu), points)


def test_the_step_takes_the_path_of_its_settings(table_controllers: dict[str, MPCController]):
    core = table_controllers["baseline"].core
    for path in (core.fused, core.reference):
        assert isinstance(path, SolverPath)
    assert core.nlp is None and core.path is core.fused
    core.fast = False
    try:
        assert core.path is core.reference
    finally:
        core.fast = True
    assert isinstance(core.fused, FusedPath) and isinstance(core.reference, ReferencePath)
    assert len(core.fused.step.arrays()) == 1 + len(core.linearisation.param_shapes)
    assert isinstance(core.fused.step, StepBuffers) and core.fused.step.pairs == ()


def test_fused_and_reference_paths_plan_alike(table_world: World, table_controllers: dict[str, MPCController]):
    ctrl = table_controllers["predictive"]
    ctrl.reset()
    fused = _step(ctrl, table_world)
    ctrl.core.fast = False
    try:
        ctrl.reset()
        reference = _step(ctrl, table_world)
    finally:
        ctrl.core.fast = True
        ctrl.reset()
    assert fused.success and reference.success
    np.testing.assert_allclose(fused.plan, reference.plan, atol=1e-9)


def test_the_nlp_path_has_no_recovery(table_world: World):
    ctrl = make_controller("baseline", table_world, load_params(None, "baseline", N=4, formulation="nlp"))
    assert isinstance(ctrl.core.path, NLPPath)
    assert _step(ctrl, table_world).plan.shape == (4, table_world.robot.n_joints)
    with pytest.raises(ValueError, match="recovery needs the real-time SQP"):
        ctrl.core.recover(np.zeros((4, table_world.robot.n_joints)))
