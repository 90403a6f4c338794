"""The scenes and movement seeds a stage uses, and the check that a test set shares none with a tuning loop.

A :class:`SceneSet` is ``count`` scenes of a family (:mod:`igtbench.model.families`) drawn with
``seed``. Its scene files are written once to a folder named by the family's content digest and
the seed, so every stage (and every worker) reads the same files, and the same draw is the same
files whatever the stage. :class:`StageInputs` names what a stage ran on: scene names with
their content digests, and the movement seed; it is recorded in the stage's manifest
(``stage_inputs``) and :func:`check_disjoint` refuses an evaluation that shares a scene or a
movement seed with a stage that tuned the parameters it evaluates.
"""

from __future__ import annotations

import hashlib
import json
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypedDict

from igtbench.config import ConfigError, config_digest, dump_yaml

SCENE_ROOT_NAME = "igtbench-scenes"  # under the system's temporary folder


def family_digest(path: Path | str) -> str:
    """sha256 over the family file, its base scenario and its robot (by content)."""
    from igtbench.model.families import load_family

    family = load_family(path)[0]  # every reference checked
    base = Path(path).parent
    parts = [config_digest(path), config_digest(base / family.base), config_digest(base / family.robot)]
    return hashlib.sha256("|".join(parts).encode()).hexdigest()


def scene_digest(path: Path | str) -> str:
    """sha256 of one scene's content (its obstacles and start pose; the name and comments left out)."""
    from igtbench.config import read_config

    data = dict(read_config(path))
    data.pop("name", None)
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()


@dataclass(frozen=True)
class SceneSet:
    """``count`` scenes of the family in ``family`` drawn with ``seed``: their files and robot."""

    family: str
    count: int
    seed: int
    root: Path | None = None  # where the drawn files go (default: the system's temporary folder)

    def folder(self) -> Path:
        base = self.root or Path(tempfile.gettempdir()) / SCENE_ROOT_NAME
        return base / f"{family_digest(self.family)[:16]}-seed{self.seed}"

    def robot(self) -> str:
        from igtbench.config import load_model
        from igtbench.model.families import SceneFamily

        return str(Path(self.family).parent / load_model(SceneFamily, self.family).robot)

    def base(self) -> str:
        """The family's base scenario file."""
        from igtbench.config import load_model
        from igtbench.model.families import SceneFamily

        return str(Path(self.family).parent / load_model(SceneFamily, self.family).base)

    def files(self) -> list[str]:
        """The scene files 0 .. count - 1 (drawn and written the first time they are asked for)."""
        from igtbench.io import write_atomic
        from igtbench.model.families import draw_family

        if self.count < 1:
            raise ConfigError(f"scenes of {self.family}: the count must be at least 1, got {self.count}")
        folder = self.folder()
        family, scenes = draw_family(self.family, self.count, self.seed)
        out = []
        for sc in scenes:
            path = folder / f"{sc.spec.name}.yaml"
            text = (f"# Scene {sc.index} of the family '{family.name}' drawn with seed {self.seed}: start "
                    f"{sc.start_clearance_m:.3f} m from the nearest obstacle ({sc.nearest}).\n"
                    + dump_yaml(sc.spec.model_dump(exclude_none=True)))
            if not path.is_file() or path.read_text(encoding="utf-8") != text:
                folder.mkdir(parents=True, exist_ok=True)
                write_atomic(path, text)
            out.append(str(path))
        return out

    def describe(self) -> SceneSetJSON:
        """The set as a manifest records it (the family as given, its digest, the seed, the count)."""
        return {"family": str(self.family), "family_sha256": family_digest(self.family), "seed": self.seed,
                "count": self.count}


class SceneSetJSON(TypedDict):
    """A :class:`SceneSet` as a manifest records it."""

    family: str
    family_sha256: str
    seed: int
    count: int


class StageInputsJSON(TypedDict):
    """:class:`StageInputs` as a manifest records it."""

    stage: str
    scenes: dict[str, str]
    movement_seed: int | None
    scene_sets: list[SceneSetJSON]


@dataclass(frozen=True)
class StageInputs:
    """What one stage ran on: the scenes (name -> content digest), the movement seed, and how the
    scenes were drawn (``scene_sets``)."""

    stage: str
    scenes: dict[str, str]
    movement_seed: int | None
    scene_sets: list[SceneSetJSON] = field(default_factory=list)

    def to_json(self) -> StageInputsJSON:
        return {"stage": self.stage, "scenes": dict(self.scenes), "movement_seed": self.movement_seed,
                "scene_sets": list(self.scene_sets)}

    @classmethod
    def from_json(cls, data: Any, where: str) -> StageInputs:
        try:
            return cls(str(data["stage"]), {str(k): str(v) for k, v in dict(data["scenes"]).items()},
                       None if data["movement_seed"] is None else int(data["movement_seed"]),
                       list(data.get("scene_sets", [])))
        except (KeyError, TypeError, ValueError):
            raise ConfigError(f"{where}: stage_inputs is damaged (expected stage, scenes, movement_seed)") from None

    @classmethod
    def of_files(cls, stage: str, scenario_files: list[str], movement_seed: int | None,
                 scene_sets: list[SceneSetJSON] | None = None) -> StageInputs:
        return cls(stage, {Path(f).stem: scene_digest(f) for f in scenario_files}, movement_seed, scene_sets or [])


def check_disjoint(test: StageInputs, tuned: StageInputs, what: str) -> None:
    """Refuse, in one line, a test set that shares a scene (by content) or its movement seed with
    the stage ``tuned`` (``what`` names the parameters it tuned)."""
    shared = sorted(n for n, d in test.scenes.items() if d in set(tuned.scenes.values()))
    if shared:
        raise ConfigError(f"{test.stage}: scene {shared[0]}{f' (and {len(shared) - 1} more)' if len(shared) > 1 else ''} "
                          f"was also a scene of {tuned.stage}, which tuned {what}: an out-of-sample verdict needs "
                          "other scenes (another --scene-seed)")
    if test.movement_seed is not None and test.movement_seed == tuned.movement_seed:
        raise ConfigError(f"{test.stage}: movement seed {test.movement_seed} is also the tuning movements' seed of "
                          f"{tuned.stage}, which tuned {what}: use another --seed")


def tuned_inputs(params_file: Path | str) -> StageInputs | None:
    """The inputs of the tune that wrote ``params_file`` (a tune folder's best.yaml), from that
    folder's manifest; None for a parameter file that is not a tune's."""
    folder = Path(params_file).resolve().parent
    manifest_file = folder / "manifest.json"
    if Path(params_file).name != "best.yaml" or not manifest_file.is_file():
        return None
    try:
        data = json.loads(manifest_file.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError):
        raise ConfigError(f"{manifest_file}: not a JSON manifest") from None
    config = data.get("config") if isinstance(data, dict) else None
    if not isinstance(config, dict) or "tuning" not in config:
        return None  # not a tune's folder
    if config.get("stage_inputs") is None:
        raise ConfigError(f"{manifest_file}: the tune records no stage_inputs (tuned before they were recorded); "
                          "tune again, or copy best.yaml out of the tune folder to evaluate it without the check")
    return StageInputs.from_json(config["stage_inputs"], str(manifest_file))
