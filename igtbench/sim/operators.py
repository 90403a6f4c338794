"""Simulated operators on a joystick, for the virtual-operator study (paper Table III, VR rows).

An operator looks at the detector's orientation error to a target and pushes the stick toward
it: ``x_d_dot = sat(gain * e(q_seen)) + noise``, where ``e`` is the rotation vector from the
detector's orientation to the target's (world frame), ``q_seen`` the pose ``delay`` seconds ago
(reaction time), ``sat`` clips the stick's magnitude and the noise is the hand's tremor. Inside
the tolerance the operator lets go. Because they act on what they saw a moment ago, a quick
operator overshoots and corrects. A trial ends once the detector has stayed within the
tolerance for ``hold_s``, or after ``max_duration_s``.

Every participant is drawn from the population of ``configs/study.yaml`` with their own stream
(``SeedSequence(seed).spawn(participants)``); each trial has its own noise stream, the same for
both controllers, so the two are compared on identical operators and identical tremor.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, NotRequired, TypedDict

import numpy as np
from pydantic import Field, model_validator
from scipy.spatial.transform import Rotation

from igtbench.config import ConfigError, StrictModel, load_model
from igtbench.defaults import CONFIG_DIR
from igtbench.limits import MAX_GAIN_PER_S, MAX_REACTION_DELAY_S, MAX_STICK_RAD_S, TARGET_PROBE_DRAWS, at_most
from igtbench.model.robot import Robot
from igtbench.model.world import World

DEFAULT_STUDY_CONFIG = CONFIG_DIR / "study.yaml"


class Range(StrictModel):
    low: float = Field(ge=0.0)
    high: float = Field(ge=0.0)
    log: bool = False  # log-uniform (low > 0) instead of uniform

    @model_validator(mode="after")
    def _ordered(self) -> Range:
        if self.low > self.high or (self.log and self.low <= 0.0):
            raise ValueError("need low <= high (and low > 0 for log)")
        return self

    def draw(self, rng: np.random.Generator) -> float:
        if self.log:
            return float(np.exp(rng.uniform(np.log(self.low), np.log(self.high))))
        return float(rng.uniform(self.low, self.high))


class Population(StrictModel):
    gain_per_s: Range
    delay_s: Range
    noise_rad_s: Range
    saturation_rad_s: Range

    @model_validator(mode="after")
    def _bounded(self) -> Population:
        for name, limit, limit_name in (("gain_per_s", MAX_GAIN_PER_S, "MAX_GAIN_PER_S"),
                                        ("delay_s", MAX_REACTION_DELAY_S, "MAX_REACTION_DELAY_S"),
                                        ("noise_rad_s", MAX_STICK_RAD_S, "MAX_STICK_RAD_S"),
                                        ("saturation_rad_s", MAX_STICK_RAD_S, "MAX_STICK_RAD_S")):
            high = getattr(self, name).high
            if high > limit:
                raise ValueError(f"{name}: high {high:g} is above {limit_name} = {limit:g}")
        return self


class TargetSettings(StrictModel):
    count: Annotated[int, Field(ge=1), at_most("MAX_TARGETS")] = 6
    limit_fraction: float = Field(0.8, gt=0.0, le=1.0)  # targets within this share of the joint range
    # The target pose is at least clearance_low_m from obstacles and at most clearance_high_m
    # (the path ends close to one).
    clearance_low_m: Annotated[float, Field(gt=0.0), at_most("MAX_TARGET_CLEARANCE_M")] = 0.04
    clearance_high_m: Annotated[float, Field(gt=0.0), at_most("MAX_TARGET_CLEARANCE_M")] = 0.09
    min_angle_rad: float = Field(0.5, gt=0.0, le=3.14, description="targets at least this far from the start orientation")
    min_travel_m: float = Field(0.1, gt=0.0, le=10.0, description="a linear task's targets at least this far from the "
                                                                    "start position of the tool point")
    max_draws: Annotated[int, Field(ge=1), at_most("MAX_TARGET_DRAWS")] = 20000
    # The paper's precondition: the detector turns close over an obstacle, so that its closest
    # point moves across it. Each trial then first goes to a via pose (as close as a target),
    # from which the straight path to the target stays close while the closest point on the
    # robot moves at least turn_shift_m on its body.
    turn: bool = False
    turn_shift_m: float = Field(0.2, gt=0.0, le=2.0)
    turn_path_clearance_m: Annotated[float, Field(gt=0.0), at_most("MAX_TARGET_CLEARANCE_M")] = 0.08

    @model_validator(mode="after")
    def _ordered(self) -> TargetSettings:
        if not self.clearance_low_m < self.clearance_high_m:
            raise ValueError(f"clearance_low_m ({self.clearance_low_m:g}) must be below clearance_high_m "
                             f"({self.clearance_high_m:g})")
        if self.count > self.max_draws:
            raise ValueError(f"count ({self.count}) cannot exceed max_draws ({self.max_draws})")
        return self


class StudyConfig(StrictModel):
    participants: Annotated[int, Field(ge=2), at_most("MAX_PARTICIPANTS")] = 21
    trials: Annotated[int, Field(ge=1), at_most("MAX_TRIALS")] = 6
    seed: Annotated[int, Field(ge=0), at_most("MAX_SEED")] = 3
    tolerance_rad: Annotated[float, Field(gt=0.0), at_most("MAX_TOLERANCE_RAD")] = 0.035
    tolerance_m: float = Field(0.01, gt=0.0, le=0.5, description="a linear task's position tolerance")
    hold_s: Annotated[float, Field(ge=0.0), at_most("MAX_TRIAL_DURATION_S")] = 0.5
    max_duration_s: Annotated[float, Field(gt=0.0), at_most("MAX_TRIAL_DURATION_S")] = 25.0
    population: Population
    targets: TargetSettings = Field(default_factory=TargetSettings)

    @model_validator(mode="after")
    def _consistent(self) -> StudyConfig:
        if self.hold_s > self.max_duration_s:
            raise ValueError(f"hold_s ({self.hold_s:g} s) must not exceed max_duration_s ({self.max_duration_s:g} s)")
        if self.population.delay_s.high > self.max_duration_s:
            raise ValueError(f"population.delay_s: a reaction delay of {self.population.delay_s.high:g} s does not fit in "
                             f"a trial of max_duration_s = {self.max_duration_s:g} s")
        if self.tolerance_rad >= self.targets.min_angle_rad:
            raise ValueError(f"tolerance_rad ({self.tolerance_rad:g}) must be below targets.min_angle_rad "
                             f"({self.targets.min_angle_rad:g}): else every trial is reached at t = 0")
        return self


def load_study_config(path: Path | str | None = None) -> StudyConfig:
    return load_model(StudyConfig, path or DEFAULT_STUDY_CONFIG)


class TrialOutcome(TypedDict):
    """What a closed-loop trial achieved (a row of trials.csv)."""

    reached: bool
    time_to_target_s: float  # NaN: not reached
    final_error_rad: float


class OperatorJSON(TypedDict):
    """An :class:`Operator` as a spec stores it (and operators.csv lists it)."""

    participant: int
    gain_per_s: float
    delay_s: float
    noise_rad_s: float
    saturation_rad_s: float


@dataclass(frozen=True)
class Operator:
    """One participant's hand on the joystick."""

    participant: int
    gain_per_s: float
    delay_s: float
    noise_rad_s: float
    saturation_rad_s: float

    def to_json(self) -> OperatorJSON:
        return {"participant": self.participant, "gain_per_s": self.gain_per_s, "delay_s": self.delay_s,
                "noise_rad_s": self.noise_rad_s, "saturation_rad_s": self.saturation_rad_s}


