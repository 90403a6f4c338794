"""The golden regression runs: both controllers (the paper's parameters) on two movements of the
default clinical scene, and the file that freezes their numbers.

``make golden`` (``python tests/golden_runs.py``) rewrites ``tests/golden/trajectories.npz``; do
that only in a commit that changes numbers on purpose, and say why in its message. The file also
records where it was made (library versions, CPU), because the last bits of floating-point
results may differ on another BLAS kernel or another release of CasADi or numpy.
"""

from __future__ import annotations

import json
import platform
import sys
from importlib import metadata
from pathlib import Path

import numpy as np

from igtbench.io import cpu_model

GOLDEN_FILE = Path(__file__).parent / "golden" / "trajectories.npz"
CONTROLLERS = ("baseline", "predictive")
MOVEMENTS = 2
SEED = 11
FIELDS = ("q", "u", "point_distances_m")


def environment() -> dict[str, str]:
    """What the last bits of a run depend on besides the code."""
    env = {name: metadata.version(name) for name in ("numpy", "scipy", "casadi", "python-fcl")}
    env["python"] = platform.python_version()
    env["machine"] = platform.machine()
    env["cpu"] = cpu_model()
    return env



def compute(current_points: dict[str, int] | None = None) -> dict[str, np.ndarray]:
    """The golden arrays, keyed ``<controller>/<movement>/<field>``; ``current_points`` (if
    given) receives each controller's number of current closest points, the first columns of
    ``point_distances_m`` (the rest are future points)."""
    from igtbench.control.qp import quiet_stdout
    from igtbench.control.registry import load_params, make_controller
    from igtbench.model.world import load_world
    from igtbench.sim.movements import generate_movements
    from igtbench.sim.simulator import simulate

    world = load_world()
    movements = generate_movements(MOVEMENTS, SEED).movements
    arrays: dict[str, np.ndarray] = {}
    for name in CONTROLLERS:
        controller = make_controller(name, world, load_params(None, name))
        if current_points is not None:
            current_points[name] = controller.n_current_points
        for movement in movements:
            with quiet_stdout():  # qpOASES reports each QP it cannot initialise on stdout
                traj = simulate(world, controller, movement)
            for field in FIELDS:
                arrays[f"{name}/{movement.index}/{field}"] = getattr(traj, field)
    return arrays


def load() -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The committed arrays and the environment they were made in."""
    with np.load(GOLDEN_FILE) as data:
        arrays = {key: data[key] for key in data.files if key != "environment"}
        env = json.loads(str(data["environment"]))
    return arrays, env


def write() -> None:
    arrays = compute()
    GOLDEN_FILE.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(GOLDEN_FILE, environment=np.array(json.dumps(environment())), **arrays)
    print(f"wrote {GOLDEN_FILE.name}: {len(arrays)} arrays, environment {environment()}")


if __name__ == "__main__":
    sys.exit(write())
