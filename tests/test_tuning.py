"""``igtbench tune`` end to end: outputs, kill and resume, and the Dask executor.

A tiny tune (2 movements, 4 calls, 2 of them initial points) takes about 10 s. The metrics config
gives the computation time t_c weight 0, so every cost, and with it every point the optimiser
asks for, repeats exactly between runs (t_c is the only number that is not reproducible).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from igtbench.control.controllers import ControllerParams
from igtbench.defaults import CONFIG_DIR
from igtbench.experiments.metrics import METRICS, REGISTRY

pytestmark = pytest.mark.slow  # end to end: the command line in subprocesses

TIMEOUT_S = 240
CALLS = 4
# Everything in history.csv that must repeat: all but the wall time and the computation time.
REPEATABLE = ["call", "N", "S", "eps_ub", *[m for m in METRICS if REGISTRY[m].repeatable], "collisions", "qp_failures",
              "min_distance_m", "cost", "best_cost"]


def _env() -> dict[str, str]:
    return {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200"}


@pytest.fixture(scope="module")
def metrics_config(tmp_path_factory) -> Path:
    cfg = yaml.safe_load((CONFIG_DIR / "metrics.yaml").read_text())
    cfg["weights"]["t_c_ms"] = 0.0
    path = tmp_path_factory.mktemp("cfg") / "metrics_no_tc.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def tune_args(out: Path, metrics_config: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "igtbench.cli", "tune", "--controller", "baseline", "--count", "2", "--seed", "3",
            "--calls", str(CALLS), "--initial-points", "2", "--jobs", "2", "--metrics-config", str(metrics_config),
            "--out", str(out), *extra]


def run_tune(out: Path, metrics_config: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(tune_args(out, metrics_config, *extra), env=_env(), capture_output=True, text=True,
                          timeout=TIMEOUT_S)


def history(out: Path) -> pd.DataFrame:
    return pd.read_csv(out / "history.csv")


def assert_same_history(a: Path, b: Path) -> None:
    x, y = history(a), history(b)
    assert len(x) == len(y) == CALLS
    for col in REPEATABLE:
        np.testing.assert_allclose(x[col].to_numpy(float), y[col].to_numpy(float), rtol=0.0, atol=1e-12, err_msg=col)


@pytest.fixture(scope="module")
def reference(tmp_path_factory, metrics_config: Path) -> Path:
    out = tmp_path_factory.mktemp("tune") / "ref"
    proc = run_tune(out, metrics_config)
    assert proc.returncode == 0, proc.stderr
    return out


def test_tune_outputs(reference: Path) -> None:
    h = history(reference)
    assert h["call"].tolist() == list(range(CALLS))
    # The first call is the paper's baseline value (configs/tuning.yaml initial_points).
    assert (h.loc[0, "N"], h.loc[0, "S"], h.loc[0, "eps_ub"]) == (16, 1.1e5, 0.12)
    assert ((h.N >= 4) & (h.N <= 30) & (h.S >= 1e2) & (h.S <= 1e7) & (h.eps_ub >= 1e-3) & (h.eps_ub <= 0.15)).all()
    assert (h["best_cost"] == h["cost"].cummin()).all()
    best = yaml.safe_load((reference / "best.yaml").read_text())
    row = h.loc[h["cost"].idxmin()]
    assert (best["N"], best["S"], best["eps_ub"]) == (int(row.N), pytest.approx(row.S), pytest.approx(row.eps_ub))
    ControllerParams.model_validate(best)  # loadable by --params
    assert (reference / "convergence.png").stat().st_size > 1000
    assert (reference / "objective.png").stat().st_size > 1000  # skopt's plot_objective of the last GP
    manifest = json.loads((reference / "manifest.json").read_text())
    assert manifest["config"]["controller"] == "baseline" and manifest["seed"] == 3
    assert len((reference / "calls.jsonl").read_text().splitlines()) == CALLS


def test_existing_tune_refused_without_resume(reference: Path, metrics_config: Path) -> None:
    proc = run_tune(reference, metrics_config)
    assert proc.returncode == 2
    assert "--resume" in proc.stderr and "Traceback" not in proc.stderr


def test_resume_of_finished_tune_replays_everything(reference: Path, metrics_config: Path, tmp_path: Path) -> None:
    out = tmp_path / "copy"
    subprocess.run(["cp", "-r", str(reference), str(out)], check=True)
    proc = run_tune(out, metrics_config, "--resume")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("(replayed)") == CALLS
    assert_same_history(reference, out)


def test_killed_tune_resumes_to_the_same_result(reference: Path, metrics_config: Path, tmp_path: Path) -> None:
    out = tmp_path / "killed"
    calls = out / "calls.jsonl"
    proc = subprocess.Popen(tune_args(out, metrics_config), env=_env(), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + TIMEOUT_S
    try:
        while time.time() < deadline and proc.poll() is None:
            if calls.exists() and len(calls.read_text().splitlines()) >= 2:
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the tune finished before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)  # the tune and its worker processes, no clean-up
    finally:
        proc.wait(timeout=30)
    finished_before = len(calls.read_text().splitlines())
    assert 2 <= finished_before < CALLS

    resumed = run_tune(out, metrics_config, "--resume")
    assert resumed.returncode == 0, resumed.stderr
    # Every finished call replayed (none repeated), the rest run once (none lost).
    assert resumed.stdout.count("(replayed)") == finished_before
    rows = [json.loads(line) for line in calls.read_text().splitlines()]
    assert [r["call"] for r in rows] == list(range(CALLS))
    assert_same_history(reference, out)


def test_dask_cluster_gives_the_local_result(reference: Path, metrics_config: Path, tmp_path: Path) -> None:
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        out = tmp_path / "dask"
        proc = run_tune(out, metrics_config, "--executor", "dask", "--scheduler", cluster.scheduler_address)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((out / "manifest.json").read_text())["executor"] == "dask"
    assert_same_history(reference, out)


def test_unreachable_scheduler_is_one_line_error(metrics_config: Path, tmp_path: Path) -> None:
    proc = run_tune(tmp_path / "x", metrics_config, "--executor", "dask", "--scheduler", "tcp://127.0.0.1:9")
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: --scheduler"), proc.stderr
