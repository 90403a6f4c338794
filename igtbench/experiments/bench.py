"""``igtbench bench``: where a control step's time goes, against an NLP and the bare floor.

Everything is measured in one run on the same machine and the same problems, so the ratios
are meaningful even on a noisy, shared machine; medians and percentiles, never single runs.

- step: the controllers as used everywhere (fused CasADi QP step), N = 16, with the linearisation
  and QP assembly compiled (:mod:`igtbench.control.jit`) and interpreted, side by side on the
  same movements;
- breakdown: the same runs through the reference path, which times the QP build apart;
- ipopt: the same MPC as a full NLP solved by IPOPT (``formulation: nlp``);
- floor: the QP solve alone on the recorded QP matrices (a solver of the same kind and sparsity),
  plus the same distance queries alone, on the same movements as the step;
- scaling: median step for N in {8, 16, 32} and for C-arcs cut into more hulls, both paths;
- QP solvers: the solver registry's compared entries (daqp, HPIPM, FATROP) against qpOASES on the
  QPs recorded at each N, and HPIPM on an OCP of the lifted problem's size
  (:mod:`igtbench.experiments.bench_qp`);
- screen: qpOASES on the full QP against the dense solve of the screened QP, rows, solves and
  steps side by side (:mod:`igtbench.experiments.bench_screen`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NotRequired, TypedDict

import casadi as ca
import numpy as np

from igtbench.control import jit
from igtbench.control.controllers import MPCController
from igtbench.control.params import StepTimings
from igtbench.control.problem import PointSet
from igtbench.control.registry import BUILT_IN
from igtbench.defaults import SAMPLE_TIME_S
from igtbench.experiments.bench_paths import (
    EvaluationWall,
    PathsResult,
    configurations,
    evaluation_wall,
    path_steps,
    paths_tables,
)
from igtbench.experiments.bench_qp import (
    LIFTED,
    LIFTED_REPEATS,
    TOLERANCE,
    SolverComparison,
    compare_on,
    lifted_ocp_estimate,
    record_qps,
    timed_solves,
)
from igtbench.experiments.bench_runs import max_abs_dq, median_step, side_by_side
from igtbench.experiments.bench_scenes import BenchScene, panda_scene
from igtbench.experiments.bench_screen import AFTER, BEFORE, ScreenResult, mpc, screen_bench, screen_tables
from igtbench.folder import Stage
from igtbench.io import write_atomic, write_json
from igtbench.model.robot import Robot
from igtbench.model.scenario import Scenario
from igtbench.model.specs import RobotSpec, load_robot_spec
from igtbench.model.world import World, build_world, load_world
from igtbench.report.tables import Table
from igtbench.sim.movements import Movement, generate_movements
from igtbench.sim.simulator import Trajectory, simulate

CONTROLLERS = BUILT_IN  # the paper's two MPCs (the bench times MPC internals)

BENCH = Stage("bench", None, ("bench.json",), precedence=80)


class TimeStats(TypedDict):
    """Times of one kind (a control step, a solve), over every sample, in ms."""

    median_ms: float
    p95_ms: float
    p99_ms: float
    n: int


class FloorTimes(TypedDict):
    """The floor of a step: the recorded QPs' bare solves, the distance queries alone, both."""

    qp_solve_only: TimeStats
    distance_queries_only: TimeStats
    floor: TimeStats


class ControllerBench(FloorTimes):
    """One controller at N = 16: its step on each path, where the step goes, and its ratios."""

    compiled: bool
    step: TimeStats
    step_interpreted: TimeStats
    reference_step: TimeStats
    breakdown_median_ms: dict[str, float]  # reference path: distances, alg_1_3, qp_build, qp_solve
    fast_breakdown_median_ms: dict[str, float]  # fast path: distances, alg_1_3, fused_qp
    fast_breakdown_interpreted_median_ms: dict[str, float]
    fast_vs_reference_max_abs_dq_rad: float
    compiled_vs_interpreted_max_abs_dq_rad: float
    qp_fallback_steps: int
    qp_rows: int
    ipopt_step: TimeStats
    ratio_step_to_ipopt: float
    ratio_step_to_floor: float
    ratio_interpreted_step_to_floor: float


class JitInfo(TypedDict):
    compiler: str | None
    flags: str
    compiled: bool


Scaling = dict[str, dict[int, float]]  # controller -> size -> median step [ms]


