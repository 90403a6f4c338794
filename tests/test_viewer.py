"""``igtbench view``: the offline HTML replay (three.js) and the GIF, from simulate and evaluate folders."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

from igtbench.model.robot import Robot
from igtbench.model.scenario import Scenario

pytestmark = pytest.mark.slow  # end to end: the command line in subprocesses


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200"}
    return subprocess.run([sys.executable, "-m", "igtbench.cli", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


@pytest.fixture(scope="module")
def sim_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("view")
    assert cli("movements", "--count", "1", "--seed", "4", "--out", str(root / "m.yaml"), cwd=root).returncode == 0
    proc = cli("simulate", "--controller", "predictive", "--movements", str(root / "m.yaml"), "--index", "0",
               "--out", str(root / "run"), cwd=root)
    assert proc.returncode == 0, proc.stderr
    return root / "run"


def replay_json(html: str) -> tuple[dict, list[dict]]:
    """The scene and the frames the page was given (its replay-data JSON)."""
    tag = '<script type="application/json" id="replay-data">'
    start = html.index(tag) + len(tag)
    data = json.loads(html[start:html.index("</script>", start)])
    return data, data["frames"]


def test_html_is_self_contained_and_shows_every_hull(sim_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "replay.html"
    proc = cli("view", str(sim_dir), "--out", str(out), "--gif", "--max-frames", "30", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    html = out.read_text()
    # No resource is fetched from anywhere: no script or stylesheet by address, no url(...) import.
    assert not re.search(r"<script[^>]*\ssrc=", html)
    assert not re.search(r"<link[^>]*\shref=", html)
    assert not re.search(r"@import\s+url\(\s*['\"]?https?:", html)
    assert not re.search(r"https?://(?!www\.w3\.org)", html.split('id="replay-code"')[0])
    assert "Plotly" not in html
    assert len(html) < 2_000_000  # three.js and the view inlined: about 1 MB (the plotly page was 6.9 MB)
    scene, frames = replay_json(html)
    robot, scenario = Robot.from_file(), Scenario.from_file()
    assert [h["name"] for h in scene["hulls"]] == [h.name for h in robot.hulls]
    assert [o["name"] for o in scene["obstacles"]] == scenario.obstacle_names
    assert len(frames) == 30
    assert all(len(f["poses"]) == len(robot.link_names) for f in frames)
    assert frames[0]["poses"] != frames[-1]["poses"]  # the robot moves
    assert frames[0]["t"] == 0.0 and frames[-1]["t"] > frames[0]["t"]
    assert 'id="play"' in html and 'id="pause"' in html and 'id="slider"' in html  # the animation controls
    gif = Image.open(out.with_suffix(".gif"))
    assert gif.n_frames > 1


def test_view_of_an_evaluation_resimulates_the_movement(tmp_path: Path) -> None:
    ev = tmp_path / "ev"
    proc = cli("evaluate", "--count", "1", "--seed", "9", "--jobs", "1", "--out", str(ev), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "ev.html"
    proc = cli("view", str(ev), "--movement", "0", "--controller", "baseline", "--max-frames", "10", "--out", str(out),
               cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    _, frames = replay_json(out.read_text())
    assert len(frames) == 10
    bad = cli("view", str(ev), "--movement", "7", "--out", str(out), cwd=tmp_path)
    assert bad.returncode == 2 and bad.stderr.startswith("error: --movement"), bad.stderr


def test_view_of_a_folder_that_is_no_run(tmp_path: Path) -> None:
    proc = cli("view", str(tmp_path), "--out", str(tmp_path / "x.html"), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "not a run folder" in lines[0]
