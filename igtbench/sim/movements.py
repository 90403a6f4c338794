"""Random joystick movements: consecutive step inputs of the desired task velocity.

The task is the robot file's (the C-arm's detector angular velocity; an arm's tool velocity or
twist): a set has ``axes`` components per segment, in the task's units (rad/s or m/s), and the
simulator refuses a set whose axes differ from the robot's task.

Each movement has its own random stream, ``SeedSequence(seed).spawn(count)[i]``, so a set is a
pure function of (seed, count, settings) and movement i does not depend on how many others exist.
Defaults (chosen with :func:`challenge_rate`, see docs/model.md): four segments of 2.5 s with
components uniform in [-0.25, 0.25] rad/s, from the scenario's start pose.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, TypedDict

import numpy as np
import yaml
from pydantic import Field, model_validator

from igtbench.config import ConfigError, StrictModel, parse_model, read_yaml
from igtbench.defaults import NEAR_OBSTACLE_M, SAMPLE_TIME_S
from igtbench.io import write_atomic
from igtbench.limits import (
    MAX_CONFIG_BYTES,
    MAX_MOVEMENT_DURATION_S,
    MAX_MOVEMENTS,
    MAX_SEED,
    MAX_SEGMENTS,
    MAX_SET_DURATION_S,
)
from igtbench.model.world import World


class MovementJSON(TypedDict):
    """A movement as a spec stores it."""

    index: int
    segments_rad_s: list[list[float]]  # one step input per row, a speed per task axis
    segment_duration_s: float

TS_S = SAMPLE_TIME_S  # the default controller sample time [s]


class MovementSettings(StrictModel):
    segments: int = Field(4, ge=1, le=MAX_SEGMENTS)
    segment_duration_s: float = Field(2.5, ge=TS_S, le=MAX_MOVEMENT_DURATION_S, description="at least one control sample")
    speed_max_rad_s: float = Field(0.25, gt=0.0, le=10.0, description="per component, in the task's units")
    axes: int = Field(3, ge=1, le=6, description="task axes per segment (the robot's task dimension)")

    @model_validator(mode="after")
    def _bounded(self) -> MovementSettings:
        duration = self.segments * self.segment_duration_s
        if duration > MAX_MOVEMENT_DURATION_S:
            raise ValueError(f"a movement of {self.segments} segments of {self.segment_duration_s:g} s lasts "
                             f"{duration:g} s, more than MAX_MOVEMENT_DURATION_S = {MAX_MOVEMENT_DURATION_S:g}")
        return self


@dataclass(frozen=True)
class Movement:
    index: int
    segments_rad_s: np.ndarray  # (n_segments, axes) desired task velocity per segment
    segment_duration_s: float

    @property
    def duration_s(self) -> float:
        return self.segment_duration_s * len(self.segments_rad_s)

    def n_steps(self, ts_s: float = TS_S) -> int:
        return int(round(self.duration_s / ts_s))

    def desired(self, t_s: float) -> np.ndarray:
        """x_d_dot at time ``t_s`` (held after the last segment)."""
        i = min(int(np.floor(t_s / self.segment_duration_s + 1e-9)), len(self.segments_rad_s) - 1)
        return self.segments_rad_s[i]

    def desired_at(self, k: int, t_s: float, qs: list[np.ndarray]) -> np.ndarray:
        """The simulator's input-source interface: open loop, so the poses ``qs`` are unused."""
        return self.desired(t_s)

    def finished(self, k: int) -> bool:
        return False

    def outcome(self) -> None:
        """An open-loop movement has no goal to reach."""
        return None

    def source(self, robot: object = None, ts_s: float = TS_S) -> Movement:
        """The input source of this movement: itself (open loop)."""
        return self

    def identity(self) -> dict[str, int]:
        """What names this movement in a record beyond its index: nothing."""
        return {}

    def to_json(self) -> MovementJSON:
        return {"index": self.index, "segments_rad_s": self.segments_rad_s.tolist(),
                "segment_duration_s": self.segment_duration_s}

    @classmethod
    def from_json(cls, rec: MovementJSON) -> Movement:
        return cls(int(rec["index"]), np.asarray(rec["segments_rad_s"], float), float(rec["segment_duration_s"]))