class BenchResult(TypedDict):
    """bench.json (:func:`run_bench`); a file of an older version may lack the scene's
    description and the screen."""

    quick: bool
    movements: int
    seed: int
    scene: str
    scene_description: NotRequired[str]
    controllers: dict[str, ControllerBench]
    scaling_N: Scaling
    scaling_N_interpreted: Scaling
    qp_solvers: dict[str, dict[int, dict[str, SolverComparison]]]  # controller -> N -> solver -> its solves
    qp_solver_tolerance: float
    screen: NotRequired[ScreenResult]
    paths: NotRequired[PathsResult]  # scene -> controller -> N -> configuration (bench_paths)
    evaluation_wall: NotRequired[dict[str, EvaluationWall]]
    scaling_hulls: Scaling
    scaling_hulls_interpreted: Scaling
    jit: JitInfo
    versions: dict[str, str]


def _stats(ms: np.ndarray) -> TimeStats:
    ms = np.asarray(ms, float)
    return {"median_ms": float(np.median(ms)), "p95_ms": float(np.percentile(ms, 95)),
            "p99_ms": float(np.percentile(ms, 99)), "n": int(ms.size)}


def _truncate(m: Movement, steps: int, ts: float = SAMPLE_TIME_S) -> Movement:
    """The first ``steps`` samples of a movement (as a movement of one or more segments)."""
    n_seg = max(1, int(np.ceil(steps * ts / m.segment_duration_s)))
    return Movement(m.index, m.segments_rad_s[:n_seg], m.segment_duration_s)


def has_carc(spec: RobotSpec) -> bool:
    """Whether the robot has a C-arc of arc hulls (which :func:`carc_variant` cuts finer)."""
    return any(link.name == "carc" and any(h.arc_segment is not None for h in link.hulls) for link in spec.links)


def _file(path: str | Path | None) -> str | None:
    return None if path is None else str(path)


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


def _runs(world: World, name: str, movements: list[Movement], **overrides: Any) -> tuple[list[Trajectory], Any]:
    ctrl = mpc(world, name, **overrides)
    return [simulate(world, ctrl, m) for m in movements], ctrl


def _pair(world: World, name: str, with_compiled: jit.JitMode = "tcc",
          **overrides: Any) -> tuple[MPCController, MPCController]:
    """The controller ``name`` with its functions built by ``with_compiled`` (where that compiler is
    found; gcc's first build takes seconds to minutes per size) and interpreted. Never ``auto``: a
    build that lands halfway would mix two builds in one column."""
    with jit.forced(with_compiled):
        compiled = mpc(world, name, **overrides)
    with jit.forced(False):
        interpreted = mpc(world, name, **overrides)
    return compiled, interpreted


def _floor(world: World, ctrl: MPCController, movements: list[Movement]) -> FloorTimes:
    """Replay the runs' QPs through a fresh solver, and their distance queries, alone (on
    ``ctrl``'s reference path; its fast path is restored afterwards)."""
    ctrl.core.fast = False
    future: list[tuple[np.ndarray, np.ndarray]] = []  # per step: future configurations, future points
    if ctrl.future_steps:
        real = ctrl.tracked_points
        n_links = ctrl.n_current_points

        def spy(q: np.ndarray, plan_shifted: np.ndarray, timings: StepTimings) -> PointSet:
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
        solve_ms += timed_solves(ctrl.core.fresh_qp_solver("floor_qp"), recorded)[0]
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


