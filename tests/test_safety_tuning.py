"""Safety-aware tuning, scene sets kept apart per stage, and the out-of-sample evaluation's pooled
tables: known answers and invariants on constructed cases (no closed-loop runs)."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from igtbench.config import ConfigError
from igtbench.defaults import EXPERIMENTS_DIR
from igtbench.experiments.metrics import METRICS
from igtbench.experiments.scene_sets import SceneSet, StageInputs, check_disjoint, tuned_inputs
from igtbench.experiments.tuning import SafeObjective

FAMILY = EXPERIMENTS_DIR / "families" / "paper.yaml"


# --------------------------------------------------------------------------- the safe objective

def test_the_bound_is_the_exact_one_sided_clopper_pearson_bound():
    """0 events in n: 1 - alpha^(1/n); k events: the beta quantile; the bound grows with k."""
    from scipy import stats

    safe = SafeObjective(max_rate=0.10, level=0.95)
    assert safe.upper(0, 80) == pytest.approx(1 - 0.05 ** (1 / 80), rel=1e-12)
    assert safe.upper(3, 80) == pytest.approx(stats.beta.ppf(0.95, 4, 77), rel=1e-12)
    bounds = [safe.upper(k, 80) for k in range(10)]
    assert all(a < b for a, b in zip(bounds, bounds[1:], strict=False))
    assert safe.most_events(80) == 3 and safe.upper(3, 80) <= 0.10 < safe.upper(4, 80)
    assert safe.most_events(10) == -1  # 0 of 10 still bounds the rate above 10 %: 25.9 %


def test_an_infeasible_call_costs_more_than_any_feasible_one_and_is_graded():
    safe = SafeObjective(max_rate=0.10, level=0.95)
    feasible = [safe.cost(c, 3, 80) for c in (0.0, 1.0, 50.0, 99.0)]
    assert all(ok for _, _, ok in feasible) and [c for c, _, _ in feasible] == [0.0, 1.0, 50.0, 99.0]
    worse = [safe.cost(0.0, k, 80)[0] for k in (4, 10, 40)]
    assert min(worse) > max(c for c, _, _ in feasible)
    assert worse == sorted(worse) and worse[0] < worse[-1]  # more events: a higher cost
    with pytest.raises(ConfigError, match="raise the penalty"):
        safe.cost(100.0, 0, 80)
    for bad in ({"max_rate": 0.0}, {"max_rate": 1.0}, {"level": 1.0}, {"level": 0.2}):
        with pytest.raises(ConfigError):
            SafeObjective(**bad)


class FakeRunner:
    """Returns a record per task with the given (collided, min distance) in order."""

    def __init__(self, outcomes):
        self.outcomes = outcomes
        self.tasks = []

    def run(self, tasks, on_done=None):
        from igtbench.experiments.task import RunRecord

        self.tasks = list(tasks)
        out = []
        for task, (collided, d) in zip(tasks, self.outcomes, strict=True):
            metrics = {m: 0.0 for m in METRICS} | {"collided": collided, "min_distance_m": d, "qp_failures": 0,
                                                  "qp_fallbacks": 0}
            out.append(RunRecord(task.controller, task.source.index, metrics))
        return out


def test_a_safe_call_runs_every_movement_on_every_scene_and_counts_collisions_and_breaches(tmp_path):
    """Events: a collision, or a minimum distance below d_lb (= eps_ub) by more than the breach
    tolerance; a run just inside the tolerance is no event."""
    from igtbench.experiments.metrics import load_metrics_config
    from igtbench.experiments.tuning import TuneSetup, evaluate_params, load_tuning_config
    from igtbench.sim.movements import generate_movements

    scenes = SceneSet(str(FAMILY), 2, 5, root=tmp_path).files()
    movements = [m.to_json() for m in generate_movements(3, 1).movements]
    setup = TuneSetup("predictive", load_tuning_config(), load_metrics_config(), movements, scenes=scenes,
                      safe=SafeObjective(max_rate=0.5))
    eps = 0.01
    outcomes = [(False, 0.02), (True, -0.01), (False, eps - 2e-4), (False, eps - 5e-5), (False, eps), (False, 0.05)]
    runner = FakeRunner(outcomes)
    call = evaluate_params(setup, [16, 1e5, eps], runner, 0)  # type: ignore[arg-type]
    assert [t.scenario for t in runner.tasks] == [scenes[0]] * 3 + [scenes[1]] * 3
    assert call.safe is not None and (call.safe.runs, call.safe.events, call.collisions) == (6, 2, 1)
    assert call.safe.event_ucb == pytest.approx(SafeObjective(max_rate=0.5).upper(2, 6))
    assert call.safe.feasible == (call.safe.event_ucb <= 0.5) and call.safe.table_i_cost >= 0.0
    assert "events" in call.to_json()
    paper = TuneSetup("predictive", load_tuning_config(), load_metrics_config(), movements)
    assert "events" not in evaluate_params(paper, [16, 1e5, eps], FakeRunner(outcomes[:3]), 0).to_json()  # type: ignore[arg-type]
    assert "objective" not in paper.identity() and setup.identity()["objective"] == "safe"


# --------------------------------------------------------------------------- scene sets per stage

def test_a_scene_set_is_the_same_files_for_the_same_seed_and_disjoint_for_another(tmp_path):
    a = StageInputs.of_files("a", SceneSet(str(FAMILY), 3, 101, root=tmp_path).files(), 1)
    again = StageInputs.of_files("a", SceneSet(str(FAMILY), 2, 101, root=tmp_path / "x").files(), 1)
    other = StageInputs.of_files("b", SceneSet(str(FAMILY), 3, 202, root=tmp_path).files(), 2)
    assert list(again.scenes.items()) == list(a.scenes.items())[:2]  # scene i whatever the count
    assert not set(a.scenes.values()) & set(other.scenes.values())
    check_disjoint(other, a, "x")
    with pytest.raises(ConfigError, match="scene paper_000 .and 1 more. was also a scene of a"):
        check_disjoint(StageInputs.of_files("b", SceneSet(str(FAMILY), 2, 101, root=tmp_path).files(), 2), a, "x")
    with pytest.raises(ConfigError, match="movement seed 1 is also"):
        check_disjoint(StageInputs(other.stage, other.scenes, 1), a, "x")


def test_a_tunes_inputs_are_read_from_its_manifest(tmp_path):
    inputs = StageInputs("tune predictive (safe objective)", {"s": "ab"}, 1, [{"family": "f", "seed": 3}])
    (tmp_path / "best.yaml").write_text("N: 16\n")
    assert tuned_inputs(tmp_path / "best.yaml") is None  # no manifest: not a tune's file
    (tmp_path / "manifest.json").write_text(json.dumps({"config": {"evaluation": {}}}))
    assert tuned_inputs(tmp_path / "best.yaml") is None  # another stage's folder
    (tmp_path / "manifest.json").write_text(json.dumps({"config": {"tuning": {}}}))
    with pytest.raises(ConfigError, match="records no stage_inputs"):
        tuned_inputs(tmp_path / "best.yaml")
    (tmp_path / "manifest.json").write_text(json.dumps({"config": {"tuning": {}, "stage_inputs": inputs.to_json()}}))
    assert tuned_inputs(tmp_path / "best.yaml") == inputs


def test_the_pipeline_draws_the_factorials_movements_apart_from_table_iii(tmp_path):
    import yaml

    from igtbench.experiments.pipeline_config import check_stage_seeds, load_pipeline, stage_seeds

    pipe = load_pipeline(EXPERIMENTS_DIR / "paper.yaml", False)
    seeds = stage_seeds(pipe, EXPERIMENTS_DIR / "factorial.yaml")
    assert seeds["factorial"] not in (seeds["tuning"], seeds["evaluation"])
    same = yaml.safe_load((EXPERIMENTS_DIR / "factorial.yaml").read_text())
    same["movements"]["seed"] = seeds["evaluation"]
    (tmp_path / "factorial.yaml").write_text(yaml.safe_dump(same))
    with pytest.raises(ConfigError, match="also the evaluation seed"):
        check_stage_seeds(Path("paper.yaml"), pipe, tmp_path / "factorial.yaml")


# --------------------------------------------------------------------------- factorial: family scenes

def test_a_family_scene_of_the_factorial_expands_to_its_drawn_scenes(tmp_path):
    import yaml

    from igtbench.experiments.ablation import AblationConfig, expanded_scenes, load_ablation_config

    cfg = yaml.safe_load((EXPERIMENTS_DIR / "factorial.yaml").read_text())
    cfg["scenes"] = {"fam": {"family": str(FAMILY), "count": 3, "seed": 303}}
    (tmp_path / "f.yaml").write_text(yaml.safe_dump(cfg))
    loaded, base = load_ablation_config(tmp_path / "f.yaml")
    scenes = expanded_scenes(loaded, base)
    assert list(scenes) == ["fam-000", "fam-001", "fam-002"] and {s[2] for s in scenes.values()} == {"fam"}
    assert loaded.n_runs() == 3 * len(loaded.cells()) * loaded.movements.count
    for bad in ({"family": "x.yaml"}, {"family": "x.yaml", "count": 2, "seed": 1, "robot": "r.yaml"},
                {"robot": "r.yaml", "scenario": "s.yaml", "seed": 1}):
        with pytest.raises(ValueError, match="a (family )?scene"):
            AblationConfig.model_validate(cfg | {"scenes": {"s": bad}})


# --------------------------------------------------------------------------- pooled report

def pooled_frame() -> pd.DataFrame:
    """Two scenes x 4 movements x 2 controllers; movement indices repeat across scenes."""
    rows = []
    rng = np.random.default_rng(0)
    for scene in ("s0", "s1"):
        for m in range(4):
            for c in ("baseline", "predictive"):
                collided = c == "baseline" and scene == "s1" and m < 2
                d = -0.01 * (m + 1) if collided else 0.004 if (c == "baseline" and m == 3) else 0.02
                rows.append({"scene": scene, "controller": c, "movement": m, "collided": collided,
                             "min_distance_m": d, "d_lb_m": 0.005, "collision_depth_m": max(0.0, -d),
                             "contact_time_s": 0.1 if collided else 0.0, "contact_exit_s": 0.0,
                             **{k: float(rng.uniform()) for k in METRICS}})
    return pd.DataFrame(rows)


def test_pairs_lie_within_a_scene_and_the_discordant_pairs_are_counted_per_scene():
    from igtbench.experiments.family_evaluation import depth_frame, scenes_frame
    from igtbench.experiments.stats import paired_tests

    frame = pooled_frame()
    paired = paired_tests(frame, on=("scene", "movement")).set_index("metric")
    assert paired.loc["collided"].pairs == 8 and (paired.loc["collided"].better, paired.loc["collided"].worse) == (2, 0)
    assert (paired.loc["breach"].better, paired.loc["breach"].worse) == (4, 0)  # 2 collisions + 2 breaches at m = 3
    scenes = scenes_frame(frame, "baseline").set_index(["scene", "controller"])
    assert scenes.loc[("s1", "baseline")].collisions == 2 and scenes.loc[("s0", "baseline")].breaches == 1
    assert scenes.loc[("s1", "predictive")].collided_only_reference == 2
    depth = depth_frame(frame).set_index("controller")
    assert depth.loc["baseline"].collisions == 2 and depth.loc["baseline"].depth_max_m == pytest.approx(0.02)
    assert depth.loc["baseline"].depth_p50_m == pytest.approx(0.015)
    assert depth.loc["predictive"].collisions == 0 and math.isnan(depth.loc["predictive"].depth_max_m)


def test_zero_collisions_are_never_printed_without_their_interval():
    from igtbench.experiments.family_evaluation import depth_frame, depth_markdown, scenes_frame, scenes_markdown

    frame = pooled_frame()
    text = depth_markdown(depth_frame(frame), "t") + scenes_markdown(scenes_frame(frame, "baseline"), "t")
    assert "0/8 [0.0-36.9 %]" in text and "0/4 [0.0-60.2 %]" in text
    assert "| 0 |" not in text


# --------------------------------------------------------------------------- the commands' refusals

@pytest.mark.parametrize(("args", "fragment"), [
    (["tune", "--controller", "predictive", "--objective", "safe"], "needs --family"),
    (["tune", "--controller", "predictive", "--objective", "best"], "--objective: must be one of paper, safe"),
    (["tune", "--controller", "predictive", "--objective", "safe", "--family", str(FAMILY), "--count", "2",
      "--scenes", "2"], "even 0 events in 4 runs"),
    (["evaluate", "--family", str(FAMILY), "--robot", "r.yaml"], "--robot: not used with --family"),
    (["evaluate", "--family", "missing.yaml"], "--family: missing.yaml: file not found"),
    (["evaluate", "--family", str(FAMILY), "--scenes", "0"], "--scenes: must be in [1, 1000]"),
])
def test_bad_safety_options_end_in_one_line(tmp_path, monkeypatch, capsys, args, fragment):
    from igtbench.cli import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["igtbench", *args, "--out", str(tmp_path / "out")])
    with pytest.raises(SystemExit) as exc:
        main()
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1 and fragment in err[0] and "Traceback" not in err[0]
    assert not (tmp_path / "out").exists()


def test_the_shipped_family_factorial_pools_ten_drawn_scenes_per_family():
    """20 drawn scenes x 9 variants x N {8, 16} x 2 margins; every variant names its policy, so
    the design does not move with the default."""
    from collections import Counter

    from igtbench.experiments.ablation import plan

    p = plan(EXPERIMENTS_DIR / "factorial_families.yaml", count=1)
    assert len(p.keys) == 20 * 9 * 2 * 2
    assert {v.params.get("on_qp_failure") for v in p.cfg.variants.values()} == {"hold_plan", "brake", "recover"}
    assert all("on_qp_failure" in v.params for v in p.cfg.variants.values())
    assert Counter(p.pooled.values()) == {"paper_family": 10, "clinical_family": 10}
    assert p.cfg.movements.seed == 4


@pytest.mark.slow
def test_a_family_evaluation_end_to_end_and_its_report_rebuilt(tmp_path, monkeypatch, capsys):
    """2 scenes x 2 movements: every run in its scene's folder, the pooled tables from them, the
    same tables again from igtbench report; the same command refused on a tune's movement seed."""
    from igtbench.cli import main

    def run(*args: str) -> int:
        monkeypatch.setattr(sys, "argv", ["igtbench", *args])
        try:
            main()
        except SystemExit as exc:
            return int(exc.code or 0)
        return 0

    out = tmp_path / "oos"
    (tmp_path / "b.yaml").write_text("N: 16\nS: 100\neps_ub: 0.0163\n")
    assert run("evaluate", "--family", str(FAMILY), "--scenes", "2", "--count", "2", "--jobs", "1",
               "--out", str(tmp_path / "inside")) == 2  # the paper's 0.12 m baseline margin: refused, nothing written
    assert not (tmp_path / "inside").exists()
    assert run("evaluate", "--family", str(FAMILY), "--scenes", "2", "--count", "2", "--jobs", "1",
               "--baseline-params", str(tmp_path / "b.yaml"), "--out", str(out)) == 0
    metrics = pd.read_csv(out / "metrics.csv")
    assert len(metrics) == 2 * 2 * 2 and set(metrics.scene) == {"paper_000", "paper_001"}
    assert sorted(p.name for p in (out / "scenes").iterdir()) == ["paper_000", "paper_001"]
    inputs = json.loads((out / "manifest.json").read_text())["config"]["stage_inputs"]
    assert inputs["movement_seed"] == 2 and inputs["scene_sets"][0]["seed"] == 202
    first = {n: (out / n).read_text() for n in ("safety.md", "paired.csv", "scenes.md", "depth.md")}
    for n in first:
        (out / n).unlink()
    assert run("report", str(out)) == 0
    assert {n: (out / n).read_text() for n in first} == first
    tune = tmp_path / "tune"
    tune.mkdir()
    (tune / "best.yaml").write_text("N: 16\nS: 1.8e+5\neps_ub: 0.0052\n")
    tuned = StageInputs("tune predictive (safe objective)", {"other": "0" * 64}, 2)
    (tune / "manifest.json").write_text(json.dumps({"config": {"tuning": {}, "stage_inputs": tuned.to_json()}}))
    capsys.readouterr()
    assert run("evaluate", "--family", str(FAMILY), "--scenes", "2", "--count", "2", "--predictive-params",
               str(tune / "best.yaml"), "--baseline-params", str(tmp_path / "b.yaml"),
               "--out", str(tmp_path / "refused")) == 2
    assert "movement seed 2 is also the tuning movements' seed" in capsys.readouterr().err
    assert not (tmp_path / "refused").exists()


