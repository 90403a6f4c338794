"""The virtual-operator study: the operator model, the targets, and ``igtbench study`` end to end."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from igtbench.experiments.stats import table_iii
from igtbench.model.world import World
from igtbench.sim.operators import (
    Operator,
    OperatorTrial,
    StudyConfig,
    TrialSpec,
    choose_targets,
    choose_vias,
    closest_point_on_body,
    detector_rotation,
    draw_operators,
    load_study_config,
    orientation_error,
)

TS = 0.1


def drive_without_controller(world: World, trial: OperatorTrial) -> list[np.ndarray]:
    """Ideal kinematic tracking of the stick (u = J^+ x_d_dot), no obstacles, no limits."""
    robot = world.robot
    q = world.scenario.start_q.astype(float)
    qs = [q]
    for k in range(trial.n_steps(TS)):
        u = np.linalg.lstsq(robot.jacobian(q), trial.desired_at(k, k * TS, qs), rcond=1e-6)[0]
        q = q + TS * u
        qs.append(q)
        if trial.finished(k):
            break
    return qs


@pytest.fixture(scope="module")
def cfg() -> StudyConfig:
    return load_study_config()


@pytest.fixture(scope="module")
def targets(table_world: World, cfg: StudyConfig) -> list[np.ndarray]:
    return choose_targets(table_world, cfg)


def test_every_operator_reaches_every_target_in_free_space(table_world: World, cfg: StudyConfig, targets) -> None:
    robot = table_world.robot
    for op in draw_operators(cfg)[:5]:
        for j, target in enumerate(targets):
            trial = OperatorTrial(j, op, target, [cfg.seed, 2, op.participant, j], robot, cfg, TS)
            qs = drive_without_controller(table_world, trial)
            out = trial.outcome()
            assert out["reached"], (op, j, out)
            assert 0.0 < out["time_to_target_s"] < cfg.max_duration_s
            assert np.linalg.norm(orientation_error(robot, qs[-1], trial.target.rotation)) <= cfg.tolerance_rad


def test_a_quick_delayed_operator_overshoots_and_corrects(table_world: World, cfg: StudyConfig, targets) -> None:
    """Without tremor, a high gain and a long reaction time: the error passes through the
    tolerance, grows again past twice the tolerance (overshoot) and is brought back (reached)."""
    op = Operator(0, gain_per_s=2.0, delay_s=0.5, noise_rad_s=0.0, saturation_rad_s=0.3)
    for j, target in enumerate(targets):
        trial = OperatorTrial(j, op, target, [0], table_world.robot, cfg, TS)
        drive_without_controller(table_world, trial)
        err = np.array(trial.errors_rad)
        first_in = int(np.argmax(err <= cfg.tolerance_rad))
        assert err[first_in] <= cfg.tolerance_rad
        assert err[first_in:].max() > 2 * cfg.tolerance_rad, j  # overshoot
        assert trial.outcome()["reached"], j  # and corrected


def test_operator_stops_pushing_within_tolerance(table_world: World, cfg: StudyConfig, targets) -> None:
    op = Operator(0, gain_per_s=1.0, delay_s=0.0, noise_rad_s=0.0, saturation_rad_s=0.3)
    trial = OperatorTrial(0, op, targets[0], [0], table_world.robot, cfg, TS)
    assert np.all(trial.desired_at(0, 0.0, [targets[0]]) == 0.0)
    far = trial.desired_at(1, 0.1, [table_world.scenario.start_q.astype(float)])
    assert np.linalg.norm(far) == pytest.approx(0.3)  # saturated


def test_targets_are_close_to_the_table_and_seeded(table_world: World, cfg: StudyConfig, targets) -> None:
    lim = table_world.robot.limits
    assert len(targets) == cfg.targets.count
    for q in targets:
        d = table_world.distances.min_distance(q)
        assert cfg.targets.clearance_low_m <= d <= cfg.targets.clearance_high_m
        assert np.all(q >= lim.q_min) and np.all(q <= lim.q_max)
    again = choose_targets(table_world, cfg)
    assert all(np.array_equal(a, b) for a, b in zip(targets, again, strict=False))
    other = choose_targets(table_world, cfg.model_copy(update={"seed": cfg.seed + 1}))
    assert not np.array_equal(targets[0], other[0])


@pytest.fixture(scope="module")
def paper_world() -> World:
    from igtbench.defaults import CONFIG_DIR
    from igtbench.model.world import load_world

    return load_world(None, CONFIG_DIR / "scenario" / "paper.yaml")


def test_vias_turn_the_detector_close_over_the_table(paper_world: World, cfg: StudyConfig) -> None:
    """Each via pose is as close as a target, and the straight path from it to its target stays
    within turn_path_clearance_m of the table, clear of it, while the closest point moves at
    least turn_shift_m across the same body: the precondition of the paper's effect."""
    t = cfg.targets
    assert t.turn
    targets = choose_targets(paper_world, cfg)
    vias = choose_vias(paper_world, cfg, targets)
    dm = paper_world.distances
    for target, via in zip(targets, vias, strict=True):
        link_t, point_t, _ = closest_point_on_body(paper_world, target)
        link_v, point_v, d_v = closest_point_on_body(paper_world, via)
        assert t.clearance_low_m <= d_v <= t.clearance_high_m
        assert link_t == link_v and np.linalg.norm(point_t - point_v) >= t.turn_shift_m
        path = dm.min_distances_at(via + np.linspace(0.0, 1.0, 21)[:, None] * (target - via))
        assert 0.0 < path.min() and path.max() <= t.turn_path_clearance_m
    again = choose_vias(paper_world, cfg, targets)
    assert all(np.array_equal(a, b) for a, b in zip(vias, again, strict=True))


