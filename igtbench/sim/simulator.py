"""The one time loop: a controller drives the kinematic robot through a movement.

The robot is kinematic, ``q_dot = u`` with u constant over a sample, so ``q(k+1) = q(k) + Ts u(k)``
is exact. The true minimum distance is computed from the real geometry at every sample and at
``substeps`` points in between, so a collision that happens between samples is still counted.
A robot with self-collision pairs (:mod:`igtbench.model.self_collision`) has its self distances
checked at the same poses, and a self-collision counts as a collision.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, cast

import numpy as np

from igtbench.config import ConfigError
from igtbench.control.controllers import Controller, ControlStep
from igtbench.model.robot import Robot
from igtbench.model.world import World

if TYPE_CHECKING:
    from igtbench.sim.movements import MovementJSON
    from igtbench.sim.operators import TrialJSON, TrialOutcome

    SourceJSON = MovementJSON | TrialJSON  # a source as a spec stores it


@dataclass
class Trajectory:
    """Everything one closed-loop run recorded; K samples, horizon N, M tracked points."""

    controller: str
    movement: int
    ts_s: float
    t_s: np.ndarray  # (K,)
    q: np.ndarray  # (K + 1, n): q[k] at t_k, q[K] after the last input (n joints)
    u: np.ndarray  # (K, n) applied inputs
    xd: np.ndarray  # (K, m) desired task velocity (m task axes: the C-arm's detector angular velocity)
    xe_dot: np.ndarray  # (K, m) achieved task velocity J(q_k) u_k
    distance_m: np.ndarray  # (K + 1,) true minimum distance at each sample
    interval_min_distance_m: np.ndarray  # (K,) true minimum over [t_k, t_k+1] (substeps)
    points_world: np.ndarray  # (K, M, 3) tracked points
    points_link: np.ndarray  # (K, M, 3) the same points in the coordinates of their links
    point_links: np.ndarray  # (M,) link of each tracked point
    n_current_points: int  # the first n_current_points of the M are current closest points
    point_distances_m: np.ndarray  # (K, M)
    plans: np.ndarray  # (K, N, n)
    predicted_min_distance_m: np.ndarray | None  # (K, N): min over points of its distance model, i = 1..N
    step_ms: np.ndarray  # (K,) wall time of each controller step (distances, Alg. 1-3, QP)
    timings_ms: np.ndarray  # (K, 4): distances, points (Alg. 1-3), QP build, QP solve
    success: np.ndarray  # (K,) bool
    qp_fallback: np.ndarray | None = None  # (K,) bool: solved by the fallback solver
    self_distance_m: np.ndarray | None = None  # (K + 1,) smallest self-pair distance (None: no pairs)
    self_interval_min_m: np.ndarray | None = None  # (K,) its minimum over [t_k, t_k+1]
    task_kind: str = "angular_velocity"  # what xd and xe_dot are (igtbench.model.specs.TaskSpec)
    qp_recovered: np.ndarray | None = None  # (K,) bool: failed, and the recovery QP gave the plan
    point_selection: str | None = None  # the point selection the controller ran (None: no point model)

    @property
    def steps(self) -> int:
        return len(self.t_s)

    @property
    def collided(self) -> bool:
        """Any obstacle or self collision, at a sample or between samples."""
        return bool(self.interval_min_distance_m.min() < 0.0 or self.distance_m.min() < 0.0 or self.self_collided)

    @property
    def self_collided(self) -> bool:
        if self.self_interval_min_m is None or self.self_distance_m is None:
            return False
        return bool(self.self_interval_min_m.min(initial=np.inf) < 0.0 or self.self_distance_m.min() < 0.0)

    @property
    def self_min_distance_m(self) -> float | None:
        if self.self_interval_min_m is None or self.self_distance_m is None:
            return None
        return float(min(self.self_interval_min_m.min(initial=np.inf), self.self_distance_m.min()))

    @property
    def min_distance_m(self) -> float:
        return float(min(self.interval_min_distance_m.min(), self.distance_m.min()))

    @property
    def qp_failures(self) -> int:
        return int((~self.success).sum())

    @property
    def qp_fallbacks(self) -> int:
        return 0 if self.qp_fallback is None else int(self.qp_fallback.sum())

    @property
    def qp_recoveries(self) -> int:
        return 0 if self.qp_recovered is None else int(self.qp_recovered.sum())


class InputSource(Protocol):
    """What drives a run: a :class:`Movement` (open loop) or a closed-loop operator
    (:class:`igtbench.sim.operators.OperatorTrial`)."""

    @property
    def index(self) -> int: ...

    def n_steps(self, ts_s: float) -> int:
        """Samples at most."""

    def desired_at(self, k: int, t_s: float, qs: list[np.ndarray]) -> np.ndarray:
        """x_d_dot at sample k, given the poses q_0 .. q_k so far."""

    def finished(self, k: int) -> bool:
        """Stop after sample k?"""

    def outcome(self) -> TrialOutcome | None:
        """After the run: what a closed-loop trial achieved (None for an open-loop movement)."""


class SourceSpec(Protocol):
    """A typed, picklable description of a run's input: a :class:`~igtbench.sim.movements.Movement`
    or an operator :class:`~igtbench.sim.operators.TrialSpec`."""

    @property
    def index(self) -> int: ...

    def source(self, robot: Robot, ts_s: float) -> InputSource:
        """The input source to simulate (fresh per run: an operator trial keeps state)."""

    def identity(self) -> dict[str, int]:
        """Fields that name the run in its record beyond the index (an operator trial's participant and trial)."""

    def to_json(self) -> SourceJSON: ...


def source_from_json(rec: SourceJSON) -> SourceSpec:
    """The spec a stored record describes (the one place that reads a spec's JSON ``kind``)."""
    if rec.get("kind") == "operator":
        from igtbench.sim.operators import TrialSpec

        return TrialSpec.from_json(cast("TrialJSON", rec))
    from igtbench.sim.movements import Movement

    return Movement.from_json(cast("MovementJSON", rec))


@dataclass
class Sample:
    """One closed-loop sample: the controller's step at q(k) and the true distances it led to."""

    step: ControlStep
    q_next: np.ndarray
    interval_min_distance_m: float  # true minimum over [t_k, t_k+1] (the substeps, both ends)
    distance_next_m: float  # true minimum distance at q(k+1)
    self_interval_min_m: float | None = None  # the same for the self pairs (None: no pairs)
    self_distance_next_m: float | None = None


def interval_poses(q: np.ndarray, q_next: np.ndarray, substeps: int) -> np.ndarray:
    """The poses at which the sampled interval (q, q_next] is checked: the substeps, then q_next."""
    return np.vstack([q + (q_next - q) * s / substeps for s in range(1, substeps)] + [q_next])


def _sample(step: ControlStep, q_next: np.ndarray, d_interval: np.ndarray, d_now_m: float, substeps: int) -> Sample:
    """A :class:`Sample` from the true distances at :func:`interval_poses`."""
    d_between = float(d_interval[:-1].min()) if substeps > 1 else np.inf
    d_next = float(d_interval[-1])
    return Sample(step, q_next, min(d_between, d_next, d_now_m), d_next)


def advance(world: World, controller: Controller, q: np.ndarray, xd: np.ndarray, u_last: np.ndarray,
            u_last2: np.ndarray, d_now_m: float, substeps: int = 4) -> Sample:
    """One sample of the loop: the controller step at ``q`` (true distance ``d_now_m``), the exact
    kinematic update and the true distance over the sampled interval. Shared by :func:`simulate`
    and the live session of ``igtbench teleop``, so both measure the same way."""
    step = controller.step(q, xd, u_last, u_last2)
    q_next = q + controller.ts_s * step.u
    # The sampled interval (q, q_next] in one batched query: the substeps, then q_next.
    poses = interval_poses(q, q_next, substeps)
    sample = _sample(step, q_next, world.distances.min_distances_at(poses), d_now_m, substeps)
    if world.self_collision is not None:
        d_self = world.self_collision.min_distances_at(poses)
        sample.self_interval_min_m = float(min(d_self.min(), world.self_collision.min_distance(q)))
        sample.self_distance_next_m = float(d_self[-1])
    return sample


INTERVAL_BATCH = 32  # sampled intervals per batched true-distance query of simulate (each answer is as alone)


class Recorder:
    """Collects the samples of one run from the start pose ``q0`` and builds its :class:`Trajectory`."""

    def __init__(self, world: World, controller: Controller, q0: np.ndarray, d0_m: float) -> None:
        self.world, self.controller = world, controller
        self.qs = [np.asarray(q0, dtype=float).copy()]
        self.d_true = [d0_m]
        sc = world.self_collision
        self.d_self: list[float] | None = None if sc is None else [sc.min_distance(self.qs[0])]
        self.d_self_interval: list[float] = []
        self.rec: dict[str, list] = {k: [] for k in ("t", "u", "xd", "xe", "dint", "pts", "pd", "plan", "pred", "ms",
                                                      "tim", "ok", "fb", "rec")}

    @property
    def steps(self) -> int:
        return len(self.rec["t"])

    def add(self, t: float, q: np.ndarray, xd: np.ndarray, sample: Sample) -> None:
        step, rec = sample.step, self.rec
        tm = step.timings
        rec["t"].append(t)
        rec["u"].append(step.u)
        rec["xd"].append(xd)
        rec["xe"].append(self.world.robot.jacobian(q) @ step.u)
        rec["dint"].append(sample.interval_min_distance_m)
        rec["pts"].append(step.points.points_world)
        rec["pd"].append(step.points.distances_m)
        rec["plan"].append(step.plan)
        pred = step.predicted_distances_m
        rec["pred"].append(None if pred is None else pred.min(axis=1, initial=np.inf))
        rec["ms"].append(tm.total_ms)
        rec["tim"].append([tm.distances_ms, tm.points_ms, tm.qp_build_ms, tm.qp_solve_ms])
        rec["ok"].append(step.success)
        rec["fb"].append(step.fallback)
        rec["rec"].append(step.recovered)
        self.qs.append(sample.q_next.copy())
        self.d_true.append(sample.distance_next_m)
        if self.d_self is not None:
            assert sample.self_interval_min_m is not None and sample.self_distance_next_m is not None
            self.d_self_interval.append(sample.self_interval_min_m)
            self.d_self.append(sample.self_distance_next_m)

    def trajectory(self, index: int) -> Trajectory:
        """The run so far as a :class:`Trajectory` (at least one sample)."""
        controller, rec, qs = self.controller, self.rec, self.qs
        # The tracked points in the coordinates of their links, for all samples in one batched call.
        points_world = np.array(rec["pts"])
        poses = self.world.robot.link_poses(np.array(qs[:-1]))[:, controller.point_links]  # (K, M, 4, 4)
        points_link = np.einsum("kmba,kmb->kma", poses[..., :3, :3], points_world - poses[..., :3, 3])
        return Trajectory(
            controller=controller.name,
            movement=index,
            ts_s=controller.ts_s,
            t_s=np.array(rec["t"]),
            q=np.array(qs),
            u=np.array(rec["u"]),
            xd=np.array(rec["xd"]),
            xe_dot=np.array(rec["xe"]),
            distance_m=np.array(self.d_true),
            interval_min_distance_m=np.array(rec["dint"]),
            points_world=points_world,
            points_link=points_link,
            point_links=np.array(controller.point_links, dtype=int),
            n_current_points=controller.n_current_points,
            point_distances_m=np.array(rec["pd"]),
            plans=np.array(rec["plan"]),
            predicted_min_distance_m=None if any(p is None for p in rec["pred"]) else np.array(rec["pred"]),
            step_ms=np.array(rec["ms"]),
            timings_ms=np.array(rec["tim"]),
            success=np.array(rec["ok"], dtype=bool),
            qp_fallback=np.array(rec["fb"], dtype=bool),
            self_distance_m=None if self.d_self is None else np.array(self.d_self),
            self_interval_min_m=None if self.d_self is None else np.array(self.d_self_interval),
            task_kind=self.world.robot.task.kind,
            point_selection=_selection_name(controller),
            qp_recovered=np.array(rec["rec"], dtype=bool),
        )


def simulate(world: World, controller: Controller, movement: InputSource, substeps: int = 4) -> Trajectory:
    """Run ``controller`` on ``movement`` (any :class:`InputSource`) from the scenario's start pose.

    The same samples as :func:`advance` in a loop: nothing in the loop reads the true distances,
    so those of the sampled intervals are asked for afterwards, many intervals per query."""
    ts = controller.ts_s
    n_steps = movement.n_steps(ts)
    controller.reset()
    nj = world.robot.n_joints
    q = world.scenario.start_q.astype(float).copy()
    u_last = np.zeros(nj)
    u_last2 = np.zeros(nj)
    qs = [q.copy()]
    steps: list[tuple[float, np.ndarray, np.ndarray, ControlStep, np.ndarray]] = []  # t, q, xd, step, q_next
    for k in range(n_steps):
        t = k * ts
        xd = movement.desired_at(k, t, qs)
        if k == 0 and np.shape(xd) != (world.robot.task_dim,):
            raise ConfigError(f"the input has {np.size(xd)} task axes but robot '{world.robot.name}' commands "
                              f"{world.robot.task_dim} ({world.robot.task.kind})")
        step = controller.step(q, xd, u_last, u_last2)
        q_next = q + controller.ts_s * step.u
        steps.append((t, q, xd, step, q_next))
        qs.append(q_next.copy())
        q = q_next
        u_last2, u_last = u_last, step.u
        if movement.finished(k):
            break
    recorder = Recorder(world, controller, qs[0], world.distances.min_distance(qs[0]))
    for start in range(0, len(steps), INTERVAL_BATCH):
        chunk = steps[start:start + INTERVAL_BATCH]
        d = world.distances.min_distances_at(np.vstack([interval_poses(q, q_next, substeps)
                                                        for _, q, _, _, q_next in chunk])).reshape(len(chunk), substeps)
        d_self = None if world.self_collision is None else world.self_collision.min_distances_at(
            np.vstack([interval_poses(q, q_next, substeps) for _, q, _, _, q_next in chunk])).reshape(len(chunk), substeps)
        for i, ((t, q, xd, step, q_next), d_interval) in enumerate(zip(chunk, d, strict=True)):
            sample = _sample(step, q_next, d_interval, recorder.d_true[-1], substeps)
            if d_self is not None and recorder.d_self is not None:
                sample.self_interval_min_m = float(min(d_self[i].min(), recorder.d_self[-1]))
                sample.self_distance_next_m = float(d_self[i][-1])
            recorder.add(t, q, xd, sample)
    return recorder.trajectory(movement.index)


def _selection_name(controller: Any) -> str | None:
    """The name of the point selection a controller runs (an MPC's ``point_selection``), if any."""
    selection = getattr(controller, "point_selection", None)
    return None if selection is None else str(selection)
