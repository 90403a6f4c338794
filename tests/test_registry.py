"""The controller registry, the point-selection strategies and the plug-in path.

Known answers: each strategy's points against the distance model's own per-hull and per-link
queries; the future points of a standing plan coincide with the current ones; a point model
replayed without an MPC predicts exactly what the MPC predicted on its own plans; a plug-in
controller runs beside the two MPCs and Table III compares all three with the baseline.
"""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from igtbench.config import ConfigError
from igtbench.control import registry
from igtbench.control.controllers import Controller, StepTimings, shift_plan
from igtbench.control.params import HULL_CURRENT, LINK_CURRENT_FUTURE, POINT_SELECTIONS, PointSelection
from igtbench.control.points import PointModel, PointSelector
from igtbench.control.registry import ControllerEntry, entry, load_params, make_controller
from igtbench.experiments.metrics import METRICS
from igtbench.experiments.prediction import replayed_predictions
from igtbench.experiments.stats import table_iii
from igtbench.experiments.task import RunTask, run_task
from igtbench.model.specs import TABLE_ROBOT, TABLE_SCENARIO
from igtbench.model.world import World
from igtbench.sim.movements import generate_movements
from igtbench.sim.simulator import simulate

REPO = Path(__file__).resolve().parents[1]
PLUGIN = REPO / "examples" / "velocity_scaling.py"
Q = np.array([0.2, -0.3, 0.4])


def test_built_in_entries_carry_the_paper_table_ii():
    assert registry.names()[:2] == ("baseline", "predictive")
    assert dict(entry("baseline").defaults) == {"N": 16, "S": 1.1e5, "eps_ub": 0.12}
    assert dict(entry("predictive").defaults) == {"N": 16, "S": 1.8e5, "eps_ub": 5.2e-3}
    assert (entry("baseline").label, entry("predictive").label) == ("Base", "New")
    assert entry("baseline").points == HULL_CURRENT and entry("predictive").points == LINK_CURRENT_FUTURE


def test_unknown_controller_is_one_line():
    with pytest.raises(ConfigError, match="unknown controller 'nope'.*--plugin"):
        entry("nope")
    with pytest.raises(ConfigError, match="--controller: controller 'baseline' given twice"):
        registry.check_names(["baseline", "baseline"], "--controller")


@pytest.mark.parametrize("name", POINT_SELECTIONS)
def test_point_selection_against_the_distance_model(table_world: World, name: PointSelection):
    """Current points are the per-hull (or per-link) closest points; with a standing plan the
    future points lie where the current ones are (x_{n_i|k} = x(k)), with the same distances."""
    params = load_params(None, "predictive")
    sel = PointSelector(table_world, params, name)
    robot, dist = table_world.robot, table_world.distances
    per_hull = name.per == "hull"
    ref = dist.hull_distances(Q) if per_hull else dist.link_distances(Q)[0]
    n = len(robot.hulls) if per_hull else len(robot.link_names)
    future = name.future
    assert sel.n_current_points == n
    assert len(sel.point_links) == n * (1 + len(params.resolved_future_steps()) * future)
    np.testing.assert_array_equal(sel.point_links[:n], robot.hull_links if per_hull else np.arange(n))
    pts = sel.select(Q, np.zeros((params.N, robot.n_joints)), StepTimings())
    np.testing.assert_array_equal(pts.points_world[:n], ref.robot_point)
    np.testing.assert_array_equal(pts.distances_m[:n], ref.distance_m)
    if future:
        np.testing.assert_allclose(pts.points_world[n:], ref.robot_point, atol=1e-12)
        # The future point's distance is a point query, the current one a hull query: equal to
        # GJK's tolerance (a micrometre).
        np.testing.assert_allclose(pts.distances_m[n:], ref.distance_m, atol=1e-6)


def test_link_points_are_the_nearest_hull_of_each_link(table_world: World):
    params = load_params(None, "baseline")
    hull = PointSelector(table_world, params, "hull_current").select(Q, np.zeros((16, 3)), StepTimings())
    link = PointSelector(table_world, params, "link_current").select(Q, np.zeros((16, 3)), StepTimings())
    links = table_world.robot.hull_links
    for li in range(len(table_world.robot.link_names)):
        assert link.distances_m[li] == pytest.approx(hull.distances_m[links == li].min(), abs=1e-12)


def test_params_points_override_the_controller_default(table_world: World):
    ctrl = make_controller("baseline", table_world, load_params(None, "baseline", points="hull_current_future"))
    assert ctrl.point_selection == PointSelection("hull", future=True) and ctrl.future_steps == [8]
    assert isinstance(ctrl, Controller)


