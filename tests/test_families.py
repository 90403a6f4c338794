"""Scene families (igtbench scenes): draws within their stated ranges, every start outside the
family's clearance (checked on the written files), the same seed giving the same scenes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from igtbench.config import ConfigError
from igtbench.defaults import CONFIG_DIR, EXPERIMENTS_DIR
from igtbench.model.families import draw_family, load_family, write_family
from igtbench.model.specs import load_scenario_spec
from igtbench.model.world import load_world

FAMILIES = EXPERIMENTS_DIR / "families"


@pytest.mark.parametrize("name", ["paper", "clinical"])
def test_shipped_family_scenes_start_outside_their_clearance(name: str, tmp_path: Path) -> None:
    family, base, _ = load_family(FAMILIES / f"{name}.yaml")
    scenes = write_family(tmp_path, FAMILIES / f"{name}.yaml", 6, 4)
    for sc in scenes:
        world = load_world(CONFIG_DIR / "robot" / "carm.yaml", tmp_path / f"{name}_{sc.index:03d}.yaml")
        d = world.distances.min_distance(world.scenario.start_q)
        assert d >= family.start_clearance_m and d == pytest.approx(sc.start_clearance_m, abs=1e-9)
        # Each base obstacle moved within its ranges.
        drawn = {o.name: o for o in load_scenario_spec(tmp_path / f"{name}_{sc.index:03d}.yaml").obstacles}
        for o in base.obstacles:
            change = family.obstacles.get(o.name)
            if change is not None and change.position_m is not None:
                offset = np.subtract(drawn[o.name].position, o.position)
                assert all(r.low - 1e-12 <= v <= r.high + 1e-12 for v, r in zip(offset, change.position_m, strict=True))
    assert (tmp_path / "scenes.csv").read_text().count("\n") == 7


def test_same_seed_same_scenes_and_scene_i_independent_of_count() -> None:
    _, five = draw_family(FAMILIES / "paper.yaml", 5, 9)
    _, three = draw_family(FAMILIES / "paper.yaml", 3, 9)
    _, other = draw_family(FAMILIES / "paper.yaml", 3, 10)
    assert [s.spec for s in five[:3]] == [s.spec for s in three]
    assert [s.spec for s in other] != [s.spec for s in three]


def _family(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "family.yaml"
    path.write_text(f"name: f\nbase: {CONFIG_DIR / 'scenario' / 'paper.yaml'}\nrobot: {CONFIG_DIR / 'robot' / 'carm.yaml'}\n"
                    + text)
    return path


def test_bad_families_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="not in the base scene"):
        load_family(_family(tmp_path, "start_clearance_m: 0.05\nobstacles: {chair: {scale: [0.9, 1.1]}}\n"))
    with pytest.raises(ConfigError, match="low <= high"):
        load_family(_family(tmp_path, "start_clearance_m: 0.05\nobstacles: {table_top: {scale: [1.1, 0.9]}}\n"))
    with pytest.raises(ConfigError, match="tilt: Extra inputs are not permitted"):
        load_family(_family(tmp_path, "start_clearance_m: 0.05\ntilt: 1\n"))
    # The table 0.155 m under the detector can never be 0.3 m away: refused, with the best draw.
    with pytest.raises(ConfigError, match=r"no draw in 5 tries starts 0.3 m from every obstacle \(best 0.155 m\)"):
        draw_family(_family(tmp_path, "start_clearance_m: 0.3\nmax_tries: 5\n"), 1, 0)


def test_scenes_command_refuses_bad_input_in_one_line(tmp_path: Path) -> None:
    res = subprocess.run([sys.executable, "-m", "igtbench.cli", "scenes", "--family", str(FAMILIES / "paper.yaml"),
                          "--count", "0", "--out", str(tmp_path / "s")], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and res.stderr.strip().splitlines() == ["error: --count: must be in [1, 10000], got 0"]


def test_a_kept_copy_of_a_drawn_scene_names_no_machine_path(tmp_path: Path) -> None:
    """A scene drawn into the temporary folder is named ``$TMPDIR/...`` in a run folder's kept
    copy, a shipped config relative to the repository: committed results hold no absolute path."""
    import tempfile

    from igtbench.io import keep_configs

    drawn = Path(tempfile.mkdtemp(prefix="igtbench-test-")) / "scene.yaml"
    drawn.write_text((CONFIG_DIR / "scenario" / "paper.yaml").read_text())
    keep_configs(tmp_path, CONFIG_DIR / "robot" / "carm.yaml", drawn)
    robot_header = (tmp_path / "robot.yaml").read_text().splitlines()[0]
    scenario_header = (tmp_path / "scenario.yaml").read_text().splitlines()[0]
    assert robot_header.startswith("# resolved copy of configs/robot/carm.yaml ")
    assert scenario_header.startswith(f"# resolved copy of $TMPDIR/{drawn.parent.name}/scene.yaml ")
    assert tempfile.gettempdir() not in scenario_header