def draw_operators(cfg: StudyConfig) -> list[Operator]:
    pop = cfg.population
    out = []
    for p, stream in enumerate(np.random.SeedSequence(cfg.seed).spawn(cfg.participants)):
        rng = np.random.default_rng(stream)
        out.append(Operator(p, pop.gain_per_s.draw(rng), pop.delay_s.draw(rng), pop.noise_rad_s.draw(rng),
                            pop.saturation_rad_s.draw(rng)))
    return out


def detector_rotation(robot: Robot, q: np.ndarray) -> np.ndarray:
    """The task link's orientation (the C-arm's detector)."""
    return robot.link_pose(q, robot.task_link)[:3, :3]


def orientation_error(robot: Robot, q: np.ndarray, target_rot: np.ndarray) -> np.ndarray:
    """Rotation vector (world frame) turning the detector at ``q`` onto ``target_rot``."""
    return Rotation.from_matrix(target_rot @ detector_rotation(robot, q).T).as_rotvec()


def tool_position(robot: Robot, q: np.ndarray) -> np.ndarray:
    """The task's tool point in world coordinates."""
    pose = robot.link_pose(q, robot.task_link)
    return pose[:3, :3] @ robot.task_point + pose[:3, 3]


@dataclass(frozen=True)
class TaskGoal:
    """Where an operator steers the task to: the task link's orientation and the tool point."""

    rotation: np.ndarray
    position: np.ndarray

    @classmethod
    def at(cls, robot: Robot, q: np.ndarray) -> TaskGoal:
        return cls(detector_rotation(robot, q), tool_position(robot, q))


