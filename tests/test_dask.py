"""A Dask cluster on loopback (a scheduler and two worker processes, as a user starts them)
gives the same evaluation as local workers, the computation time aside; a plug-in controller
reaches the workers with its task."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from helpers import plugin_evaluate_command

pytest.importorskip("dask.distributed")

DASK = Path(sys.executable).parent / "dask"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def cluster(tmp_path: Path):
    """``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1; yields the address."""
    from dask.distributed import Client

    if not DASK.exists():
        pytest.skip("the dask command is not installed")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = [open(tmp_path / f"dask_{i}.log", "w") for i in range(3)]  # closed in the finally block
    procs = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--dashboard-address", ":0"], stdout=logs[0], stderr=subprocess.STDOUT, cwd=tmp_path)]
    try:
        deadline = time.time() + 60
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if time.time() > deadline:
                    pytest.fail("the dask scheduler did not start: " + (tmp_path / "dask_0.log").read_text())
                time.sleep(0.2)
        for i in (1, 2):
            procs.append(subprocess.Popen([str(DASK), "worker", address, "--nworkers", "1", "--nthreads", "1",
                                           "--no-dashboard"], stdout=logs[i], stderr=subprocess.STDOUT, cwd=tmp_path))
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
        for f in logs:
            f.close()


def _evaluate(out: Path, *extra: str) -> pd.DataFrame:
    res = subprocess.run(plugin_evaluate_command(out, *extra), capture_output=True, text=True, timeout=900,
                         cwd=out.parent)
    assert res.returncode == 0, res.stderr[-3000:]
    return pd.read_csv(out / "metrics.csv").drop(columns=["t_c_ms"])


@pytest.mark.slow
def test_dask_cluster_equals_local_workers(tmp_path: Path, cluster: str, plugin_evaluation: Path) -> None:
    """The cluster's run against the same evaluation on one local worker (shared with the plug-in test)."""
    on_dask = _evaluate(tmp_path / "dask", "--executor", "dask", "--scheduler", cluster)
    local = pd.read_csv(plugin_evaluation / "metrics.csv").drop(columns=["t_c_ms"])
    pd.testing.assert_frame_equal(on_dask, local)
    assert sorted(set(local.controller)) == ["baseline", "predictive", "velocity_scaling"]
    pe_dask = pd.read_csv(tmp_path / "dask" / "prediction_error.csv")
    pe_local = pd.read_csv(plugin_evaluation / "prediction_error.csv")
    pd.testing.assert_frame_equal(pe_dask, pe_local)
