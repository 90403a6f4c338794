"""A Dask cluster on loopback (a scheduler and two worker processes, as a user starts them)
gives the same evaluation as local workers, the computation time aside; a plug-in controller
reaches the workers with its task."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from helpers import plugin_evaluate_command

pytest.importorskip("dask.distributed")

DASK = Path(sys.executable).parent / "dask"


@pytest.fixture
def cluster(tmp_path: Path):
    """``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1; yields the address."""
    from igtbench.experiments.parallel import loopback_cluster

    if not DASK.exists():
        pytest.skip("the dask command is not installed")
    with loopback_cluster(2, tmp_path, tmp_path) as address:
        yield address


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