def task_error(robot: Robot, q: np.ndarray, goal: TaskGoal) -> np.ndarray:
    """The error an operator sees, on the task's axes: the rotation vector to the goal's
    orientation (angular velocity task), the tool point's offset (linear), or both (twist)."""
    kind = robot.task.kind
    parts = []
    if kind != "angular_velocity":
        parts.append(goal.position - tool_position(robot, q))
    if kind != "linear_velocity":
        parts.append(orientation_error(robot, q, goal.rotation))
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def within(robot: Robot, error: np.ndarray, cfg: StudyConfig, factor: float = 1.0) -> bool:
    """Is a task error inside the study's tolerance (``tolerance_m`` on the position part,
    ``tolerance_rad`` on the orientation part)?"""
    kind = robot.task.kind
    if kind == "angular_velocity":
        return bool(np.linalg.norm(error) <= factor * cfg.tolerance_rad)
    if kind == "linear_velocity":
        return bool(np.linalg.norm(error) <= factor * cfg.tolerance_m)
    return bool(np.linalg.norm(error[:3]) <= factor * cfg.tolerance_m and np.linalg.norm(error[3:]) <= factor * cfg.tolerance_rad)


def far_enough(robot: Robot, start: TaskGoal, qs: np.ndarray, t: TargetSettings) -> np.ndarray:
    """Which of the (K, n) poses are targets worth driving to from ``start``: turned at least
    ``min_angle_rad`` (an angular task), moved the tool point at least ``min_travel_m`` (a linear
    one), either (a twist); in one batch of link poses."""
    poses = robot.link_poses(qs)[:, robot.task_link]
    turned = np.linalg.norm(Rotation.from_matrix(poses[:, :3, :3] @ start.rotation.T).as_rotvec(), axis=1)
    kind = robot.task.kind
    if kind == "angular_velocity":
        return turned >= t.min_angle_rad
    moved = np.linalg.norm(poses[:, :3, :3] @ robot.task_point + poses[:, :3, 3] - start.position, axis=1)
    return moved >= t.min_travel_m if kind == "linear_velocity" else (moved >= t.min_travel_m) | (turned >= t.min_angle_rad)


def choose_targets(world: World, cfg: StudyConfig) -> list[np.ndarray]:
    """Target poses close to, but clear of, an obstacle (drawn from the study seed; deterministic).

    On this robot the straight joint path's closest approach is, in practice, its end (the
    distance falls monotonically toward the table), so "the direct path passes close to the
    table" is asked of the target itself: between ``clearance_low_m`` and ``clearance_high_m``.
    An operator who overshoots then heads into the table."""
    t = cfg.targets
    robot, dm = world.robot, world.distances
    lim = robot.limits
    centre, half = (lim.q_max + lim.q_min) / 2, (lim.q_max - lim.q_min) / 2 * t.limit_fraction
    start = world.scenario.start_q.astype(float)
    start_goal = TaskGoal.at(robot, start)
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 1]))
    targets: list[np.ndarray] = []
    seen = [np.inf, -np.inf]  # the clearances of the poses drawn, for the error
    steps = np.linspace(0.0, 1.0, 41)[:, None]
    draw = 0
    while draw < t.max_draws:
        # Batches of draws (the same stream as one draw at a time) and batched distance queries:
        # a narrow band's long search costs a fraction of the pose-by-pose one.
        n = min(TARGET_BATCH, t.max_draws - draw, *([TARGET_PROBE_DRAWS - draw] if draw < TARGET_PROBE_DRAWS else []))
        qs = rng.uniform(centre - half, centre + half, size=(n, len(centre)))
        draw += n
        qs = qs[far_enough(robot, start_goal, qs, t)]
        if len(qs):
            d = dm.min_distances_at(qs)
            seen = [min(seen[0], float(d.min())), max(seen[1], float(d.max()))]
            for q in qs[(t.clearance_low_m <= d) & (d <= t.clearance_high_m)]:
                if dm.min_distances_at(start + steps * (q - start)).min() > 0.0:  # reachable along the direct path
                    targets.append(q)
                    if len(targets) == t.count:
                        return targets
        if draw == TARGET_PROBE_DRAWS and not targets:  # an unachievable band fails fast
            raise ConfigError(f"targets: none of the first TARGET_PROBE_DRAWS = {TARGET_PROBE_DRAWS} poses drawn is "
                              f"{t.clearance_low_m:g} to {t.clearance_high_m:g} m from an obstacle (they were "
                              f"{seen[0]:.3f} to {seen[1]:.3f} m); widen clearance_low_m .. clearance_high_m")
    drawn = f"; the poses drawn were {seen[0]:.3f} to {seen[1]:.3f} m from obstacles" if seen[0] <= seen[1] else ""
    raise ConfigError(f"targets: found only {len(targets)} of {t.count} target poses in {t.max_draws} draws{drawn}; "
                      "widen clearance_low_m .. clearance_high_m")


