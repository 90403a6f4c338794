"""Plant mismatch: what a real C-arm adds to the kinematic plant ``q_dot = u``, unknown to the controller.

The controller's model is exact by default (:func:`igtbench.sim.simulator.simulate`). A
:class:`PlantConfig` adds, each on its own or together:

- a first-order actuator lag: each joint's velocity v follows the input it is given with time
  constant ``actuator_lag_s``, ``v_dot = (u - v) / tau``. For an input held over a sample it is
  integrated exactly: ``v(t) = u + (v0 - u) e^(-t/tau)``, ``q(t) = q0 + u t + (v0 - u) tau (1 - e^(-t/tau))``;
- an input delay of ``input_delay_samples`` samples: the plant is given the input the controller
  sent that many samples before (zeros at the start);
- joint-encoder noise: the controller measures ``q + n``, n Gaussian with standard deviation
  ``encoder_noise_rad`` per joint, from one stream per movement (``SeedSequence(seed).spawn(n)[i]``
  for movement i, the project's convention), so the same seed gives the same noise;
- an obstacle-pose error: the true obstacles lie ``obstacle_offset_m`` away from where the
  controller's scene has them (:func:`offset_world`); the simulator measures the true ones.

The run's record holds the true poses, the commanded inputs (what the controller sent; the
smoothness metrics score those) and the achieved detector velocity ``J(q_k) (q_{k+1} - q_k) / Ts``.
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import Field

from igtbench.config import StrictModel
from igtbench.control.controllers import Controller
from igtbench.model.geometry import convex_hull
from igtbench.model.scenario import Scenario
from igtbench.model.world import World, build_world
from igtbench.sim.simulator import InputSource, Recorder, Trajectory, _sample

MAX_OFFSET_M = 0.05


class PlantConfig(StrictModel):
    """The plant's departures from the controller's model (all zero: the exact plant)."""

    actuator_lag_s: float = Field(0.0, ge=0.0, le=1.0, description="first-order time constant of each joint's velocity")
    input_delay_samples: int = Field(0, ge=0, le=5, description="samples between the controller's input and the plant's")
    encoder_noise_rad: float = Field(0.0, ge=0.0, le=0.01, description="standard deviation of each measured joint angle")
    obstacle_offset_m: tuple[Annotated[float, Field(ge=-MAX_OFFSET_M, le=MAX_OFFSET_M)], ...] = Field(
        (0.0, 0.0, 0.0), min_length=3, max_length=3,
        description="where the true obstacles lie relative to the controller's (x, y, z)")
    seed: int = Field(0, ge=0, le=2**32 - 1, description="of the encoder noise (one stream per movement)")

    @property
    def exact(self) -> bool:
        return (self.actuator_lag_s == 0.0 and self.input_delay_samples == 0 and self.encoder_noise_rad == 0.0
                and not any(self.obstacle_offset_m))


class Plant:
    """One run's plant state: the joints' velocities, the delayed inputs, the noise stream."""

    def __init__(self, cfg: PlantConfig, n_joints: int, movement_index: int) -> None:
        self.cfg = cfg
        self.v = np.zeros(n_joints)
        self.queue = [np.zeros(n_joints) for _ in range(cfg.input_delay_samples)]
        self.rng = np.random.default_rng(np.random.SeedSequence(cfg.seed, spawn_key=(int(movement_index),)))

    def measure(self, q: np.ndarray) -> np.ndarray:
        """The encoders' reading of the true pose ``q``."""
        if self.cfg.encoder_noise_rad == 0.0:
            return q.copy()
        return q + self.rng.normal(0.0, self.cfg.encoder_noise_rad, len(q))

    def advance(self, q: np.ndarray, u: np.ndarray, ts_s: float, fractions: np.ndarray) -> np.ndarray:
        """The controller sends ``u`` for one sample from the true pose ``q``: the poses at
        ``fractions`` of the sample ((F, n); the last fraction 1 is q(k+1)); updates the state."""
        self.queue.append(np.asarray(u, dtype=float).copy())
        applied = self.queue.pop(0)
        t = np.asarray(fractions, dtype=float)[:, None] * ts_s
        tau = self.cfg.actuator_lag_s
        if tau == 0.0:
            poses = q + applied * t
            self.v = applied.copy()
        else:
            decay = np.exp(-t / tau)
            poses = q + applied * t + (self.v - applied) * tau * (1.0 - decay)
            self.v = applied + (self.v - applied) * np.exp(-ts_s / tau)
        return poses


def offset_world(world: World, offset_m: tuple[float, ...] | np.ndarray) -> World:
    """``world`` with every obstacle moved by ``offset_m``: where the true obstacles are when the
    controller's scene is off by that much (the start pose must still be clear of them)."""
    sc = world.scenario
    shifted = Scenario(sc.name, list(sc.obstacle_names), [convex_hull(m.vertices + np.asarray(offset_m, dtype=float))
                                                          for m in sc.meshes], sc.start_q.copy(),
                       f"{sc.source} (obstacles moved by {list(offset_m)} m)")
    return build_world(world.robot, shifted)


def simulate_with_plant(world: World, controller: Controller, movement: InputSource, plant: PlantConfig,
                        substeps: int = 4) -> Trajectory:
    """Like :func:`igtbench.sim.simulator.simulate`, on the plant ``plant`` describes; ``world``
    is the true one (the controller keeps its own: :func:`offset_world` for a pose error)."""
    ts = controller.ts_s
    n_steps = movement.n_steps(ts)
    controller.reset()
    nj = world.robot.n_joints
    state = Plant(plant, nj, movement.index)
    q = world.scenario.start_q.astype(float).copy()
    u_last, u_last2 = np.zeros(nj), np.zeros(nj)
    qs = [q.copy()]
    recorder = Recorder(world, controller, q, world.distances.min_distance(q))
    achieved = []
    fractions = np.arange(1, substeps + 1) / substeps
    for k in range(n_steps):
        t = k * ts
        xd = movement.desired_at(k, t, qs)
        step = controller.step(state.measure(q), xd, u_last, u_last2)
        poses = state.advance(q, step.u, ts, fractions)
        q_next = poses[-1].copy()
        sample: Any = _sample(step, q_next, world.distances.min_distances_at(poses), recorder.d_true[-1], substeps)
        self_pairs = getattr(world, "self_collision", None)  # a robot that can hit itself: its pairs too
        if self_pairs is not None:
            d_self = self_pairs.min_distances_at(poses)
            kept: Any = recorder
            sample.self_interval_min_m = float(min(d_self.min(), kept.d_self[-1]))
            sample.self_distance_next_m = float(d_self[-1])
        recorder.add(t, q, xd, sample)
        achieved.append(world.robot.jacobian(q) @ ((q_next - q) / ts))
        qs.append(q_next.copy())
        q = q_next
        u_last2, u_last = u_last, step.u
        if movement.finished(k):
            break
    traj = recorder.trajectory(movement.index)
    traj.xe_dot = np.array(achieved)
    return traj