def run_bench(where: BenchScene, quick: bool = False, say: Callable[[str], None] = print,
              with_compiled: jit.JitMode = "tcc") -> BenchResult:
    """The benchmark on the scene ``where``; ``quick`` (a smoke run of every part: the
    fast tier of the tests runs it) times one movement cut to 40 steps, the NLP on 10 and the
    scaling on 20 steps at fewer sizes. ``with_compiled`` (tcc, gcc or off) builds the
    compiled column's functions (off: both columns are the interpreted path)."""
    count = 1 if quick else 3
    steps_nlp = 10 if quick else 40
    world = load_world(where.robot, where.scenario)
    movements = generate_movements(count, 11, where.movements).movements
    if quick:
        movements = [_truncate(movements[0], 40)]
    benched: dict[str, ControllerBench] = {}
    controllers: dict[str, tuple[MPCController, MPCController]] = {}  # N = 16, default robot: reused below
    for name in CONTROLLERS:
        say(f"{name}: compiled and interpreted fast path, reference path, IPOPT NLP, floor ...")
        pair = _pair(world, name, with_compiled, **where.params)
        ctrl = pair[0]
        controllers[name] = pair
        fast, plain = side_by_side(world, pair, movements)
        ctrl.core.fast = False  # the same controller on its reference path (a fresh build costs seconds)
        ref = [simulate(world, ctrl, m) for m in movements]
        nlp, _ = _runs(world, name, [_truncate(movements[0], steps_nlp)], formulation="nlp", **where.params)
        floor = _floor(world, ctrl, movements)
        step = np.concatenate([t.step_ms for t in fast])
        plain_step = np.concatenate([t.step_ms for t in plain])
        parts = np.vstack([t.timings_ms for t in ref])
        fast_parts = np.median(np.vstack([t.timings_ms for t in fast]), axis=0)
        plain_parts = np.median(np.vstack([t.timings_ms for t in plain]), axis=0)
        ipopt_step = np.concatenate([t.step_ms for t in nlp])
        benched[name] = {
            "compiled": ctrl.core.compiled,
            "step": _stats(step),
            "step_interpreted": _stats(plain_step),
            "reference_step": _stats(np.concatenate([t.step_ms for t in ref])),
            "breakdown_median_ms": dict(zip(("distances", "alg_1_3", "qp_build", "qp_solve"),
                                            np.median(parts, axis=0).tolist(), strict=True)),
            "fast_breakdown_median_ms": {"distances": float(fast_parts[0]), "alg_1_3": float(fast_parts[1]),
                                         "fused_qp": float(fast_parts[3])},
            "fast_breakdown_interpreted_median_ms": {"distances": float(plain_parts[0]),
                                                     "alg_1_3": float(plain_parts[1]), "fused_qp": float(plain_parts[3])},
            "fast_vs_reference_max_abs_dq_rad": max_abs_dq(fast, ref),
            "compiled_vs_interpreted_max_abs_dq_rad": max_abs_dq(fast, plain),
            "qp_fallback_steps": int(sum(t.qp_fallbacks for t in fast)),
            "qp_rows": int(ctrl.core.n_con),
            "ipopt_step": _stats(ipopt_step),
            **floor,
            "ratio_step_to_ipopt": float(np.median(step) / np.median(ipopt_step)),
            "ratio_step_to_floor": float(np.median(step) / floor["floor"]["median_ms"]),
            "ratio_interpreted_step_to_floor": float(np.median(plain_step) / floor["floor"]["median_ms"]),
        }
    say("scaling with N, and the QP solvers on the same QPs ...")
    scale_n: Scaling = {c: {} for c in CONTROLLERS}
    scale_n_plain: Scaling = {c: {} for c in CONTROLLERS}
    qp_solvers: dict[str, dict[int, dict[str, SolverComparison]]] = {c: {} for c in CONTROLLERS}
    short = [_truncate(movements[0], 20 if quick else 50)]
    for n in (8, 16) if quick else (8, 16, 32):
        for name in CONTROLLERS:
            pair = controllers[name] if n == controllers[name][0].params.N else _pair(world, name, with_compiled, N=n,
                                                                                   **where.params)
            fast, plain = side_by_side(world, pair, short)
            scale_n[name][n], scale_n_plain[name][n] = median_step(fast), median_step(plain)
            if not quick or n == 8:
                core = pair[0].core
                qps = record_qps(world, pair[0], short[0])
                qp_solvers[name][n] = compare_on(qps[:5] if quick else qps, core.n_var, core.n_con)
                qp_solvers[name][n][LIFTED] = lifted_ocp_estimate(n, core.n_points, core.n_u,
                                                                     repeats=3 if quick else LIFTED_REPEATS)
    say(f"before and after the screened dense solve ({BEFORE} against {AFTER}) ...")
    screen = screen_bench(world, short, (8,) if quick else (8, 16, 32), short[0], say=say, **where.params)
    say("before and after: every fast path off, the default's, the dense solve ...")
    configs = configurations(with_compiled)
    paths: PathsResult = {where.name: path_steps(world, short if quick else movements, (8,) if quick else (8, 16, 32),
                                                 configs, say, **where.params)}
    if not quick and where.name != "panda":  # the 7-joint arm beside the bench's robot, at N = 16
        panda = panda_scene()
        paths[panda.name] = path_steps(load_world(panda.robot, panda.scenario),
                                       generate_movements(1, 11, panda.movements).movements, (16,), configs,
                                       say, **panda.params)
    evaluation = evaluation_wall(_file(where.robot), _file(where.scenario), movements, configs, say, **where.params)
    spec = load_robot_spec(where.robot)
    scenario = Scenario.from_file(where.scenario)
    scale_h: Scaling = {c: {} for c in CONTROLLERS}
    scale_h_plain: Scaling = {c: {} for c in CONTROLLERS}
    hull_cuts = ((10, 20) if quick else (10, 20, 40)) if has_carc(spec) else ()  # C-arc segments
    if hull_cuts:
        say("scaling with the number of hulls ...")
    for segments in hull_cuts:
        w = build_world(Robot(carc_variant(spec, segments)), scenario)
        same_robot = len(w.robot.hulls) == len(world.robot.hulls)  # the default C-arc: reuse its controllers
        for name in CONTROLLERS:
            pair = controllers[name] if same_robot else _pair(w, name, with_compiled, **where.params)
            fast, plain = side_by_side(world if same_robot else w, pair, short)
            scale_h[name][len(w.robot.hulls)], scale_h_plain[name][len(w.robot.hulls)] = median_step(fast), median_step(plain)
    return {"quick": quick, "movements": count, "seed": 11, "scene": where.name, "scene_description": where.description,
            "controllers": benched, "scaling_N": scale_n, "scaling_N_interpreted": scale_n_plain, "qp_solvers": qp_solvers,
            "qp_solver_tolerance": TOLERANCE, "screen": screen, "paths": paths, "evaluation_wall": evaluation,
            "scaling_hulls": scale_h,
            "scaling_hulls_interpreted": scale_h_plain,
            "jit": {"compiler": _compiler_of(with_compiled),
                    "flags": " ".join(jit.TCC_FLAGS if with_compiled == "tcc" else jit.CFLAGS),
                    "compiled": all(pair[0].core.compiled for pair in controllers.values())},
            "versions": {"casadi": ca.CasadiMeta.version()}}