@pytest.mark.parametrize("name", ["baseline", "predictive"])
def test_point_model_replay_equals_the_mpc_own_prediction(table_world: World, table_controllers, name):
    """Fig. 5 replays a point model without an MPC: on a run's own plans it must predict what the
    run's MPC predicted, to the last bit."""
    movement = generate_movements(1, 5).movements[0]
    traj = simulate(table_world, table_controllers[name], movement)
    ctrl = table_controllers[name]
    model = PointModel.build(entry(name).points, table_world, ctrl.params)
    np.testing.assert_array_equal(replayed_predictions(model, traj), traj.predicted_min_distance_m)


@pytest.mark.parametrize("selection", POINT_SELECTIONS)
def test_batched_selection_along_a_run_equals_step_by_step(table_world: World, table_controllers, selection):
    """Fig. 5's replay selects a whole run's points with batched queries (select_along): the same
    points, distances and normals as selecting step by step, Alg. 3's state carried alike."""
    traj = simulate(table_world, table_controllers["predictive"], generate_movements(1, 5).movements[0])
    sel = PointSelector(table_world, table_controllers["predictive"].params, selection)
    K = traj.steps
    shifted = np.array([shift_plan(traj.plans[k - 1]) if k else np.zeros_like(traj.plans[0]) for k in range(K)])
    batched = sel.select_along(traj.q[:K], shifted)
    sel.reset()
    for k in range(K):
        one = sel.select(traj.q[k], shifted[k], StepTimings())
        for field in ("points_world", "distances_m", "normals"):
            np.testing.assert_array_equal(getattr(batched[k], field), getattr(one, field), err_msg=f"{field}, step {k}")


# --------------------------------------------------------------------------- plug-ins


@pytest.fixture(scope="module")
def plugin():
    """The example plug-in, loaded for this module's tests and unloaded after them (the registry
    is process-wide: other test modules must not see it, nor its digest in their specs)."""
    registry.load_plugins([PLUGIN])
    yield entry("velocity_scaling")
    registry._PLUGIN_FILES.remove(str(PLUGIN.resolve()))
    registry.CONTROLLERS.unregister("velocity_scaling")


def test_plugin_controller_runs_and_keeps_clear_of_a_wall(wall_world: World, plugin: ControllerEntry):
    """The example filter drives straight at a wall: it slows to a stop before touching it."""
    from igtbench.sim.movements import Movement

    ctrl = plugin.build(wall_world, plugin.params())
    assert isinstance(ctrl, Controller)
    toward = Movement(0, np.array([[0.0, 0.0, 0.25]] * 2), 2.5)  # q3 turns the housing into the wall
    traj = simulate(wall_world, ctrl, toward)
    assert traj.predicted_min_distance_m is None
    assert not traj.collided
    assert traj.min_distance_m < 0.15  # it came near (the movement's challenge)
    assert traj.min_distance_m >= plugin.params().d_stop_m - 0.01