def test_operator_turns_through_the_via_before_the_target(paper_world: World, cfg: StudyConfig) -> None:
    targets = choose_targets(paper_world, cfg)
    vias = choose_vias(paper_world, cfg, targets)
    op = Operator(0, gain_per_s=1.2, delay_s=0.2, noise_rad_s=0.0, saturation_rad_s=0.3)
    robot = paper_world.robot
    for j, (target, via) in enumerate(zip(targets, vias, strict=True)):
        trial = OperatorTrial(j, op, target, [0], robot, cfg, TS, via_q=via)
        qs = drive_without_controller(paper_world, trial)
        assert trial.outcome()["reached"], j
        to_via = [np.linalg.norm(orientation_error(robot, q, detector_rotation(robot, via))) for q in qs]
        passed = int(np.argmax(np.array(to_via) <= 2 * cfg.tolerance_rad))
        assert to_via[passed] <= 2 * cfg.tolerance_rad, j  # went to the via pose ...
        assert np.linalg.norm(orientation_error(robot, qs[-1], trial.target.rotation)) <= cfg.tolerance_rad  # ... then on
        assert passed < len(qs) - 1


def test_trial_spec_keeps_its_via_pose(cfg: StudyConfig) -> None:
    op = Operator(3, gain_per_s=1.0, delay_s=0.2, noise_rad_s=0.01, saturation_rad_s=0.3)
    spec = TrialSpec(1, 3, 0, op, (0.1, 0.2, 0.3), (1, 2), cfg, (0.4, 0.5, 0.6))
    assert TrialSpec.from_json(json.loads(json.dumps(spec.to_json()))) == spec
    plain = TrialSpec(1, 3, 0, op, (0.1, 0.2, 0.3), (1, 2), cfg)
    assert "via_q" not in plain.to_json() and TrialSpec.from_json(plain.to_json()) == plain


def test_population_is_seeded_and_in_range(cfg: StudyConfig) -> None:
    ops = draw_operators(cfg)
    assert len(ops) == cfg.participants
    assert ops == draw_operators(cfg)
    pop = cfg.population
    for o in ops:
        assert pop.gain_per_s.low <= o.gain_per_s <= pop.gain_per_s.high
        assert pop.delay_s.low <= o.delay_s <= pop.delay_s.high
    assert len({o.gain_per_s for o in ops}) == len(ops)


# --------------------------------------------------------------------------- igtbench study


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200"}
    return subprocess.run([sys.executable, "-m", "igtbench.cli", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=300)


STUDY_ARGS = ["study", "--participants", "2", "--trials", "2", "--jobs", "2"]


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("study")
    proc = cli(*STUDY_ARGS, "--out", str(root / "st"), cwd=root)
    assert proc.returncode == 0, proc.stderr
    return root / "st"


@pytest.mark.slow
def test_study_writes_every_output(study_dir: Path) -> None:
    for name in ("trials.csv", "metrics.csv", "table.csv", "table.md", "table.tex", "collisions.csv", "collisions.md",
                 "prediction_error.csv", "prediction_error.png", "operators.csv", "targets.csv", "manifest.json"):
        assert (study_dir / name).is_file(), name
    trials = pd.read_csv(study_dir / "trials.csv")
    assert len(trials) == 2 * 2 * 2
    assert set(trials.controller) == {"baseline", "predictive"}
    # Counterbalanced: participant 0 starts with the baseline, participant 1 with the predictive.
    first = trials[trials.order == 1].groupby("participant").controller.first().to_dict()
    assert first == {0: "baseline", 1: "predictive"}
    coll = pd.read_csv(study_dir / "collisions.csv").set_index("controller")
    for c, g in trials.groupby("controller"):
        assert coll.loc[c, "collisions"] == g.collided.sum()
        assert coll.loc[c, "collisions_pct"] == pytest.approx(100 * g.collided.mean())
        assert coll.loc[c, "reached"] == g.reached.sum()
    manifest = json.loads((study_dir / "manifest.json").read_text())
    assert manifest["seed"] == 3 and manifest["config"]["study"]["participants"] == 2


@pytest.mark.slow
def test_study_table_is_the_evaluation_table(study_dir: Path) -> None:
    """Its Table III rows come from the same code as igtbench evaluate (stats.table_iii)."""
    metrics = pd.read_csv(study_dir / "metrics.csv")
    expected = table_iii(metrics)
    got = pd.read_csv(study_dir / "table.csv", index_col=0)
    pd.testing.assert_frame_equal(got, expected, check_dtype=False, atol=1e-5, rtol=1e-5)


@pytest.mark.slow
def test_finished_study_refused_and_resumed(study_dir: Path, tmp_path: Path) -> None:
    again = cli(*STUDY_ARGS, "--out", str(study_dir), cwd=tmp_path)
    assert again.returncode == 2 and "--force" in again.stderr and "Traceback" not in again.stderr
    part = tmp_path / "part"
    shutil.copytree(study_dir, part)
    (part / "manifest.json").unlink()
    removed = sorted((part / "runs").glob("*.json"))[:3]
    for f in removed:
        f.unlink()
    proc = cli(*STUDY_ARGS, "--out", str(part), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    a, b = pd.read_csv(study_dir / "trials.csv"), pd.read_csv(part / "trials.csv")
    cols = [c for c in a.columns if c != "t_c_ms"]
    pd.testing.assert_frame_equal(a[cols], b[cols])


@pytest.mark.slow
def test_bad_study_options_are_one_line_errors(tmp_path: Path) -> None:
    proc = cli("study", "--participants", "1", "--out", str(tmp_path / "x"), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: --participants"), proc.stderr
