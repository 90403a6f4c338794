"""Shared fixtures: the shipped table-only and clinical worlds, a flat-wall world, and reusable controllers.

Building a controller costs seconds (CasADi set-up), a 100-step run a fraction of one, so the
controllers are built once per session and reused; :func:`igtbench.sim.simulator.simulate` resets
them (tests that change a controller build their own).
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from helpers import plugin_evaluate_command

from igtbench.control.controllers import MPCController
from igtbench.control.registry import load_params, make_controller
from igtbench.model.robot import Robot
from igtbench.model.scenario import Scenario
from igtbench.model.specs import TABLE_ROBOT, TABLE_SCENARIO, ScenarioSpec
from igtbench.model.world import World, build_world, load_world
from igtbench.threads import one_blas_thread

one_blas_thread()  # as the CLI and its workers run (igtbench.threads)
# The suite runs the default's first tier, tcc's builds where tcc is found (cached on disk, a
# tenth of a second each), without its background gcc compiles: the suite builds hundreds of
# problem structures and would compile most of them for nothing. tests/test_jit.py covers gcc and
# the background upgrade; a subprocess the tests start inherits the setting.
os.environ.setdefault("IGTBENCH_JIT", "tcc")

# The test files of many seconds, slowest first (measured with --durations on two workers). They
# are collected first: pytest-xdist's --dist loadfile hands out whole files in collection order,
# so the long ones start at once and the short ones fill in behind them, and the workers finish
# together instead of one running the last long file alone.
SLOW_FILES_FIRST = (
    "test_paper.py", "test_tuning.py", "test_teleop_live.py", "test_evaluation.py", "test_teleop_e2e.py",
    "test_study.py", "test_bench.py", "test_dask.py", "test_install.py", "test_viewer.py", "test_distance.py",
    "test_teleop.py", "test_registry.py", "test_controllers.py",
)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    rank = {name: i for i, name in enumerate(SLOW_FILES_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: within a file, as written


# Flat wall beside the detector housing (a 0.50 x 0.50 x 0.15 m box centred 0.46 m above the
# isocenter, on the L-arm's vertical axis q1). The wall's inner face is the plane x = WALL_X_M;
# it spans z in [0.36, 0.52] m, i.e. the housing's height but below the C-arc, so only the
# housing comes near it. Turning q1 turns the housing about its own vertical axis: its vertical
# edge at the wall recedes while the neighbouring edge swings toward the wall, with the housing's
# flat side parallel to the wall at q1 = 0 (the situation of the paper's Fig. 4b).
WALL_X_M = 0.33
WALL_START_Q = (-0.3, 0.0, 0.0)


def wall_scenario_spec(start_q: tuple[float, float, float] = WALL_START_Q) -> ScenarioSpec:
    return ScenarioSpec.model_validate({
        "name": "wall_beside_detector",
        "obstacles": [{
            "name": "wall",
            "box": {"size": [0.20, 0.90, 0.16]},
            "position": [WALL_X_M + 0.10, 0.0, 0.44],
        }],
        "start_q": list(start_q),
    })


@pytest.fixture(scope="session")
def robot() -> Robot:
    """The C-arm at its nominal (largest) SID: the geometry the hand-computed tests describe."""
    return Robot.from_file(TABLE_ROBOT)


@pytest.fixture(scope="session")
def table_world() -> World:
    """The table-only scene (detector raised, no patient)."""
    return load_world(TABLE_ROBOT, TABLE_SCENARIO)


@pytest.fixture(scope="session")
def clinical_world() -> World:
    """The default scene: the detector at a clinical SID over a patient on the table."""
    return load_world()


@pytest.fixture(scope="session")
def wall_world(robot: Robot) -> World:
    return build_world(robot, Scenario.from_spec(wall_scenario_spec()))


@pytest.fixture(scope="session")
def table_controllers(table_world: World) -> dict[str, MPCController]:
    """Both controllers on the table world with the paper's parameters (Table II)."""
    return {name: make_controller(name, table_world, load_params(None, name)) for name in ("baseline", "predictive")}


@pytest.fixture(scope="session")
def wall_controllers(wall_world: World) -> dict[str, MPCController]:
    """Both controllers on the wall world with identical MPC parameters (the predictive set).

    With the same N, S, eps_ub, d_lb, Q, R the two differ only in which points they constrain,
    so any difference in predicted distances comes from the point selection alone.
    """
    params = load_params(None, "predictive")
    return {name: make_controller(name, wall_world, params) for name in ("baseline", "predictive")}




@pytest.fixture(scope="session")
def plugin_evaluation(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """That evaluation on one local worker, run from another folder, once per session: the
    plug-in test reads it and the Dask test compares its cluster's run with it."""
    root = tmp_path_factory.mktemp("plugin_eval")
    out = root / "ev"
    res = subprocess.run(plugin_evaluate_command(out, "--jobs", "1"), capture_output=True, text=True, timeout=900,
                         cwd=root)
    assert res.returncode == 0, res.stderr[-3000:]
    return out
