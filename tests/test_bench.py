"""``igtbench bench --quick``: every part of the benchmark runs, and the fast path equals the
reference path. Times are the benchmark's output, never a condition here."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from igtbench.cli import main


def test_bench_quick_fast_path_equals_reference(tmp_path: Path, monkeypatch, capsys) -> None:
    out = tmp_path / "bench"
    monkeypatch.setattr(sys, "argv", ["igtbench", "bench", "--quick", "--out", str(out)])
    try:
        main()
    except SystemExit as exc:
        assert not exc.code, capsys.readouterr().err
    res = json.loads((out / "bench.json").read_text())
    assert set(res["controllers"]) == {"baseline", "predictive"}
    for name, r in res["controllers"].items():
        # The fused step and the reference QP path drive the robot the same way.
        assert r["fast_vs_reference_max_abs_dq_rad"] < 1e-9, name
        for part in ("step", "reference_step", "ipopt_step", "qp_solve_only", "distance_queries_only", "floor"):
            assert r[part]["n"] > 0 and r[part]["median_ms"] > 0.0, (name, part)
    assert sorted(map(int, res["scaling_N"]["baseline"])) == [8, 16]
    assert len(res["scaling_hulls"]["predictive"]) == 2
    text = (out / "bench.md").read_text()
    for heading in ("Where the step goes", "Breakdown", "against the horizon N", "number of robot hulls"):
        assert heading in text