TARGET_BATCH = 256  # poses drawn and measured per batched query of :func:`choose_targets`


def closest_point_on_body(world: World, q: np.ndarray) -> tuple[int, np.ndarray, float]:
    """The link of the robot's closest point to an obstacle at ``q``, that point in the link's
    frame, and the distance."""
    robot = world.robot
    hd = world.distances.hull_distances(q)
    h = int(np.argmin(hd.distance_m))
    link = int(robot.hull_links[h])
    pose = robot.link_pose(q, link)
    return link, pose[:3, :3].T @ (hd.robot_point[h] - pose[:3, 3]), float(hd.distance_m[h])


def choose_vias(world: World, cfg: StudyConfig, targets: list[np.ndarray]) -> list[np.ndarray]:
    """One via pose per target (``targets.turn``), drawn from the study seed: as close to an
    obstacle as a target, reachable from the start along the straight joint path, and such that
    the straight path from it to the target stays within ``turn_path_clearance_m`` of an
    obstacle (without collision) while the closest point on the robot moves at least
    ``turn_shift_m`` on its body: the operator turns the detector close over the obstacle."""
    t = cfg.targets
    robot, dm = world.robot, world.distances
    lim = robot.limits
    centre, half = (lim.q_max + lim.q_min) / 2, (lim.q_max - lim.q_min) / 2 * t.limit_fraction
    start = world.scenario.start_q.astype(float)
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 4]))
    vias: list[np.ndarray] = []
    for j, target in enumerate(targets):
        t_link, t_point, _ = closest_point_on_body(world, target)
        for _draw in range(t.max_draws):
            # near the target (a turn, not a second journey), within the targets' joint range
            q = np.clip(target + rng.normal(0.0, 0.4, size=robot.n_joints), centre - half, centre + half)
            link, point, d = closest_point_on_body(world, q)
            if not t.clearance_low_m <= d <= t.clearance_high_m or link != t_link:
                continue
            if np.linalg.norm(point - t_point) < t.turn_shift_m:
                continue
            turn = dm.min_distances_at(q + np.linspace(0.0, 1.0, 21)[:, None] * (target - q))
            if turn.min() <= 0.0 or turn.max() > t.turn_path_clearance_m:
                continue
            if dm.min_distances_at(start + np.linspace(0.0, 1.0, 41)[:, None] * (q - start)).min() > 0.0:
                vias.append(q)
                break
        else:
            raise ConfigError(f"targets.turn: no via pose for target {j} in {t.max_draws} draws (the closest point must "
                              f"move {t.turn_shift_m:g} m on the robot along a path within {t.turn_path_clearance_m:g} m "
                              "of an obstacle); lower turn_shift_m or raise turn_path_clearance_m")
    return vias


