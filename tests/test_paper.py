"""``igtbench reproduce``: the whole pipeline at tiny sizes repeats exactly, resumes, and refuses bad files."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

pytestmark = pytest.mark.slow  # end to end: the command line in subprocesses

REPO = Path(__file__).resolve().parents[1]
# The default (clinical) scene and movements; N fixed and N free, one optimiser seed each; the
# factorial's quick sizes on movements of 2 x 2 s (tiny_factorial), a quarter of its steps.
TINY = {
    "tuning": {"count": 2, "seed": 1, "calls": 3, "n_initial_points": 2, "t_c_weight": 0.0, "bo_seeds": [0],
               "fixed_N": 16, "free_N": True},
    "evaluation": {"count": 2, "seed": 2},
    "study": {"participants": 2, "trials": 1, "seed": 3},
    "factorial": {"quick": True, "config": "factorial.yaml"},
}


def tiny_factorial(folder: Path) -> None:
    """experiments/factorial.yaml with shorter movements and its scene files as absolute paths,
    written to ``folder`` (where the pipeline file names it)."""
    source = REPO / "experiments" / "factorial.yaml"
    cfg = yaml.safe_load(source.read_text())
    cfg["movements"] |= {"segments": 2, "segment_duration_s": 2.0}
    for scene in cfg["scenes"].values():
        for key in ("robot", "scenario"):
            scene[key] = str((source.parent / scene[key]).resolve())
    (folder / "factorial.yaml").write_text(yaml.safe_dump(cfg))


TUNES = ("tune_baseline_N16_bo0", "tune_baseline_Nfree_bo0", "tune_predictive_N16_bo0", "tune_predictive_Nfree_bo0")


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200"}
    return subprocess.run([sys.executable, "-m", "igtbench.cli", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=400)


# What is committed of a run (no runs/, calls.jsonl, tune.json, evaluation.json, ablation.json).
CHECKPOINTS = ("**/runs", "**/calls.jsonl", "**/tune.json", "**/evaluation.json", "**/ablation.json")
# The outputs that the two runs must agree on; each must have been written again by the second.
COMPARED = ("table_ii.md", "table_ii.csv", "table_ii.tex", *(f"{t}/history.csv" for t in TUNES),
            "evaluation/metrics.csv", "study/trials.csv", "factorial/runs.csv", "factorial/factorial.md")


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory) -> tuple[Path, Path, Path, subprocess.CompletedProcess]:
    """Two runs of the same pipeline: ``a`` from an empty folder, then ``b`` from a copy of
    ``a``'s outputs without its checkpoints, which recomputes every stage (so the two are two
    computations with the same seeds); with ``b``'s process."""
    import shutil

    root = tmp_path_factory.mktemp("paper")
    pipe = root / "tiny.yaml"
    pipe.write_text(yaml.safe_dump(TINY))
    tiny_factorial(root)
    a, b = root / "a", root / "b"
    proc = cli("reproduce", "--pipeline", str(pipe), "--jobs", "2", "--out", str(a), cwd=root)
    assert proc.returncode == 0, proc.stderr
    shutil.copytree(a, b)
    for pattern in CHECKPOINTS:
        for p in b.glob(pattern):
            shutil.rmtree(p) if p.is_dir() else p.unlink()
    copied = {name: (b / name).stat().st_mtime_ns for name in COMPARED}
    proc = cli("reproduce", "--pipeline", str(pipe), "--jobs", "2", "--out", str(b), cwd=root)
    assert proc.returncode == 0, proc.stderr
    stale = [name for name in COMPARED if (b / name).stat().st_mtime_ns == copied[name]]
    assert not stale, f"not written again: {stale}"
    return a, b, pipe, proc


def without_tc(frame: pd.DataFrame) -> pd.DataFrame:
    return frame[[c for c in frame.columns if c != "t_c_ms"]]


