"""Every command on robots other than the C-arm: a 2-joint arm written by hand, a 6-joint arm
imported from a URDF the test writes (a prismatic joint among them, a twist task) and the shipped
7-joint Panda, at small sizes. Each command must finish (exit 0) and write what it promises, with
the robot's joint count and task axes in its outputs."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from igtbench.defaults import CONFIG_DIR

pytestmark = pytest.mark.slow

LIMITS = {"velocity_limit_rad_s": 0.5, "acceleration_limit_rad_s2": 2.0, "jerk_limit_rad_s3": 20.0}

TWO_JOINTS = {
    "name": "two_joint_arm", "end_effector": "forearm",
    "task": {"kind": "linear_velocity", "point": [0.6, 0.0, 0.5]},
    "home_q": [0.0, 0.0],
    "joints": [
        {"name": "yaw", "axis": [0, 0, 1], "position_limits_rad": [-2, 2], **LIMITS},
        {"name": "pitch", "axis": [0, 1, 0], "origin": [0, 0, 0.5], "position_limits_rad": [-1, 1], **LIMITS},
    ],
    "links": [
        {"name": "post", "after_joint": 0,
         "hulls": [{"name": "p", "box": {"size": [0.1, 0.1, 0.4]}, "position": [0, 0, 0.2]}]},
        {"name": "shoulder", "after_joint": 1,
         "hulls": [{"name": "s", "box": {"size": [0.12, 0.12, 0.1]}, "position": [0, 0, 0.5]}]},
        {"name": "forearm", "after_joint": 2,
         "hulls": [{"name": "f", "box": {"size": [0.5, 0.06, 0.06]}, "position": [0.35, 0, 0.5]}]},
    ],
    "self_collision": {"pairs": "auto", "constrain": True},
}
TWO_JOINT_SCENE = {"name": "bench", "obstacles": [{"name": "block", "box": {"size": [0.3, 0.6, 0.1]}, "position": [0.6, 0, 0.3]}]}

SIX_JOINT_URDF = """<?xml version="1.0"?>
<robot name="six">
  <link name="base"><collision><geometry><cylinder radius="0.08" length="0.1"/></geometry></collision></link>
  {links}
  {joints}