class OperatorTrial:
    """An operator driving toward one target (through a via pose first, if given): the
    closed-loop input source of the simulator."""

    def __init__(self, index: int, operator: Operator, target_q: np.ndarray, noise_seed: list[int], robot: Robot,
                 cfg: StudyConfig, ts_s: float, via_q: np.ndarray | None = None) -> None:
        self.index = index
        self.operator = operator
        self.target_q = np.asarray(target_q, dtype=float)
        self.target = TaskGoal.at(robot, self.target_q)
        # The goals in order; the operator heads for the next once within twice the tolerance.
        self._goals = ([TaskGoal.at(robot, np.asarray(via_q, float))] if via_q is not None else []) + [self.target]
        self._goal = 0
        self.robot = robot
        self.cfg = cfg
        self.ts_s = ts_s
        self.delay_steps = int(round(operator.delay_s / ts_s))
        self.hold_steps = int(round(cfg.hold_s / ts_s))
        self._noise = np.random.default_rng(np.random.SeedSequence(noise_seed)).normal(
            0.0, 1.0, size=(self.n_steps(ts_s), robot.task_dim))
        self.errors_rad: list[float] = []  # |e| at every sample seen so far (actual, not delayed; m for a linear task)
        self._inside: list[bool] = []  # the actual error within the tolerance, at every sample

    def n_steps(self, ts_s: float) -> int:
        return int(round(self.cfg.max_duration_s / ts_s))

    def desired_at(self, k: int, t_s: float, qs: list[np.ndarray]) -> np.ndarray:
        """The stick at sample k, from the pose the operator saw ``delay`` ago."""
        actual = task_error(self.robot, qs[-1], self.target)
        self.errors_rad.append(float(np.linalg.norm(actual)))
        self._inside.append(within(self.robot, actual, self.cfg))
        seen = qs[max(0, len(qs) - 1 - self.delay_steps)]
        e = task_error(self.robot, seen, self._goals[self._goal])
        if self._goal < len(self._goals) - 1 and within(self.robot, e, self.cfg, 2.0):
            self._goal += 1  # via pose passed: on to the target
            e = task_error(self.robot, seen, self._goals[self._goal])
        if within(self.robot, e, self.cfg):
            return np.zeros(self.robot.task_dim)
        push = self.operator.gain_per_s * e
        mag = float(np.linalg.norm(push))
        if mag > self.operator.saturation_rad_s:
            push *= self.operator.saturation_rad_s / mag
        return push + self.operator.noise_rad_s * self._noise[k]

    def finished(self, k: int) -> bool:
        """Heading for the target (via pose passed) and within its tolerance for the last
        ``hold_steps`` samples."""
        if self._goal < len(self._goals) - 1:
            return False
        recent = self._inside[-(self.hold_steps + 1):]
        return len(recent) == self.hold_steps + 1 and all(recent)

    def outcome(self) -> TrialOutcome:
        """reached, time to target (first sample of the final hold), final error."""
        reached = self.finished(len(self.errors_rad))
        t_reach = (len(self.errors_rad) - 1 - self.hold_steps) * self.ts_s if reached else float("nan")
        return {"reached": bool(reached), "time_to_target_s": float(t_reach),
                "final_error_rad": float(self.errors_rad[-1]) if self.errors_rad else float("nan")}


class TrialJSON(TypedDict):
    """A :class:`TrialSpec` as a study's spec stores it."""

    kind: Literal["operator"]
    index: int
    participant: int
    trial: int
    operator: OperatorJSON
    target_q: list[float]
    noise_seed: list[int]
    study: dict[str, Any]  # the StudyConfig's dump, validated again when read
    via_q: NotRequired[list[float]]


@dataclass(frozen=True)
class TrialSpec:
    """A self-contained description of one operator trial: what a worker needs to rebuild it."""

    index: int
    participant: int
    trial: int
    operator: Operator
    target_q: tuple[float, ...]
    noise_seed: tuple[int, ...]
    study: StudyConfig
    via_q: tuple[float, ...] | None = None  # the pose to turn through first (targets.turn)

    def source(self, robot: Robot, ts_s: float) -> OperatorTrial:
        """The closed-loop input source of this trial."""
        return OperatorTrial(self.index, self.operator, np.asarray(self.target_q, float), list(self.noise_seed),
                             robot, self.study, ts_s, None if self.via_q is None else np.asarray(self.via_q, float))

    def identity(self) -> dict[str, int]:
        """What names this trial in a record: participant and trial (target) number."""
        return {"participant": self.participant, "trial": self.trial}

    def to_json(self) -> TrialJSON:
        spec: TrialJSON = {"kind": "operator", "index": self.index, "participant": self.participant, "trial": self.trial,
                "operator": self.operator.to_json(), "target_q": list(self.target_q),
                "noise_seed": list(self.noise_seed), "study": self.study.model_dump()}
        if self.via_q is not None:
            spec["via_q"] = list(self.via_q)
        return spec

    @classmethod
    def from_json(cls, rec: TrialJSON) -> TrialSpec:
        return cls(int(rec["index"]), int(rec["participant"]), int(rec["trial"]), Operator(**rec["operator"]),
                   tuple(float(v) for v in rec["target_q"]), tuple(int(v) for v in rec["noise_seed"]),
                   StudyConfig.model_validate(rec["study"]),
                   None if rec.get("via_q") is None else tuple(float(v) for v in rec["via_q"]))


def trial_record(participant: Operator, trial: int, target_q: np.ndarray, cfg: StudyConfig,
                 via_q: np.ndarray | None = None) -> TrialJSON:
    """The JSON of one trial's :class:`TrialSpec` (as stored in a study's spec)."""
    return TrialSpec(participant.participant * cfg.trials + trial, participant.participant, trial, participant,
                     tuple(float(v) for v in target_q), (cfg.seed, 2, participant.participant, trial), cfg,
                     None if via_q is None else tuple(float(v) for v in via_q)).to_json()
