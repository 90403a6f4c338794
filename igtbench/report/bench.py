"""``igtbench bench``: where a control step's time goes, against an NLP and the bare floor.

Everything is measured in one run on the same machine and the same problems, so the ratios
are meaningful even on a noisy, shared machine; medians and percentiles, never single runs.

- step: the controllers as used everywhere (fused CasADi QP step), N = 16;
- breakdown: the same runs through the reference path, which times the QP build apart;
- ipopt: the same MPC as a full NLP solved by IPOPT (``formulation: nlp``);
- floor: the QP solve alone on the recorded QP matrices (a solver of the same kind and sparsity),
  plus the same distance queries alone, on the same movements as the step;
- scaling: median step for N in {8, 16, 24, 32} and for C-arcs cut into more hulls.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from igtbench.control.controllers import MPCController
from igtbench.control.qp import bind_buffers
from igtbench.control.registry import BUILT_IN, load_params, make_controller
from igtbench.defaults import SAMPLE_TIME_S
from igtbench.folder import Stage
from igtbench.io import write_atomic, write_json
from igtbench.model.config import (
    TABLE_ROBOT,
    TABLE_SCENARIO,
    RobotSpec,
    load_robot_spec,
)
from igtbench.model.robot import Robot
from igtbench.model.scenario import Scenario
from igtbench.model.world import World, build_world, load_world
from igtbench.report.tables import Table
from igtbench.sim.movements import Movement, generate_movements
from igtbench.sim.simulator import Trajectory, simulate

CONTROLLERS = BUILT_IN  # the paper's two MPCs (the bench times MPC internals)

BENCH = Stage("bench", None, ("bench.json",), precedence=80)


def _stats(ms: np.ndarray) -> dict[str, float]:
    ms = np.asarray(ms, float)
    return {"median_ms": float(np.median(ms)), "p95_ms": float(np.percentile(ms, 95)),
            "p99_ms": float(np.percentile(ms, 99)), "n": int(ms.size)}


def _truncate(m: Movement, steps: int, ts: float = SAMPLE_TIME_S) -> Movement:
    """The first ``steps`` samples of a movement (as a movement of one or more segments)."""
    n_seg = max(1, int(np.ceil(steps * ts / m.segment_duration_s)))
    return Movement(m.index, m.segments_rad_s[:n_seg], m.segment_duration_s)


def carc_variant(spec: RobotSpec, segments: int) -> RobotSpec:
    """The robot with its C-arc cut into ``segments`` arc hulls over the same 200 degrees."""
    data = spec.model_dump(exclude_none=True)
    for link in data["links"]:
        if link["name"] != "carc":
            continue
        arcs = [h for h in link["hulls"] if "arc_segment" in h]
        rest = [h for h in link["hulls"] if "arc_segment" not in h]
        a0 = min(h["arc_segment"]["angle_start_deg"] for h in arcs)
        a1 = max(h["arc_segment"]["angle_end_deg"] for h in arcs)
        proto = arcs[0]["arc_segment"]
        edges = np.linspace(a0, a1, segments + 1)
        link["hulls"] = [
            {"name": f"arc_{i:02d}",
             "arc_segment": {**proto, "angle_start_deg": float(edges[i]), "angle_end_deg": float(edges[i + 1])}}
            for i in range(segments)
        ] + rest
    return RobotSpec.model_validate(data)


def _mpc(world: World, name: str, **overrides: Any) -> MPCController:
    """The MPC controller ``name`` (the bench times an MPC's parts)."""
    ctrl = make_controller(name, world, load_params(None, name, **overrides))
    assert isinstance(ctrl, MPCController), f"{name} is not an MPC"
    return ctrl


def _runs(world: World, name: str, movements: list[Movement], **overrides: Any) -> tuple[list[Trajectory], Any]:
    ctrl = _mpc(world, name, **overrides)
    return [simulate(world, ctrl, m) for m in movements], ctrl


def _floor(world: World, ctrl: MPCController, movements: list[Movement]) -> dict[str, Any]:
    """Replay the runs' QPs through a fresh solver, and their distance queries, alone (on
    ``ctrl``'s reference path; its fast path is restored afterwards)."""
    ctrl.core.fast = False
    future: list[tuple[np.ndarray, np.ndarray]] = []  # per step: future configurations, future points
    if ctrl.future_steps:
        real = ctrl.tracked_points
        n_links = ctrl.n_current_points

        def spy(q, plan_shifted, timings):
            out = real(q, plan_shifted, timings)
            q_plan = q + ctrl.params.ts_s * np.cumsum(plan_shifted, axis=0)
            future.append((q_plan[[n - 1 for n in ctrl.future_steps]], out.points_world[n_links:].copy()))
            return out

        ctrl.tracked_points = spy  # type: ignore[method-assign]  # a spy on the real method
    solve_ms: list[float] = []
    query_ms: list[float] = []
    dist = world.distances
    for movement in movements:
        ctrl.core.recorder = []
        future.clear()
        traj = simulate(world, ctrl, movement)
        recorded = ctrl.core.recorder
        # The bare solve: a fresh solver of the same kind and matrix sparsity as the fused
        # step's, called through CasADi's buffer interface (no conversion in the timed call) on
        # each recorded QP in turn, hot-starting as the run did.
        qp = ctrl.core.fresh_qp_solver("floor_qp")
        buf, evaluate, ins, outs = bind_buffers(qp)  # buf and outs must stay alive while evaluating
        for args in recorded:
            for i in range(qp.n_in()):
                value = args.get(qp.name_in(i), 0.0)
                dm = ca.DM.ones(qp.sparsity_in(i)) * float(value) if isinstance(value, (int, float)) else ca.DM(value)
                ins[i][:] = np.asarray(ca.project(dm, qp.sparsity_in(i)).nonzeros())
            t0 = time.perf_counter()
            evaluate()
            solve_ms.append(1e3 * (time.perf_counter() - t0))
        # The same queries the controller makes: per hull at x(k) for the baseline; per link at
        # x(k) and at each future configuration (one batched query), then the future points,
        # for the predictive controller.
        for k in range(traj.steps):
            t0 = time.perf_counter()
            if future:
                q_f, pts = future[k]
                dist.link_distances_at(np.vstack([traj.q[k][None], q_f]))
                dist.point_distances(pts)
            else:
                dist.hull_distances(traj.q[k])
            query_ms.append(1e3 * (time.perf_counter() - t0))
    ctrl.core.recorder = None
    ctrl.core.fast = True
    vars(ctrl).pop("tracked_points", None)  # the spy (an instance attribute) goes; the method is back
    total = np.array(solve_ms) + np.array(query_ms)
    return {"qp_solve_only": _stats(np.asarray(solve_ms)), "distance_queries_only": _stats(np.asarray(query_ms)),
            "floor": _stats(total)}


# The benchmark's scene: the table-only scene. On the clinical scene the paper's baseline starts
# inside its 12 cm margin, every step's QP goes to the fallback solver, and the benchmark would time
# the fallback rather than the controller (measured: baseline 3.6 ms, predictive 1.3 ms there).
BENCH_ROBOT, BENCH_SCENARIO = TABLE_ROBOT, TABLE_SCENARIO


def run_bench(quick: bool = False, say: Callable[[str], None] = print) -> dict[str, Any]:
    """The benchmark; ``quick`` (a smoke run of every part: the fast tier of the tests runs it)
    times one movement cut to 40 steps, the NLP on 10 and the scaling on 20 steps at fewer sizes."""
    count = 1 if quick else 3
    steps_nlp = 10 if quick else 40
    world = load_world(BENCH_ROBOT, BENCH_SCENARIO)
    movements = generate_movements(count, 11).movements
    if quick:
        movements = [_truncate(movements[0], 40)]
    out: dict[str, Any] = {"quick": quick, "movements": count, "seed": 11, "controllers": {}}
    controllers: dict[str, MPCController] = {}  # N = 16 on the default robot, reused below
    for name in CONTROLLERS:
        say(f"{name}: fast path, reference path, IPOPT NLP, floor ...")
        fast, ctrl = _runs(world, name, movements)
        controllers[name] = ctrl
        ctrl.core.fast = False  # the same controller on its reference path (a fresh build costs seconds)
        ref = [simulate(world, ctrl, m) for m in movements]
        nlp, _ = _runs(world, name, [_truncate(movements[0], steps_nlp)], formulation="nlp")
        floor = _floor(world, ctrl, movements)
        step = np.concatenate([t.step_ms for t in fast])
        parts = np.vstack([t.timings_ms for t in ref])
        fast_parts = np.median(np.vstack([t.timings_ms for t in fast]), axis=0)
        same = max(float(np.abs(a.q - b.q).max()) for a, b in zip(fast, ref, strict=False))
        ipopt_step = np.concatenate([t.step_ms for t in nlp])
        out["controllers"][name] = {
            "step": _stats(step),
            "reference_step": _stats(np.concatenate([t.step_ms for t in ref])),
            "breakdown_median_ms": dict(zip(("distances", "alg_1_3", "qp_build", "qp_solve"),
                                            np.median(parts, axis=0).tolist(), strict=True)),
            "fast_breakdown_median_ms": {"distances": float(fast_parts[0]), "alg_1_3": float(fast_parts[1]),
                                         "fused_qp": float(fast_parts[3])},
            "fast_vs_reference_max_abs_dq_rad": same,
            "ipopt_step": _stats(ipopt_step),
            **floor,
            "ratio_step_to_ipopt": float(np.median(step) / np.median(ipopt_step)),
            "ratio_step_to_floor": float(np.median(step) / floor["floor"]["median_ms"]),
        }
    say("scaling with N ...")
    scale_n: dict[str, dict[int, float]] = {c: {} for c in CONTROLLERS}
    short = [_truncate(movements[0], 20 if quick else 50)]
    for n in (8, 16) if quick else (8, 16, 24, 32):
        for name in CONTROLLERS:
            trajs = ([simulate(world, controllers[name], m) for m in short] if n == controllers[name].params.N
                     else _runs(world, name, short, N=n)[0])
            scale_n[name][n] = float(np.median(np.concatenate([t.step_ms for t in trajs])))
    out["scaling_N"] = scale_n
    say("scaling with the number of hulls ...")
    spec = load_robot_spec(BENCH_ROBOT)
    scenario = Scenario.from_file(BENCH_SCENARIO)
    scale_h: dict[str, dict[int, float]] = {c: {} for c in CONTROLLERS}
    for segments in (10, 20) if quick else (10, 20, 40):
        w = build_world(Robot(carc_variant(spec, segments)), scenario)
        same_robot = len(w.robot.hulls) == len(world.robot.hulls)  # the default C-arc: reuse its controllers
        for name in CONTROLLERS:
            trajs = ([simulate(world, controllers[name], m) for m in short] if same_robot else _runs(w, name, short)[0])
            scale_h[name][len(w.robot.hulls)] = float(np.median(np.concatenate([t.step_ms for t in trajs])))
    out["scaling_hulls"] = scale_h
    out["versions"] = {"casadi": ca.CasadiMeta.version()}
    return out


def bench_markdown(res: dict[str, Any]) -> str:
    ctrls = res["controllers"]
    step = Table(["controller", "step median", "p95", "p99", "IPOPT NLP step", "floor (QP solve + queries)",
                  "step / IPOPT", "step / floor"])
    for name, r in ctrls.items():
        step.add(name, f"{r['step']['median_ms']:.3f}", f"{r['step']['p95_ms']:.3f}", f"{r['step']['p99_ms']:.3f}",
                 f"{r['ipopt_step']['median_ms']:.1f}", f"{r['floor']['median_ms']:.3f}",
                 f"{r['ratio_step_to_ipopt']:.4f}", f"{r['ratio_step_to_floor']:.2f}")
    fast = Table(["controller", "distances", "Alg. 1-3", "fused linearisation + QP build + solve", "step"])
    for name, r in ctrls.items():
        b = r["fast_breakdown_median_ms"]
        fast.add(name, f"{b['distances']:.3f}", f"{b['alg_1_3']:.3f}", f"{b['fused_qp']:.3f}", f"{r['step']['median_ms']:.3f}")
    ref = Table(["controller", "distances", "Alg. 1-3", "QP build", "QP solve", "QP solve alone", "queries alone",
                 "fast == reference (max abs dq)"])
    for name, r in ctrls.items():
        b = r["breakdown_median_ms"]
        ref.add(name, f"{b['distances']:.3f}", f"{b['alg_1_3']:.3f}", f"{b['qp_build']:.3f}", f"{b['qp_solve']:.3f}",
                f"{r['qp_solve_only']['median_ms']:.3f}", f"{r['distance_queries_only']['median_ms']:.3f}",
                f"{r['fast_vs_reference_max_abs_dq_rad']:.1e}")
    ns = sorted(next(iter(res["scaling_N"].values())))
    by_n = Table(["controller", *[f"N = {n}" for n in ns]])
    for name, d in res["scaling_N"].items():
        by_n.add(name, *[f"{d[n]:.3f}" for n in ns])
    hs = sorted(next(iter(res["scaling_hulls"].values())))
    by_h = Table(["controller", *[f"{h} hulls" for h in hs]])
    for name, d in res["scaling_hulls"].items():
        by_h.add(name, *[f"{d[h]:.3f}" for h in hs])
    parts = [
        "# igtbench bench\n\n"
        f"Both controllers at N = 16 on {res['movements']} movement(s) (seed {res['seed']}), paper parameters, "
        "the table-only scene; all figures from one run on this machine, in ms.\n\n" + step.markdown(),
        "Where the step goes (medians per step, ms; the rest is bookkeeping between the parts):\n\n" + fast.markdown(),
        "Breakdown (reference path, medians per step, ms):\n\n" + ref.markdown(),
        "Median step [ms] against the horizon N:\n\n" + by_n.markdown(),
        "Median step [ms] against the number of robot hulls (C-arc cut finer), N = 16:\n\n" + by_h.markdown(),
    ]
    return "\n".join(parts)


def write_bench(res: dict[str, Any], out_dir: Path) -> None:
    write_json(out_dir / "bench.json", res)
    write_atomic(out_dir / "bench.md", bench_markdown(res))