@dataclass(frozen=True)
class MovementSet:
    seed: int
    settings: MovementSettings
    movements: list[Movement] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.movements)


def generate_movements(count: int, seed: int, settings: MovementSettings | None = None) -> MovementSet:
    """``count`` movements, movement i drawn from ``SeedSequence(seed).spawn(count)[i]``."""
    if count < 1:
        raise ConfigError(f"--count: must be at least 1, got {count}")
    if count > MAX_MOVEMENTS:
        raise ConfigError(f"--count: {count} movements, more than MAX_MOVEMENTS = {MAX_MOVEMENTS}")
    if not 0 <= seed <= MAX_SEED:
        raise ConfigError(f"--seed: must be in [0, MAX_SEED = {MAX_SEED}], got {seed}")
    settings = settings or MovementSettings()
    total = count * settings.segments * settings.segment_duration_s
    if total > MAX_SET_DURATION_S:
        raise ConfigError(f"--count: {count} movements of {settings.segments * settings.segment_duration_s:g} s last "
                          f"{total:g} s in all, more than MAX_SET_DURATION_S = {MAX_SET_DURATION_S:g}")
    streams = np.random.SeedSequence(seed).spawn(count)
    movements = []
    for i, stream in enumerate(streams):
        rng = np.random.default_rng(stream)
        seg = rng.uniform(-settings.speed_max_rad_s, settings.speed_max_rad_s, size=(settings.segments, settings.axes))
        movements.append(Movement(i, seg, settings.segment_duration_s))
    return MovementSet(seed, settings, movements)


Speed = Annotated[float, Field(ge=-10.0, le=10.0)]


class _MovementEntry(StrictModel):
    index: int = Field(ge=0)
    segments_rad_s: list[list[Speed]] = Field(min_length=1, max_length=MAX_SEGMENTS)


class _MovementFile(StrictModel):
    seed: int = Field(ge=0, le=MAX_SEED)
    settings: MovementSettings
    movements: list[_MovementEntry] = Field(min_length=1, max_length=MAX_MOVEMENTS)

    @model_validator(mode="after")
    def _unique(self) -> _MovementFile:
        seen: set[int] = set()
        total_s = 0.0
        for e in self.movements:
            if e.index in seen:
                raise ValueError(f"movements: index {e.index} given twice (each run is keyed by its index)")
            seen.add(e.index)
            widths = {len(row) for row in e.segments_rad_s}
            if widths != {self.settings.axes}:
                raise ValueError(f"movements: movement {e.index} has segments of {sorted(widths)} components, "
                                 f"not settings.axes = {self.settings.axes}")
            duration = len(e.segments_rad_s) * self.settings.segment_duration_s
            if duration > MAX_MOVEMENT_DURATION_S:
                raise ValueError(f"movements: movement {e.index} lasts {duration:g} s ({len(e.segments_rad_s)} segments), "
                                 f"more than MAX_MOVEMENT_DURATION_S = {MAX_MOVEMENT_DURATION_S:g}")
            total_s += duration
        if total_s > MAX_SET_DURATION_S:
            raise ValueError(f"movements: {total_s:g} s in all, more than MAX_SET_DURATION_S = {MAX_SET_DURATION_S:g}")
        return self


