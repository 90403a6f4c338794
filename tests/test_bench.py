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
        # The fused step and the reference QP path drive the robot the same way; the compiled
        # functions give the interpreted numbers.
        assert r["fast_vs_reference_max_abs_dq_rad"] < 1e-9, name
        assert r["compiled_vs_interpreted_max_abs_dq_rad"] <= 1e-12, name
        for part in ("step", "step_interpreted", "reference_step", "ipopt_step", "qp_solve_only",
                     "distance_queries_only", "floor"):
            assert r[part]["n"] > 0 and r[part]["median_ms"] > 0.0, (name, part)
    for key in ("scaling_N", "scaling_N_interpreted"):
        assert sorted(map(int, res[key]["baseline"])) == [8, 16]
    for key in ("scaling_hulls", "scaling_hulls_interpreted"):
        assert len(res[key]["predictive"]) == 2
    for solvers in res["qp_solvers"]["baseline"].values():
        assert "qpoases" in solvers and all(r["qps"] > 0 for r in solvers.values())
        # Both active-set solvers get the recorded QPs through bound buffers: the same strictly
        # convex QPs, so the same solutions, up to where each solver stops (at most 2e-5 apart on
        # the full bench's QPs); an input filled wrongly moves a solution by orders more.
        if "daqp" in solvers:
            assert solvers["daqp"]["solved"] == solvers["qpoases"]["solved"] == solvers["qpoases"]["qps"]
            assert solvers["daqp"]["max_abs_diff_to_qpoases"] <= 1e-4
    for name, by_n in res["screen"].items():
        r = by_n["8"]
        # The screened dense solve follows qpOASES: the same closed loop to rounding, the same
        # solutions on the recorded QPs, no guard re-solve, fewer rows.
        assert r["max_abs_dq_rad"] <= 1e-9 and r["guard_resolves"] == 0, name
        assert r["qp"]["kept_max"] < r["qp"]["rows"], name
        for solver in ("quadprog", "daqp_direct"):
            assert r["qp"]["solvers"][solver]["max_abs_diff"] <= 1e-9 and r["qp"]["solvers"][solver]["failed"] == 0
    by_config = res["paths"]["paper"]["baseline"]["8"]
    assert list(by_config) == ["fallbacks", "default", "dense"]
    for name, by_n in res["paths"]["paper"].items():
        r = by_n["8"]
        # Every fast path of the default gives its fallback's numbers bit for bit; the dense solve
        # follows qpOASES to rounding.
        assert r["default"]["max_abs_dq_rad"] == 0.0 and r["fallbacks"]["max_abs_dq_rad"] == 0.0, name
        assert r["dense"]["max_abs_dq_rad"] <= 1e-9, name
    for config, e in res["evaluation_wall"].items():
        # A run's wall time contains its control steps: never below their sum.
        assert e["runs"] == 2 and e["steps"] == 80 and e["ratio"] >= 1.0, config
    text = (out / "bench.md").read_text()
    for heading in ("Where the step goes", "Breakdown", "against the horizon N", "number of robot hulls", "QP solvers",
                    "Before (qpoases", "Before against after", "wall time per simulated step"):
        assert heading in text


def test_the_panda_bench_scene_loads_with_its_parameters_and_no_c_arc() -> None:
    from igtbench.experiments.bench import has_carc
    from igtbench.experiments.bench_scenes import PANDA_EPS_UB_M, bench_scene
    from igtbench.model.specs import load_robot_spec
    from igtbench.model.world import load_world

    panda, paper = bench_scene("panda"), bench_scene("paper")
    world = load_world(panda.robot, panda.scenario)
    assert world.robot.n_joints == 7 and panda.params["eps_ub"] == PANDA_EPS_UB_M
    assert not has_carc(load_robot_spec(panda.robot)) and has_carc(load_robot_spec(paper.robot))
    assert paper.params == {}