def _compiler_of(mode: jit.JitMode) -> str | None:
    found = {"tcc": jit.find_tcc, "gcc": jit.find_compiler}.get(mode, lambda: None)()
    return Path(found).name if found else None


def _scaling_table(sizes_of: Scaling, interpreted: Scaling, label: Callable[[int], str]) -> Table:
    """Median step per controller and size, compiled and interpreted rows side by side."""
    sizes = sorted(next(iter(sizes_of.values())), key=int)
    table = Table(["controller", "path", *[label(int(n)) for n in sizes]])
    for name, d in sizes_of.items():
        table.add(name, "compiled", *[f"{d[n]:.3f}" for n in sizes])
        table.add(name, "interpreted", *[f"{interpreted[name][n]:.3f}" for n in sizes])
    return table


def _solver_table(res: BenchResult) -> Table:
    """The other solvers against qpOASES per controller and N: median solve and the largest
    difference of the solutions (none for the lifted OCP, whose data are not the MPC's)."""
    table = Table(["controller", "N", "solver", "QPs", "solved", "median solve", "max abs diff to qpOASES",
                   f"same (<= {res['qp_solver_tolerance']:g})"])
    for name, by_n in res["qp_solvers"].items():
        for n, solvers in sorted(by_n.items(), key=lambda kv: int(kv[0])):
            for solver, r in solvers.items():
                diff = r["max_abs_diff_to_qpoases"]
                if solver == "qpoases" or diff is None:
                    shown, same = ("" if diff is not None else "other data"), ""
                else:
                    shown, same = f"{diff:.1e}", "yes" if diff <= res["qp_solver_tolerance"] else "no"
                label = f"{solver} (nx = {r['nx']}, {r['iterations']} iterations)" if "nx" in r else solver
                table.add(name, str(n), label, str(r["qps"]), str(r["solved"]), f"{r['median_ms']:.3f}", shown, same)
    return table


