"""Plant mismatch (igtbench.sim.plant) against hand-computed answers: a lag's step response, a
delay's shift, the encoder noise's stream, an obstacle moved by its pose error."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest
from pydantic import ValidationError

from igtbench.control.controllers import ControlStep
from igtbench.control.problem import PointSet
from igtbench.defaults import CONFIG_DIR
from igtbench.model.world import World, load_world
from igtbench.sim.movements import Movement
from igtbench.sim.plant import Plant, PlantConfig, offset_world, simulate_with_plant
from igtbench.sim.simulator import simulate

TS = 0.1


@dataclass
class Scripted:
    """A controller that sends given inputs and records the poses it was told."""

    inputs: np.ndarray  # (K, 3)
    seen: list[np.ndarray] = field(default_factory=list)
    name: str = "scripted"
    point_links: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    n_current_points: int = 0
    qp_failures: int = 0
    ts_s: float = TS

    @property
    def params(self) -> PlantConfig:  # any pydantic model; the loop reads only ts_s from the controller
        return PlantConfig()

    def reset(self) -> None:
        self.seen = []

    def step(self, q: np.ndarray, xd: np.ndarray, u_last: np.ndarray, u_last2: np.ndarray) -> ControlStep:
        u = self.inputs[len(self.seen)]
        self.seen.append(q.copy())
        empty = PointSet(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)))
        return ControlStep(u.copy(), u[None, :].copy(), empty, None, True, "ok")


@pytest.fixture(scope="module")
def paper_world() -> World:
    """The table close under the detector, parallel to its face, 0.155 m below it at q = 0."""
    return load_world(CONFIG_DIR / "robot" / "carm.yaml", CONFIG_DIR / "scenario" / "paper.yaml")


def test_first_order_lag_step_response() -> None:
    """u = 0.1 rad/s from rest with tau = 0.2 s: v(t) = u (1 - e^(-t/tau)) and
    q(t) = u (t - tau (1 - e^(-t/tau))), at every sample and between."""
    tau, u = 0.2, np.array([0.1, 0.0, -0.05])
    plant = Plant(PlantConfig(actuator_lag_s=tau), 3, 0)
    q = np.zeros(3)
    for k in range(1, 21):
        poses = plant.advance(q, u, TS, np.array([0.5, 1.0]))
        for frac, pose in zip((0.5, 1.0), poses, strict=True):
            t = (k - 1 + frac) * TS
            np.testing.assert_allclose(pose, u * (t - tau * (1.0 - np.exp(-t / tau))), rtol=0, atol=1e-15)
        q = poses[-1]
        np.testing.assert_allclose(plant.v, u * (1.0 - np.exp(-k * TS / tau)), rtol=0, atol=1e-15)
    # After 2 s (10 tau) the joint moves at the command, a lag of tau behind the ideal pose.
    np.testing.assert_allclose(q, u * (20 * TS - tau), atol=1e-5)


def test_input_delay_and_lag_in_the_loop(paper_world: World) -> None:
    inputs = np.tile([0.02, -0.01, 0.03], (12, 1)) * np.arange(1, 13)[:, None] / 12
    movement = Movement(0, np.zeros((1, 3)), 1.2)
    traj = simulate_with_plant(paper_world, Scripted(inputs), movement, PlantConfig(input_delay_samples=1))
    # One sample late: q(k+1) = q(k) + Ts u(k-1), u(-1) = 0.
    applied = np.vstack([np.zeros((1, 3)), inputs[:-1]])
    np.testing.assert_allclose(traj.q, np.vstack([np.zeros((1, 3)), TS * np.cumsum(applied, axis=0)]), atol=1e-15)
    np.testing.assert_array_equal(traj.u, inputs)  # the record keeps what the controller sent
    # The achieved detector velocity, not the commanded one.
    np.testing.assert_allclose(traj.xe_dot[0], 0.0, atol=1e-15)
    both = simulate_with_plant(paper_world, Scripted(inputs), movement,
                               PlantConfig(input_delay_samples=1, actuator_lag_s=0.1))
    assert np.all(np.abs(both.q[-1]) < np.abs(traj.q[-1]))  # the lag falls further behind


def test_exact_plant_matches_the_simulator(paper_world: World) -> None:
    inputs = np.tile([0.05, 0.1, -0.08], (15, 1))
    movement = Movement(0, np.zeros((1, 3)), 1.5)
    a = simulate(paper_world, Scripted(inputs), movement)
    b = simulate_with_plant(paper_world, Scripted(inputs), movement, PlantConfig())
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-15)
    np.testing.assert_allclose(b.distance_m, a.distance_m, rtol=0, atol=1e-12)
    assert PlantConfig().exact and not PlantConfig(encoder_noise_rad=1e-4).exact


def test_encoder_noise_is_the_movements_own_stream(paper_world: World) -> None:
    """The controller sees q + n, n from SeedSequence(seed).spawn(n)[index]: the project's one
    stream per movement; the true pose is unaffected."""
    inputs = np.tile([0.05, 0.0, 0.0], (10, 1))
    sd, seed, index = 1e-3, 7, 3
    ctrl = Scripted(inputs)
    traj = simulate_with_plant(paper_world, ctrl, Movement(index, np.zeros((1, 3)), 1.0),
                               PlantConfig(encoder_noise_rad=sd, seed=seed))
    stream = np.random.default_rng(np.random.SeedSequence(seed).spawn(index + 1)[index])
    expected = np.array([stream.normal(0.0, sd, 3) for _ in range(10)])
    np.testing.assert_allclose(np.array(ctrl.seen) - traj.q[:-1], expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(traj.q[-1], TS * inputs.sum(axis=0), atol=1e-15)


def test_obstacle_pose_error_moves_the_true_table(paper_world: World) -> None:
    """The detector's face is parallel to the table at q = 0: lowering the table by 2 mm adds 2 mm
    to the clearance, raising it takes 2 mm off."""
    q0 = np.zeros(3)
    d = paper_world.distances.min_distance(q0)
    assert offset_world(paper_world, (0.0, 0.0, -0.002)).distances.min_distance(q0) == pytest.approx(d + 0.002, abs=1e-9)
    assert offset_world(paper_world, (0.0, 0.0, 0.002)).distances.min_distance(q0) == pytest.approx(d - 0.002, abs=1e-9)


def test_plant_config_is_validated() -> None:
    with pytest.raises(ValidationError, match="obstacle_offset_m"):
        PlantConfig.model_validate({"obstacle_offset_m": [0.0, 0.1, 0.0]})
    with pytest.raises(ValidationError, match="extra"):
        PlantConfig.model_validate({"lag": 0.1})
    with pytest.raises(ValidationError):
        PlantConfig.model_validate({"actuator_lag_s": -0.1})


def test_an_evaluation_on_a_plant_names_it_in_its_spec_and_its_tasks() -> None:
    """``evaluate --plant``: the plant is part of what determines the numbers (its spec, so a
    resume with another plant is refused), and every run gets it; without one the spec is what
    it was before plants existed."""
    from igtbench.control.registry import load_params
    from igtbench.experiments.evaluation import EvaluationSpec, evaluation_tasks

    movement = Movement(0, np.zeros((1, 3)), 1.0).to_json()
    params = {c: load_params(None, c).model_dump() for c in ("baseline", "predictive")}
    exact = EvaluationSpec(None, None, [movement], params, 0.025)
    assert "plant" not in exact.to_json() and all(t.plant is None for t in evaluation_tasks(exact))
    lag = PlantConfig(actuator_lag_s=0.05)
    spec = EvaluationSpec(None, None, [movement], params, 0.025, plant=lag)
    assert spec.to_json()["plant"]["actuator_lag_s"] == 0.05
    assert [t.plant for t in evaluation_tasks(spec)] == [lag, lag]
    import pickle

    assert pickle.loads(pickle.dumps(evaluation_tasks(spec)[0])).plant == lag  # as a worker receives it