def test_same_seeds_same_numbers(two_runs) -> None:
    a, b, _, _ = two_runs
    for name in ("table_ii.md", "table_ii.csv", "table_ii.tex"):
        assert (a / name).read_text() == (b / name).read_text(), name
    for t in TUNES:
        pd.testing.assert_frame_equal(
            pd.read_csv(a / f"{t}/history.csv").drop(columns=["t_c_ms", "wall_time_s"]),
            pd.read_csv(b / f"{t}/history.csv").drop(columns=["t_c_ms", "wall_time_s"]))
    for t in TUNES[::2]:  # N fixed: every call at N = 16
        assert set(pd.read_csv(a / f"{t}/history.csv").N) == {16}
    pd.testing.assert_frame_equal(without_tc(pd.read_csv(a / "evaluation/metrics.csv")),
                                  without_tc(pd.read_csv(b / "evaluation/metrics.csv")))
    pd.testing.assert_frame_equal(without_tc(pd.read_csv(a / "study/trials.csv")),
                                  without_tc(pd.read_csv(b / "study/trials.csv")))
    pd.testing.assert_frame_equal(without_tc(pd.read_csv(a / "factorial/runs.csv")),
                                  without_tc(pd.read_csv(b / "factorial/runs.csv")))
    assert (a / "factorial/factorial.md").read_text() == (b / "factorial/factorial.md").read_text()
    for name in ("README.md", "table_iii.md", "table_iii_paired.md", "table_iii_vr.md", "table_iii_vr_paired.md",
                 "fig5_prediction_error.png", "collisions_vr.md", "manifest.json"):
        assert (a / name).is_file(), name
    t2 = pd.read_csv(a / "table_ii.csv")
    assert list(zip(t2.controller, t2.tuned_with, strict=True)) == [
        ("baseline", "N = 16"), ("baseline", "N free"), ("predictive", "N = 16"), ("predictive", "N free")]


def test_rerun_of_a_finished_pipeline_only_rebuilds_tables(two_runs) -> None:
    a, _, pipe, _ = two_runs
    before = (a / "evaluation/metrics.csv").read_text()
    proc = cli("reproduce", "--pipeline", str(pipe), "--jobs", "2", "--out", str(a), cwd=a.parent)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("(replayed)") == len(TUNES) * TINY["tuning"]["calls"]
    assert "evaluating" not in proc.stdout and "virtual-operator study:" not in proc.stdout
    assert "paired factorial of the point models:" not in proc.stdout
    assert (a / "evaluation/metrics.csv").read_text() == before


def test_bad_pipeline_file_is_one_line_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({**TINY, "tuning": {**TINY["tuning"], "calls": "many"}}))
    proc = cli("reproduce", "--pipeline", str(bad), "--out", str(tmp_path / "x"), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "bad.yaml" in lines[0] and "calls" in lines[0], proc.stderr


def test_outputs_without_checkpoints_are_recomputed_alike(two_runs) -> None:
    """What is committed of a run (no checkpoints): rerunning recomputes every stage and gives
    the same numbers (the second of the two runs)."""
    a, b, _, proc = two_runs
    assert "(replayed)" not in proc.stdout
    assert "evaluating" in proc.stdout and "virtual-operator study:" in proc.stdout
    assert "paired factorial of the point models:" in proc.stdout
    assert (a / "table_ii.csv").read_text() == (b / "table_ii.csv").read_text()
    pd.testing.assert_frame_equal(without_tc(pd.read_csv(a / "study/trials.csv")),
                                  without_tc(pd.read_csv(b / "study/trials.csv")))


def test_a_pipeline_runs_the_controllers_and_stages_its_file_names(tmp_path: Path) -> None:
    """One controller, the tuning stage only: Table II of its tune, a README without Table III."""
    pipe = tmp_path / "tune_only.yaml"
    pipe.write_text(yaml.safe_dump({"controllers": ["predictive"], "stages": ["tuning"],
                                    "tuning": {**TINY["tuning"], "count": 1, "calls": 2, "n_initial_points": 2,
                                               "free_N": False},
                                    "evaluation": TINY["evaluation"]}))
    proc = cli("reproduce", "--pipeline", str(pipe), "--jobs", "1", "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "out"
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["tune_predictive_N16_bo0"]
    assert list(pd.read_csv(out / "table_ii.csv").controller) == ["predictive"]
    readme = (out / "README.md").read_text()
    assert "## Table II\n" in readme and "## Table III" not in readme and "## Fig. 5" not in readme