def test_task_with_plugin_pickles_into_a_fresh_process(plugin: ControllerEntry, tmp_path: Path):
    """A worker that has never seen the plug-in (Dask) loads it before it reads the parameters."""
    movement = generate_movements(1, 3).movements[0]
    task = RunTask("velocity_scaling", plugin.params(), movement, d_min_m=0.025)
    assert task.plugins == (str(PLUGIN),)
    path = tmp_path / "task.pkl"
    path.write_bytes(pickle.dumps(task))
    code = ("import pickle, sys; from igtbench.experiments.task import run_task; "
            f"r = run_task(pickle.loads(open({str(path)!r}, 'rb').read())); "
            "print(r.controller, r.movement, r.metrics['collided'])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["velocity_scaling", str(movement.index), "False"]
    assert run_task(task).metrics["collided"] is False


def test_plugin_errors_are_one_line(tmp_path: Path):
    with pytest.raises(ConfigError, match="--plugin .*missing.py: file not found"):
        registry.load_plugins([tmp_path / "missing.py"])
    bad = tmp_path / "bad.py"
    bad.write_text("raise RuntimeError('broken on purpose')\n")
    with pytest.raises(ConfigError, match="bad.py: RuntimeError: broken on purpose"):
        registry.load_plugins([bad])


def test_entry_point_group_is_read(monkeypatch):
    from igtbench.control.controllers import BaselineController

    extra = ControllerEntry("ep_baseline", "EP", BaselineController, defaults={"N": 8}, points="hull_current")

    class FakeEntryPoint:
        name, value = "ep", "somepkg:ENTRY"

        def load(self):
            return extra

    import igtbench.registry as generic

    monkeypatch.setattr(registry.CONTROLLERS, "_loaded", False)
    monkeypatch.setattr(generic, "entry_points", lambda group: [FakeEntryPoint()] if group == registry.ENTRY_POINT_GROUP else [])
    try:
        assert "ep_baseline" in registry.names()
        assert entry("ep_baseline").params().N == 8
    finally:
        registry.CONTROLLERS.unregister("ep_baseline")


def test_table_iii_compares_every_controller_with_the_reference(plugin):
    """Any number of controllers against the reference (the plug-in's label, Scale, from its entry)."""
    rng = np.random.default_rng(0)
    rows = []
    for c, shift in (("baseline", 0.0), ("predictive", -0.05), ("velocity_scaling", 0.05)):
        for m in range(8):
            rows.append({"controller": c, "movement": m, **dict.fromkeys(METRICS, 1.0),
                         "d_ob_m": 0.1 + shift + 0.01 * rng.standard_normal(), "collided": False, "point_switches": 0})
    table = table_iii(pd.DataFrame(rows))
    assert list(table.index[:4]) == ["t-test New vs Base", "p-value New vs Base", "t-test Scale vs Base",
                                     "p-value Scale vs Base"]
    assert table.loc["t-test New vs Base", "d_ob_m"] == 1.0  # lower is better: the predictive is lower
    assert table.loc["t-test Scale vs Base", "d_ob_m"] == 0.0  # and the filter higher
    assert table.loc["Scale mean", "movements"] == 8


@pytest.mark.slow
def test_evaluate_with_plugin_beside_both_mpcs(plugin_evaluation: Path):
    """The command line: a plug-in controller in an evaluation of three, from another folder."""
    out = plugin_evaluation
    metrics = pd.read_csv(out / "metrics.csv")
    assert sorted(set(metrics.controller)) == ["baseline", "predictive", "velocity_scaling"]
    assert "t-test Scale vs Base" in (out / "table.md").read_text()
    pe = pd.read_csv(out / "prediction_error.csv")
    assert "velocity_scaling" not in set(pe.controller) | set(pe.points)  # it has no distance model to score
    assert json.loads((out / "evaluation.json").read_text())["params"]["velocity_scaling"]["d_slow_m"] == 0.15


def test_a_partial_params_file_keeps_the_controller_defaults(tmp_path: Path):
    f = tmp_path / "p.yaml"
    f.write_text("N: 12\n")
    p = entry("predictive").params(f)
    assert (p.N, p.S, p.eps_ub) == (12, 1.8e5, 5.2e-3)  # not the baseline's S and eps_ub


def test_labels_are_unique():
    from igtbench.control.controllers import BaselineController

    with pytest.raises(ConfigError, match="label 'Base' is the label of 'baseline'"):
        registry.register(ControllerEntry("base2", "Base", BaselineController))
    assert "base2" not in registry.names()


def test_a_run_is_scored_under_its_registry_name(table_world: World):
    """A plug-in built on the predictive controller under its own name: its Fig. 5 sums are its
    own (not the predictive controller's), and its defaults reach the ablation's parameters."""
    from igtbench.control.controllers import PredictiveController
    from igtbench.sim.movements import Movement

    lin = ControllerEntry("pred_lin_test", "LinT", PredictiveController, points="link_current_future",
                          defaults={"N": 16, "S": 1.8e5, "eps_ub": 5.2e-3, "future_linearisation": "predicted"})
    registry.register(lin)
    try:
        params = lin.params()
        assert params.future_linearisation == "predicted"
        movement = Movement(0, np.array([[0.0, 0.1, 0.0]]), 1.0)
        task = RunTask("pred_lin_test", params, movement, str(TABLE_ROBOT), str(TABLE_SCENARIO),
                       point_models={"predictive": load_params(None, "predictive")})
        record = run_task(task)
        assert set(record.pe) == {"pred_lin_test", "predictive"}
        assert record.pe["pred_lin_test"] != record.pe["predictive"]
        assert lin.params_with({"N": 8}).future_linearisation == "predicted"  # what the ablation's params_of uses
    finally:
        registry.CONTROLLERS.unregister("pred_lin_test")


def test_specs_carry_the_plugin_digests(plugin: ControllerEntry):
    from igtbench.control.registry import add_plugin_digests, plugin_digests

    digests = plugin_digests()
    assert digests["velocity_scaling.py"] == __import__("hashlib").sha256(PLUGIN.read_bytes()).hexdigest()
    spec = {"a": 1}
    add_plugin_digests(spec)
    assert spec == {"a": 1, "plugins_sha256": digests}