def movements_text(movement_set: MovementSet) -> str:
    """The YAML of a movement set, as :func:`save_movements` writes it; a set whose file would
    exceed MAX_CONFIG_BYTES (so could not be read back) is refused."""
    data = {
        "seed": int(movement_set.seed),
        "settings": movement_set.settings.model_dump(),
        "movements": [
            {"index": m.index, "segments_rad_s": [[float(v) for v in row] for row in m.segments_rad_s]}
            for m in movement_set.movements
        ],
    }
    text = yaml.safe_dump(data, sort_keys=False)
    if len(text.encode("utf-8")) > MAX_CONFIG_BYTES:
        raise ConfigError(f"--count: {len(movement_set)} movements make a file of {len(text.encode('utf-8'))} bytes, "
                          f"more than MAX_CONFIG_BYTES = {MAX_CONFIG_BYTES} (evaluate and tune generate larger sets "
                          "from --count and --seed without a file)")
    return text


def save_movements(movement_set: MovementSet, path: Path) -> None:
    write_atomic(Path(path), movements_text(movement_set))


def load_movements(path: Path | str) -> MovementSet:
    spec = parse_model(_MovementFile, read_yaml(path), str(path))
    movements = [
        Movement(e.index, np.asarray(e.segments_rad_s, dtype=float), spec.settings.segment_duration_s)
        for e in spec.movements
    ]
    return MovementSet(spec.seed, spec.settings, movements)


# --------------------------------------------------------------------------- challenge rate


@dataclass(frozen=True)
class IdealRun:
    """A movement followed with ideal tracking and no collision avoidance."""

    index: int
    min_distance_m: float
    collided: bool
    near_share: float = 0.0  # share of the samples within d_min of an obstacle (in collision included)


def ideal_tracking_run(world: World, movement: Movement, ts_s: float = TS_S, substeps: int = 2,
                       d_min_m: float = NEAR_OBSTACLE_M) -> IdealRun:
    """Follow x_d_dot exactly where the joint velocity and position limits allow, ignoring obstacles.

    u = least-squares solution of J(q) u = x_d_dot, scaled down uniformly to the velocity limit;
    q is clamped at its position limits. Distances are checked ``substeps`` times per sample.
    """
    robot = world.robot
    lim = robot.limits
    q = world.scenario.start_q.copy()
    d_min = world.distances.min_distance(q)
    near = 0
    for k in range(movement.n_steps(ts_s)):
        u = np.linalg.lstsq(robot.jacobian(q), movement.desired(k * ts_s), rcond=1e-6)[0]
        scale = np.max(np.abs(u) / lim.v_max)
        if scale > 1.0:
            u = u / scale
        q_next = np.clip(q + ts_s * u, lim.q_min, lim.q_max)
        d_steps = world.distances.min_distances_at(np.array([q + (q_next - q) * s / substeps for s in range(1, substeps + 1)]))
        d_min = min(d_min, float(d_steps.min()))
        near += bool(d_steps[-1] <= d_min_m)
        q = q_next
    return IdealRun(movement.index, d_min, d_min < 0.0, near / max(movement.n_steps(ts_s), 1))


def challenge_rate(world: World, movement_set: MovementSet) -> tuple[float, list[IdealRun]]:
    """Share of movements that hit an obstacle with ideal tracking and no avoidance."""
    check_axes(world, movement_set.settings.axes)
    runs = [ideal_tracking_run(world, m) for m in movement_set.movements]
    return float(np.mean([r.collided for r in runs])), runs


def check_axes(world: World, axes: int) -> None:
    """Refuse movements whose axes are not the robot's task axes, in one line."""
    task = world.robot.task
    if axes != task.dim:
        raise ConfigError(f"movements have {axes} axes per segment but robot '{world.robot.name}' commands "
                          f"{task.dim} ({task.kind}); generate them with axes: {task.dim}")


def settings_for(world: World, settings: MovementSettings | None = None) -> MovementSettings:
    """``settings`` (default: the defaults) with the robot's task axes."""
    settings = settings or MovementSettings()
    return settings if settings.axes == world.robot.task_dim else settings.model_copy(update={"axes": world.robot.task_dim})