def test_the_safety_report_tables_the_tunes_the_pairs_and_the_stages(tmp_path):
    """On constructed folders: Table II's safe rows with their events and bound, the rates with
    intervals, the cross-objective McNemar on the same (scene, movement) runs."""
    from igtbench.experiments.safety_report import write_report

    inputs = {"stage": "s", "scenes": {"paper": "a"}, "movement_seed": 1, "scene_sets": []}
    for c in ("baseline", "predictive"):
        for o in ("paper", "safe"):
            d = tmp_path / f"tune_{c}_{o}"
            d.mkdir()
            row = {"call": 0, "N": 16, "S": 100.0, "eps_ub": 0.004, "collisions": 0, "cost": 0.2}
            if o == "safe":
                row |= {"runs": 80, "events": 3, "event_ucb": 0.094, "feasible": True, "table_i_cost": 0.2}
            pd.DataFrame([row]).to_csv(d / "history.csv", index=False)
            (d / "manifest.json").write_text(json.dumps({"config": {"count": 10, "stage_inputs": inputs}}))
    for o, hits in (("paper", 2), ("safe", 1)):
        d = tmp_path / f"oos_{o}"
        d.mkdir()
        frame = pooled_frame()
        frame["collided"] = [c == "baseline" and m < hits and s == "s0"
                             for s, c, m in zip(frame.scene, frame.controller, frame.movement, strict=True)]
        frame["clearance_m"] = 0.01
        frame.to_csv(d / "metrics.csv", index=False)
        (d / "manifest.json").write_text(json.dumps({"config": {"stage_inputs": inputs}}))
    assert "other families" not in write_report(tmp_path)
    other = tmp_path / "oos_paper_stress"  # the paper pair held out on another family
    other.mkdir()
    frame = pooled_frame()
    frame["collided"] = [c == "baseline" and m < 3 for c, m in zip(frame.controller, frame.movement, strict=True)]
    frame["clearance_m"] = 0.01
    frame.to_csv(other / "metrics.csv", index=False)
    policy = {"evaluation": {"params": {c: {"on_qp_failure": "recover"} for c in ("baseline", "predictive")}}}
    (other / "manifest.json").write_text(json.dumps({"config": {"stage_inputs": inputs} | policy}))
    text = write_report(tmp_path)
    assert "| baseline | safe | 16 | 100 | 0.004 | 0.2000 | 80 | 3/80 [0.8-10.6 %] | 9.4 % | 1 of 1 |" in text
    assert "| paper | baseline | 0.005 | 2/8 [3.2-65.1 %] |" in text
    assert "| baseline: safety-tuned vs paper-tuned | collision | 8 | 1 / 0 | 1 |" in text
    n_other = int((frame.controller == "baseline").sum())
    hits = int(frame.collided.sum())
    assert f"| oos_paper_stress | paper | stress | baseline | 0.005 | recover | {hits}/{n_other} " in text
    assert f"| {hits} : 0, p " in text  # McNemar of the pair on the same runs
    assert (tmp_path / "results.md").read_text().strip() == text.strip()
