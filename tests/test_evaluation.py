"""``igtbench evaluate`` / ``report`` end to end in subprocesses: outputs, refusal, --force, resume.

Each evaluation of 3-4 movements takes about 10 s, so the finished evaluation and the uninterrupted
reference are module fixtures shared by the tests.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import default_sigint, signal_until_it_ends

from igtbench.experiments.metrics import EXTRA, METRICS, SAFETY

pytestmark = pytest.mark.slow  # end to end: the command line in subprocesses

COLUMNS = ["controller", "movement", *METRICS, *EXTRA, *SAFETY, "d_lb_m"]
TIMEOUT_S = 180


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200"}
    return subprocess.run([sys.executable, "-m", "igtbench.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=TIMEOUT_S)


def evaluate_args(out: Path, count: int = 3, seed: int = 5, jobs: int = 2) -> list[str]:
    return ["evaluate", "--count", str(count), "--seed", str(seed), "--jobs", str(jobs), "--out", str(out)]


def one_line_error(proc: subprocess.CompletedProcess) -> str:
    """Exit status 2 with exactly one non-empty 'error: ...' line on stderr and no traceback."""
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: "), proc.stderr
    return lines[0]


def run_mtimes(out: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}


def assert_same_metrics(a: Path, b: Path) -> None:
    """metrics.csv of two evaluations agree in every column but the computation time."""
    x, y = pd.read_csv(a / "metrics.csv"), pd.read_csv(b / "metrics.csv")
    assert list(x.columns) == list(y.columns) == COLUMNS
    assert len(x) == len(y)
    for col in COLUMNS:
        if col == "t_c_ms":
            continue
        if pd.api.types.is_float_dtype(x[col]):
            np.testing.assert_allclose(x[col], y[col], rtol=0.0, atol=1e-12, err_msg=col)
        else:
            assert x[col].tolist() == y[col].tolist(), col


# --------------------------------------------------------------------------- finished evaluation


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    root = tmp_path_factory.mktemp("eval")
    out = root / "ev"
    proc = cli(*evaluate_args(out), cwd=root)
    assert proc.returncode == 0, proc.stderr
    return out, proc


def copy_of(finished, tmp_path: Path) -> Path:
    out = tmp_path / "copy"
    shutil.copytree(finished[0], out)
    return out


def test_evaluate_writes_outputs(finished):
    out, proc = finished
    for name in ("metrics.csv", "table.csv", "table.md", "table.tex", "safety.csv", "safety.md", "prediction_error.csv",
                 "prediction_error.png", "manifest.json", "evaluation.json"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert (out / "prediction_error.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "Table III" in proc.stdout

    metrics = pd.read_csv(out / "metrics.csv")
    assert list(metrics.columns) == COLUMNS
    pairs = list(zip(metrics.controller, metrics.movement, strict=False))
    assert sorted(pairs) == sorted((c, m) for c in ("baseline", "predictive") for m in range(3))
    assert len(set(pairs)) == len(pairs) == 6
    assert metrics[list(METRICS)].notna().all().all()
    assert (metrics.t_c_ms > 0).all()
    assert set(metrics.collided.astype(str).str.lower()) <= {"true", "false"}
    assert ((metrics.t_ob_pct >= 0) & (metrics.t_ob_pct <= 100)).all()
    assert (metrics.min_distance_m <= metrics.d_ob_m + 1e-12).all()
    assert sorted(p.name for p in (out / "runs").glob("*.json")) == sorted(
        f"{c}_{m:04d}.json" for c in ("baseline", "predictive") for m in range(3))

    table = pd.read_csv(out / "table.csv", index_col=0)
    assert list(table.index) == ["t-test", "p-value", "Base mean", "Base sd", "New mean", "New sd"]
    assert table.loc["Base mean", "movements"] == 3 and table.loc["New mean", "movements"] == 3
    md = (out / "table.md").read_text()
    for label in table.index:
        assert f"| {label} |" in md
    assert "t-test" in (out / "table.tex").read_text()
    # Collision and breach rates never without their exact interval.
    safety = pd.read_csv(out / "safety.csv").set_index("controller")
    assert (safety.movements == 3).all() and (safety.collision_ci_high >= 0.7).all()
    assert "/3 [" in (out / "safety.md").read_text()

    pe = pd.read_csv(out / "prediction_error.csv")
    assert {"controller", "movement", "i", "n", "sum_error_m", "sum_sq_error_m2"} <= set(pe.columns)
    assert set(pe.controller) == {"baseline", "predictive"}

    man = json.loads((out / "manifest.json").read_text())
    assert man["seed"] == 5
    assert "git_commit" in man and man["git_commit"]
    assert man["versions"]["igtbench"] and man["versions"]["numpy"] and man["versions"]["python"]
    assert man["command"].startswith("igtbench evaluate")
    for part in ("--count 3", "--seed 5", "--jobs 2", f"--out {out}"):
        assert part in man["command"]
    assert man["resumed_runs"] == 0


def test_rerun_finished_is_refused(finished):
    out, _ = finished
    before = {str(p.relative_to(out)): p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    line = one_line_error(cli(*evaluate_args(out), cwd=out.parent))
    assert "already finished" in line and "--force" in line
    after = {str(p.relative_to(out)): p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    assert after == before  # nothing touched


def test_force_reruns(finished, tmp_path):
    out = copy_of(finished, tmp_path)
    old = run_mtimes(out)
    time.sleep(0.01)
    proc = cli(*evaluate_args(out), "--force", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    new = run_mtimes(out)
    assert set(new) == set(old)
    assert all(new[k] > old[k] for k in old)  # every run recomputed
    man = json.loads((out / "manifest.json").read_text())
    assert man["resumed_runs"] == 0
    assert "--force" in man["command"]
    assert_same_metrics(out, finished[0])


def test_other_settings_refused_unless_force(finished, tmp_path):
    out = copy_of(finished, tmp_path)
    before = (out / "metrics.csv").read_bytes()
    line = one_line_error(cli(*evaluate_args(out, seed=6), cwd=tmp_path))
    assert "other settings" in line and "--force" in line
    one_line_error(cli(*evaluate_args(out, count=2), cwd=tmp_path))
    assert (out / "metrics.csv").read_bytes() == before
    assert json.loads((out / "manifest.json").read_text())["seed"] == 5

    proc = cli(*evaluate_args(out, count=1, seed=6, jobs=1), "--force", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    man = json.loads((out / "manifest.json").read_text())
    assert man["seed"] == 6 and man["resumed_runs"] == 0
    metrics = pd.read_csv(out / "metrics.csv")
    assert sorted(zip(metrics.controller, metrics.movement, strict=False)) == [("baseline", 0), ("predictive", 0)]
    # The old evaluation's run files are gone, not mixed in.
    assert sorted(run_mtimes(out)) == ["baseline_0000.json", "predictive_0000.json"]


# --------------------------------------------------------------------------- report


def test_report_rebuilds_identical_table(finished, tmp_path):
    out = copy_of(finished, tmp_path)
    md, tex = (out / "table.md").read_text(), (out / "table.tex").read_text()
    for name in ("table.md", "table.tex", "table.csv", "prediction_error.png"):
        (out / name).unlink()
    exe = Path(sys.executable).with_name("igtbench")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "igtbench.cli"]
    proc = subprocess.run([*cmd, "report", str(out)], cwd=tmp_path, capture_output=True, text=True,
                          timeout=TIMEOUT_S, env={**os.environ, "MPLBACKEND": "Agg"})
    assert proc.returncode == 0, proc.stderr
    assert (out / "table.md").read_text() == md
    assert (out / "table.tex").read_text() == tex
    assert (out / "table.csv").is_file() and (out / "prediction_error.png").is_file()
    assert md.strip() in proc.stdout
    assert_same_metrics(out, finished[0])


def test_report_without_metrics(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    line = one_line_error(cli("report", str(empty), cwd=tmp_path))
    assert "metrics.csv" in line
    assert list(empty.iterdir()) == []


def test_report_missing_dir(tmp_path):
    one_line_error(cli("report", str(tmp_path / "nowhere"), cwd=tmp_path))


# --------------------------------------------------------------------------- interruption and resume

RESUME = dict(count=4, seed=5, jobs=1)
N_TASKS = 2 * RESUME["count"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("ref")
    out = root / "ref"
    proc = cli(*evaluate_args(out, **RESUME), cwd=root)
    assert proc.returncode == 0, proc.stderr
    return out


def start_and_interrupt(out: Path, sig: signal.Signals) -> tuple[int, str]:
    """Start the evaluation, signal it once runs are on disk (fewer than all); return its status and stderr.

    SIGINT waits for two runs, so that both controllers are built: a KeyboardInterrupt raised while
    CasADi builds a controller's expressions can be swallowed by CasADi's SWIG argument conversion
    (Ctrl-C then has no effect), so SIGINT is repeated if the process is still alive after 3 s.
    """
    env = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200"}
    proc = subprocess.Popen([sys.executable, "-m", "igtbench.cli", *evaluate_args(out, **RESUME)], cwd=out.parent,
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=default_sigint)
    try:
        deadline = time.monotonic() + TIMEOUT_S
        while True:
            n = len(list((out / "runs").glob("*.json"))) if (out / "runs").is_dir() else 0
            if n >= (2 if sig == signal.SIGINT else 1):
                break
            if proc.poll() is not None:
                pytest.fail(f"evaluation ended before the first run was written: {proc.stderr.read()}")
            if time.monotonic() > deadline:
                pytest.fail("no run file appeared in time")
            time.sleep(0.01)
        assert proc.poll() is None and n < N_TASKS, "evaluation finished before it could be interrupted"
        if sig == signal.SIGKILL:
            os.killpg(proc.pid, signal.SIGKILL)  # the whole group this test started
        else:
            signal_until_it_ends(proc, sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode, err


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT], ids=["SIGKILL", "SIGINT"])
def test_interrupt_and_resume(reference, tmp_path, sig):
    out = tmp_path / "ev"
    rc, err = start_and_interrupt(out, sig)
    assert rc != 0
    if sig == signal.SIGINT:
        assert "Traceback" not in err, err
        assert rc == 130 and "interrupted: finished runs are saved" in err, err
    assert not (out / "manifest.json").exists()
    done = run_mtimes(out)
    assert 1 <= len(done) < N_TASKS

    if sig == signal.SIGKILL:
        # An unfinished evaluation is still protected against other settings.
        line = one_line_error(cli(*evaluate_args(out, **{**RESUME, "seed": 6}), cwd=tmp_path))
        assert "other settings" in line
        assert run_mtimes(out) == done

    proc = cli(*evaluate_args(out, **RESUME), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    after = run_mtimes(out)
    assert len(after) == N_TASKS
    assert {k: after[k] for k in done} == done  # finished runs were skipped, not recomputed
    man = json.loads((out / "manifest.json").read_text())
    assert man["resumed_runs"] == len(done) >= 1
    assert_same_metrics(out, reference)
    # Fig. 5 data too (the solver's warm start leaves differences of order 1e-13).
    pa, pb = pd.read_csv(out / "prediction_error.csv"), pd.read_csv(reference / "prediction_error.csv")
    assert pa[["controller", "movement", "i", "n"]].equals(pb[["controller", "movement", "i", "n"]])
    for col in ("sum_error_m", "sum_sq_error_m2"):
        np.testing.assert_allclose(pa[col], pb[col], rtol=1e-9, atol=1e-10, err_msg=col)
    # The resumed run's table equals the uninterrupted one's except for the t_c column.
    ta = pd.read_csv(out / "table.csv", index_col=0).drop(columns="t_c_ms")
    tb = pd.read_csv(reference / "table.csv", index_col=0).drop(columns="t_c_ms")
    pd.testing.assert_frame_equal(ta, tb, rtol=1e-9, atol=1e-12)
