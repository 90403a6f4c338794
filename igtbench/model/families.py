"""Scene families: scenes drawn from a declared distribution around a base scene.

A family file (:class:`SceneFamily`) names a base scenario and a robot, and states ranges: per
obstacle of the base an offset of its position and orientation and a scale of its size; extra
boxes (drapes, equipment) in a region; an offset of the start pose. Every draw is uniform within
its range. Scene i of a family with seed S uses its own stream, ``SeedSequence(S).spawn(K)[i]``,
so scene i is the same whatever K. A draw whose start pose lies outside the joint limits or closer
than ``start_clearance_m`` to an obstacle (inside a margin) is drawn again from the same stream,
up to ``max_tries`` times; the tries are reported.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import Field, model_validator

from igtbench.config import ConfigError, StrictModel, load_model
from igtbench.model.robot import Robot
from igtbench.model.scenario import Scenario
from igtbench.model.specs import ScenarioSpec, load_scenario_spec
from igtbench.model.world import build_world

Bound = Annotated[float, Field(ge=-10.0, le=10.0)]


class Range(StrictModel):
    """A uniform draw in [low, high] (equal ends: a fixed value)."""

    low: Bound
    high: Bound

    @model_validator(mode="before")
    @classmethod
    def _from_pair(cls, data: Any) -> Any:
        if isinstance(data, list | tuple) and len(data) == 2:
            return {"low": data[0], "high": data[1]}
        return data

    @model_validator(mode="after")
    def _ordered(self) -> Range:
        if self.low > self.high:
            raise ValueError(f"a range [low, high] needs low <= high, got [{self.low}, {self.high}]")
        return self

    def draw(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.low, self.high))


Vec3Range = tuple[Range, Range, Range]


class ObstacleChange(StrictModel):
    """How one obstacle of the base scene varies: offsets added to its position and rpy, and a
    factor on its primitive's dimensions (box size; cylinder radii and length)."""

    position_m: Vec3Range | None = None
    rpy_rad: Vec3Range | None = None
    scale: Range | None = None


class ExtraBoxes(StrictModel):
    """Boxes added near the detector's path: how many, their size, position and orientation."""

    count: tuple[Annotated[int, Field(ge=0, le=20)], Annotated[int, Field(ge=0, le=20)]]
    size_m: Vec3Range
    position_m: Vec3Range
    rpy_rad: Vec3Range | None = None
    name: str = "box"

    @model_validator(mode="after")
    def _valid(self) -> ExtraBoxes:
        if self.count[0] > self.count[1]:
            raise ValueError(f"count: [low, high] needs low <= high, got {list(self.count)}")
        if min(r.low for r in self.size_m) <= 0.0:
            raise ValueError("size_m: sizes must be positive")
        return self


class SceneFamily(StrictModel):
    """A distribution of scenes around a base scene (paths relative to the family file)."""

    name: str = Field(pattern=r"^[A-Za-z0-9_-]{1,40}$")
    base: str = Field(description="the base scenario file")
    robot: str = Field(description="the robot file the start poses are checked with")
    start_clearance_m: float = Field(gt=0.0, le=0.5, description="every scene's start at least this far from every obstacle")
    obstacles: dict[str, ObstacleChange] = Field(default_factory=dict)
    extra_boxes: ExtraBoxes | None = None
    start_q_rad: list[Range] | None = Field(None, description="offsets added to the base start pose, one per joint")
    max_tries: int = Field(200, ge=1, le=10_000)


@dataclass(frozen=True)
class DrawnScene:
    """One scene of a family: its scenario, the tries it took, its start clearance and nearest pair."""

    index: int
    spec: ScenarioSpec
    tries: int
    start_clearance_m: float
    nearest: str


def load_family(path: Path | str) -> tuple[SceneFamily, ScenarioSpec, Robot]:
    """The family, its base scenario and its robot (each checked)."""
    path = Path(path)
    family = load_model(SceneFamily, path)
    base = load_scenario_spec(path.parent / family.base)
    robot = Robot.from_file(path.parent / family.robot)
    names = [o.name for o in base.obstacles]
    unknown = sorted(set(family.obstacles) - set(names))
    if unknown:
        raise ConfigError(f"{path}: obstacles: {', '.join(unknown)} not in the base scene ({', '.join(names)})")
    if family.start_q_rad is not None and len(family.start_q_rad) != robot.n_joints:
        raise ConfigError(f"{path}: start_q_rad: {len(family.start_q_rad)} ranges for a robot of {robot.n_joints} joints")
    return family, base, robot


def _scaled(shape: dict[str, Any], factor: float) -> dict[str, Any]:
    out = dict(shape)
    if out.get("box") is not None:
        out["box"] = dict(out["box"]) | {"size": [factor * v for v in out["box"]["size"]]}
    elif out.get("cylinder") is not None:
        cyl = dict(out["cylinder"])
        for key in ("radius", "radius_y", "length"):
            if cyl.get(key) is not None:
                cyl[key] = factor * cyl[key]
        out["cylinder"] = cyl
    else:
        raise ConfigError(f"obstacle '{shape['name']}': scale applies to boxes and cylinders only")
    return out