def bench_markdown(res: BenchResult) -> str:
    ctrls = res["controllers"]
    step = Table(["controller", "step median", "interpreted", "p95", "p99", "IPOPT NLP step",
                  "floor (QP solve + queries)", "step / IPOPT", "step / floor", "interpreted / floor"])
    for name, r in ctrls.items():
        step.add(name, f"{r['step']['median_ms']:.3f}", f"{r['step_interpreted']['median_ms']:.3f}",
                 f"{r['step']['p95_ms']:.3f}", f"{r['step']['p99_ms']:.3f}", f"{r['ipopt_step']['median_ms']:.1f}",
                 f"{r['floor']['median_ms']:.3f}", f"{r['ratio_step_to_ipopt']:.4f}", f"{r['ratio_step_to_floor']:.2f}",
                 f"{r['ratio_interpreted_step_to_floor']:.2f}")
    fast = Table(["controller", "path", "distances", "Alg. 1-3", "fused linearisation + QP build + solve", "step"])
    for name, r in ctrls.items():
        for path, b, st in (("compiled", r["fast_breakdown_median_ms"], r["step"]),
                            ("interpreted", r["fast_breakdown_interpreted_median_ms"], r["step_interpreted"])):
            fast.add(name, path, f"{b['distances']:.3f}", f"{b['alg_1_3']:.3f}", f"{b['fused_qp']:.3f}",
                     f"{st['median_ms']:.3f}")
    ref = Table(["controller", "distances", "Alg. 1-3", "QP build", "QP solve", "QP solve alone", "queries alone",
                 "fast == reference (max abs dq)", "compiled == interpreted (max abs dq)"])
    for name, r in ctrls.items():
        b = r["breakdown_median_ms"]
        ref.add(name, f"{b['distances']:.3f}", f"{b['alg_1_3']:.3f}", f"{b['qp_build']:.3f}", f"{b['qp_solve']:.3f}",
                f"{r['qp_solve_only']['median_ms']:.3f}", f"{r['distance_queries_only']['median_ms']:.3f}",
                f"{r['fast_vs_reference_max_abs_dq_rad']:.1e}", f"{r['compiled_vs_interpreted_max_abs_dq_rad']:.1e}")
    j = res["jit"]
    compiled_note = (f"compiled with {j['compiler']} {j['flags']}" if j["compiled"]
                     else "off (igtbench bench --compiled off) or no compiler: both columns are the interpreted path")
    parts = [
        "# igtbench bench\n\n"
        f"Both controllers at N = 16 on {res['movements']} movement(s) (seed {res['seed']}), paper parameters, "
        f"{res.get('scene_description', 'the table-only scene')}; all figures from one run on this machine, in ms. "
        f"\"compiled\": the linearisation as C ({compiled_note}); \"interpreted\": CasADi's virtual machine, "
        "run side by side on the same movements.\n\n" + step.markdown(),
        "Where the step goes (medians per step, ms; the rest is bookkeeping between the parts):\n\n" + fast.markdown(),
        "Breakdown (reference path, medians per step, ms):\n\n" + ref.markdown(),
        "Median step [ms] against the horizon N:\n\n"
        + _scaling_table(res["scaling_N"], res["scaling_N_interpreted"], lambda n: f"N = {n}").markdown(),
        *(["Median step [ms] against the number of robot hulls (C-arc cut finer), N = 16:\n\n"
           + _scaling_table(res["scaling_hulls"], res["scaling_hulls_interpreted"], lambda h: f"{h} hulls").markdown()]
          if any(res["scaling_hulls"].values()) else []),
        "QP solvers on the same recorded QPs, through bound buffers (the condensed QP as one stage for HPIPM and "
        "FATROP, which cannot split it into stages; qpOASES hot-started as in the run, daqp as CasADi calls it, the "
        "interior-point solvers cold), and HPIPM's Riccati recursion on an OCP of the lifted problem's size (joint "
        "motion, tracked points and the last two inputs as states; random data of a fixed seed, so no solution to "
        "compare); solve times in ms:\n\n"
        + _solver_table(res).markdown(),
    ]
    if "screen" in res:
        qp, step = screen_tables(res["screen"])
        parts += [f"Before ({BEFORE}: the full QP, hot-started) against after ({AFTER}: the exactly screened QP, cold, "
                  "the screen and its guard included), on the QPs of the scaling movement (solve times in ms):\n\n"
                  + qp.markdown(),
                  "The control step on the same movement, both solvers interleaved (medians, ms):\n\n" + step.markdown()]
    if "paths" in res:
        step_table, eval_table = paths_tables(res["paths"], res.get("evaluation_wall", {}))
        parts += ["Before against after: every configuration of the step's paths on the same movements, in turn "
                  "(fallbacks: the linearisation interpreted, the distance pass's and the screen's numpy forms, "
                  "qpOASES on the full QP; default: the linearisation compiled as in the first table, the compiled "
                  "distance pass, qpOASES; dense: the default with quadprog on the screened QP, opt-in); medians "
                  "per step, ms, on the bench's movements (the Panda: one of its own); the joint difference "
                  "from the fallbacks' closed loop:\n\n" + step_table.markdown(),
                  "An evaluation's runs per configuration (both controllers on the bench's movements, Fig. 5's "
                  "scoring of the other's point model and the metrics, as `igtbench evaluate` makes them, timed "
                  "run by run after one untimed run per controller): wall time per simulated step against the "
                  "mean control step t_c, medians over the runs:\n\n" + eval_table.markdown()]
    return "\n".join(parts)


def write_bench(res: BenchResult, out_dir: Path) -> None:
    write_json(out_dir / "bench.json", res)
    write_atomic(out_dir / "bench.md", bench_markdown(res))
