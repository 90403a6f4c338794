"""The scenario: static obstacles (convex hulls in world coordinates) and a start pose."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from igtbench.config import ConfigError
from igtbench.model.geometry import HullMesh, convex_hull, shape_vertices
from igtbench.model.specs import DEFAULT_SCENARIO, ScenarioSpec, load_scenario_spec


@dataclass(frozen=True)
class Scenario:
    name: str
    obstacle_names: list[str]
    meshes: list[HullMesh]
    start_q: np.ndarray  # empty when the file gives none: the robot's home pose (build_world puts it in)
    source: str = "<memory>"
    colours: tuple[str | None, ...] = ()  # per obstacle, its file's colour (None: the pictures' default)

    @classmethod
    def from_spec(cls, spec: ScenarioSpec, source: str = "<memory>") -> Scenario:
        meshes = []
        for i, o in enumerate(spec.obstacles):
            try:
                meshes.append(convex_hull(shape_vertices(o)))
            except ValueError as exc:
                raise ConfigError(f"{source}: obstacles.{i}: '{o.name}': {exc}") from None
        return cls(
            name=spec.name,
            obstacle_names=[o.name for o in spec.obstacles],
            meshes=meshes,
            start_q=np.asarray(spec.start_q if spec.start_q is not None else [], dtype=float),
            source=source,
            colours=tuple(o.colour for o in spec.obstacles),
        )

    @classmethod
    def from_file(cls, path: Path | str | None = None) -> Scenario:
        spec = load_scenario_spec(path)
        return cls.from_spec(spec, str(path or DEFAULT_SCENARIO))