def _base_start(base: ScenarioSpec, robot: Robot) -> list[float] | None:
    """The base scene's start pose; a scene without one starts at the robot's home pose (zeros
    for a robot without one)."""
    given: list[float] | None = base.start_q
    if given is not None:
        return list(given)
    home = getattr(robot, "home_q", None)
    return [0.0] * robot.n_joints if home is None else [float(v) for v in home]


def _draw_once(family: SceneFamily, base: ScenarioSpec, rng: np.random.Generator, name: str,
               start0: list[float] | None) -> ScenarioSpec:
    obstacles = []
    for o in base.obstacles:
        shape = o.model_dump()
        change = family.obstacles.get(o.name)
        if change is not None:
            if change.position_m is not None:
                shape["position"] = [p + r.draw(rng) for p, r in zip(shape["position"], change.position_m, strict=True)]
            if change.rpy_rad is not None:
                shape["rpy"] = [a + r.draw(rng) for a, r in zip(shape["rpy"], change.rpy_rad, strict=True)]
            if change.scale is not None:
                shape = _scaled(shape, change.scale.draw(rng))
        obstacles.append(shape)
    boxes = family.extra_boxes
    if boxes is not None:
        for b in range(int(rng.integers(boxes.count[0], boxes.count[1] + 1))):
            obstacles.append({"name": f"{boxes.name}_{b}", "box": {"size": [r.draw(rng) for r in boxes.size_m]},
                              "position": [r.draw(rng) for r in boxes.position_m],
                              "rpy": [r.draw(rng) for r in boxes.rpy_rad] if boxes.rpy_rad else [0.0, 0.0, 0.0]})
    start = start0
    if family.start_q_rad is not None and start0 is not None:
        start = [q + r.draw(rng) for q, r in zip(start0, family.start_q_rad, strict=True)]
    return ScenarioSpec.model_validate({"name": name, "obstacles": obstacles, "start_q": start})


def draw_scene(family: SceneFamily, base: ScenarioSpec, robot: Robot, seed: int, index: int) -> DrawnScene:
    """Scene ``index`` of the family with ``seed``: drawn until its start is within the joint
    limits and at least ``start_clearance_m`` from every obstacle."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(int(index),)))
    name = f"{family.name}_{index:03d}"
    worst = -np.inf
    start0 = _base_start(base, robot)
    for tries in range(1, family.max_tries + 1):
        spec = _draw_once(family, base, rng, name, start0)
        scenario = Scenario.from_spec(spec, name)
        if not robot.within_limits(scenario.start_q):
            continue
        try:
            world = build_world(robot, scenario)
        except ConfigError:  # the start collides
            continue
        hd = world.distances.hull_distances(scenario.start_q)
        hull = int(np.argmin(hd.distance_m))
        d = float(hd.distance_m[hull])
        worst = max(worst, d)
        if d >= family.start_clearance_m:
            return DrawnScene(index, spec, tries, d,
                              f"{robot.hulls[hull].name} - {scenario.obstacle_names[hd.obstacle_index[hull]]}")
    raise ConfigError(f"family '{family.name}': scene {index}: no draw in {family.max_tries} tries starts "
                      f"{family.start_clearance_m} m from every obstacle (best {worst:.3f} m); narrow the ranges")


def draw_family(path: Path | str, count: int, seed: int) -> tuple[SceneFamily, list[DrawnScene]]:
    """Scenes 0 .. count - 1 of the family in ``path``."""
    family, base, robot = load_family(path)
    return family, [draw_scene(family, base, robot, seed, i) for i in range(count)]


def write_family(out_dir: Path, family_path: Path | str, count: int, seed: int) -> list[DrawnScene]:
    """Scenes 0 .. count - 1 as scenario files ``<name>_<i>.yaml`` in ``out_dir``, with
    ``scenes.csv`` (per scene: tries, start clearance, nearest pair, obstacles) and the family as
    read (``family.yaml``)."""
    from igtbench.config import dump_yaml, read_config
    from igtbench.io import manifest, write_atomic, write_json

    family, scenes = draw_family(family_path, count, seed)
    out_dir.mkdir(parents=True, exist_ok=True)
    header = (f"# Scene {{i}} of the family '{family.name}' (igtbench scenes --count {count} --seed {seed}): "
              f"start {{d:.3f}} m from the nearest obstacle.\n")
    rows = ["scene,file,tries,start_clearance_m,nearest_pair,obstacles"]
    for sc in scenes:
        name = f"{sc.spec.name}.yaml"
        write_atomic(out_dir / name, header.format(i=sc.index, d=sc.start_clearance_m)
                     + dump_yaml(sc.spec.model_dump(exclude_none=True)))
        rows.append(f"{sc.index},{name},{sc.tries},{sc.start_clearance_m:.6f},{sc.nearest},{len(sc.spec.obstacles)}")
    write_atomic(out_dir / "scenes.csv", "\n".join(rows) + "\n")
    write_atomic(out_dir / "family.yaml", dump_yaml(read_config(family_path)))
    write_json(out_dir / "manifest.json", manifest({"family": family.model_dump(), "count": count}, seed=seed))
    return scenes