</robot>
"""


def six_joint_urdf() -> str:
    """A 6-joint arm: yaw, pitch, a prismatic slide, pitch, yaw, pitch, with box links."""
    kinds = [("revolute", "0 0 1"), ("revolute", "0 1 0"), ("prismatic", "1 0 0"), ("revolute", "0 1 0"),
             ("revolute", "1 0 0"), ("revolute", "0 1 0")]
    links, joints = [], []
    parent = "base"
    for i, (kind, axis) in enumerate(kinds, start=1):
        links.append(f'<link name="l{i}"><collision><origin xyz="0.06 0 0"/><geometry><box size="0.14 0.05 0.05"/>'
                     "</geometry></collision></link>")
        origin = "0 0 0.1" if i == 1 else "0.14 0 0"
        limit = 'lower="0" upper="0.1"' if kind == "prismatic" else 'lower="-1.5" upper="1.5"'
        joints.append(f'<joint name="j{i}" type="{kind}"><parent link="{parent}"/><child link="l{i}"/>'
                      f'<origin xyz="{origin}"/><axis xyz="{axis}"/><limit {limit} velocity="0.5" effort="1"/></joint>')
        parent = f"l{i}"
    return SIX_JOINT_URDF.format(links="\n  ".join(links), joints="\n  ".join(joints))


SIX_JOINT_SCENE = {"name": "ledge", "obstacles": [{"name": "ledge", "box": {"size": [0.3, 0.4, 0.05]},
                                                   "position": [0.65, 0, -0.505]}]}


def igtbench(*args: str | Path, ok: bool = True) -> subprocess.CompletedProcess:
    r = subprocess.run([sys.executable, "-m", "igtbench.cli", *map(str, args)], capture_output=True, text=True,
                       timeout=900)
    if ok:
        assert r.returncode == 0, f"{args}: {r.stderr[-2000:]}"
    return r


@pytest.fixture(scope="module", params=["two_joint", "six_joint", "panda"])
def robot_files(request, tmp_path_factory) -> tuple[Path, Path, int, int]:
    """(robot file, scenario file, joints, task axes) of each robot."""
    d = tmp_path_factory.mktemp(request.param)
    if request.param == "two_joint":
        robot, scene = d / "robot.yaml", d / "scene.yaml"
        robot.write_text(yaml.safe_dump(TWO_JOINTS))
        scene.write_text(yaml.safe_dump(TWO_JOINT_SCENE))
        return robot, scene, 2, 3
    if request.param == "six_joint":
        (d / "six.urdf").write_text(six_joint_urdf())
        robot, scene = d / "robot.yaml", d / "scene.yaml"
        igtbench("robot", "import", d / "six.urdf", "--out", robot, "--task", "twist", "--home", "0,0.3,0.05,0.5,0,0.4",
                 "--posture-weight", "0.01")
        scene.write_text(yaml.safe_dump(SIX_JOINT_SCENE))
        return robot, scene, 6, 6
    return CONFIG_DIR / "robot" / "panda.yaml", CONFIG_DIR / "scenario" / "panda_bench.yaml", 7, 3


def test_inspect_and_draw(robot_files, tmp_path):
    robot, scene, n, _ = robot_files
    r = igtbench("robot", "check", "--robot", robot, "--scenario", scene)
    assert "minimum distance at the start pose" in r.stdout and "task:" in r.stdout
    assert sum(line.startswith("│ ") and ("revolute" in line or "prismatic" in line) for line in r.stdout.splitlines()) == n
    igtbench("robot", "show", "--robot", robot, "--scenario", scene, "--out", tmp_path / "robot.png")
    assert (tmp_path / "robot.png").stat().st_size > 10_000


def movements(where: tuple, out: Path, seed: int) -> Path:
    """Two short movements (2 x 1 s at +-0.05 per task axis) for the robot and scene ``where``."""
    igtbench("movements", *where, "--count", "2", "--seed", str(seed), "--segments", "2", "--segment-s", "1.0",
             "--speed-max", "0.05", "--out", out)
    return out


def test_movements_simulate_and_view(robot_files, tmp_path):
    robot, scene, n, axes = robot_files
    where = ("--robot", robot, "--scenario", scene)
    movements(where, tmp_path / "m.yaml", 3)
    first = yaml.safe_load((tmp_path / "m.yaml").read_text())["movements"][0]["segments_rad_s"][0]
    assert len(first) == axes
    igtbench("simulate", *where, "--controller", "predictive", "--movements", tmp_path / "m.yaml", "--index", "0",
             "--eps-ub", "0.02", "--out", tmp_path / "run")
    frame = pd.read_csv(tmp_path / "run" / "trajectory.csv")
    assert sum(c.startswith("q") and c.endswith("_rad") for c in frame.columns) == n
    assert sum(c.startswith("xd_") for c in frame.columns) == axes
    igtbench("view", tmp_path / "run", "--out", tmp_path / "view.html")
    assert (tmp_path / "view.html").stat().st_size > 1000


def test_evaluate_tune_and_ablate(robot_files, tmp_path):
    robot, scene, _, axes = robot_files
    where = ("--robot", robot, "--scenario", scene)
    movements(where, tmp_path / "m.yaml", 4)
    igtbench("evaluate", *where, "--movements", tmp_path / "m.yaml", "--jobs", "1", "--out", tmp_path / "eval")
    metrics = pd.read_csv(tmp_path / "eval" / "metrics.csv")
    assert set(metrics["controller"]) == {"baseline", "predictive"} and len(metrics) == 4
    igtbench("tune", *where, "--controller", "predictive", "--movements", tmp_path / "m.yaml", "--calls", "2",
             "--initial-points", "2", "--jobs", "1", "--out", tmp_path / "tune")
    assert len(pd.read_csv(tmp_path / "tune" / "history.csv")) == 2
    config = {"movements": {"count": 2, "seed": 5, "segments": 1, "segment_duration_s": 1.0, "speed_max_rad_s": 0.05,
                            "axes": axes},
              "N": [4], "S": 1.0e5, "eps_ub": [0.02], "scenes": {"s": {"robot": str(robot), "scenario": str(scene)}},
              "variants": {"hull_current": {"controller": "baseline"}, "link_current_future": {"controller": "predictive"}}}
    (tmp_path / "ablate.yaml").write_text(yaml.safe_dump(config))
    igtbench("ablate", "--config", tmp_path / "ablate.yaml", "--jobs", "1", "--out", tmp_path / "ablate")
    assert len(pd.read_csv(tmp_path / "ablate" / "runs.csv")) == 4


def test_study(robot_files, tmp_path):
    robot, scene, n, _ = robot_files
    if n != 7:
        pytest.skip("the study's target search is set for the Panda (configs/study_panda.yaml); the C-arm's has its own tests")
    igtbench("study", "--robot", robot, "--scenario", scene, "--config", CONFIG_DIR / "study_panda.yaml",
             "--participants", "2", "--trials", "1", "--jobs", "1", "--out", tmp_path / "study")
    targets = pd.read_csv(tmp_path / "study" / "targets.csv")
    assert [c for c in targets.columns if c.startswith("q")] == [f"q{j}_rad" for j in range(1, 8)]
    manifest = json.loads((tmp_path / "study" / "manifest.json").read_text())
    assert manifest
