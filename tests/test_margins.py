"""No run starts inside its own margin: the start clearance of the shipped scenes, the one-line
refusal, and the one explicit way around it (``simulate --allow-start-inside-margin``)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from test_bad_inputs import MOVEMENTS, run_main

from igtbench.config import ConfigError
from igtbench.defaults import CONFIG_DIR
from igtbench.experiments.margins import check_start_outside_margins, margin_of, start_clearance
from igtbench.model.world import load_world


@pytest.mark.parametrize("scene, clearance, pair", [
    ("clinical", 0.150, ("carc/arc_03", "table_top")),
    ("paper", 0.155, ("detector/housing", "table_top")),
])
def test_shipped_scenes_start_outside_every_margin_tried(scene: str, clearance: float, pair: tuple[str, str]):
    world = load_world(None, CONFIG_DIR / "scenario" / f"{scene}.yaml")
    c = start_clearance(world)
    assert c.distance_m == pytest.approx(clearance, abs=5e-4) and (c.hull, c.obstacle) == pair
    assert c.distance_m >= 0.15  # configs/tuning.yaml's upper eps_ub bound
    check_start_outside_margins(world, {"at the bound": 0.15, "without a margin": None}, "here")


def test_the_refusal_names_the_largest_margin_inside(clinical_world):
    with pytest.raises(ConfigError) as info:
        check_start_outside_margins(clinical_world, {"a": 0.2, "b": 0.3, "c": 0.01}, "evaluate")
    msg = str(info.value)
    assert msg.startswith("evaluate: b has the margin d_lb = 0.3 m") and "(and 1 more)" in msg
    assert "\n" not in msg


def test_margin_is_d_lb_when_set():
    from igtbench.control.registry import entry

    assert margin_of(entry("baseline").params_with({"eps_ub": 0.05})) == 0.05
    assert margin_of(entry("baseline").params_with({"eps_ub": 0.05, "d_lb": 0.08})) == 0.08
    assert margin_of(object()) is None  # a controller without a margin (a plug-in filter)


def test_simulate_runs_inside_the_margin_only_when_asked(tmp_path, monkeypatch, capsys):
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(MOVEMENTS))
    (tmp_path / "p.yaml").write_text(yaml.safe_dump({"eps_ub": 0.05, "d_lb": 0.3}))
    monkeypatch.chdir(tmp_path)
    argv = ["simulate", "--controller", "baseline", "--movements", "m.yaml", "--params", "p.yaml", "--out", "out"]
    code, _, err = run_main(argv, monkeypatch, capsys)
    assert code == 2 and "inside its margin" in err and not (tmp_path / "out").exists()
    code, _, err = run_main([*argv, "--allow-start-inside-margin"], monkeypatch, capsys)
    assert code == 0, err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["min_distance_m"] < 0.3 and np.isfinite(summary["min_distance_m"])
