"""Time the distance queries: the controllers' query patterns before and after pruning, the
whole robot against the scenario, and one fcl hull-pair call.

Run with ``.venv/bin/python benchmarks/bench_distance.py`` (``--help`` for the options).

First part, before against after in one run: both controllers are simulated on ``--movements``
movements on the table-only and the clinical scene, and every distance query they and the
simulator make is recorded. Each step's queries are then replayed on two distance models that
differ only in their pruning (``ball``, the previous bound, as "before"; ``box``, the default,
as "after"), alternating which goes first, ``--repeats`` times. Per pattern it prints the GJK
(fcl.distance) calls per step, the time per call and the median distance time per step, and the
after / before ratios. The patterns: the controller's own (per hull at x(k) for the baseline;
per link at x(k) and the future configuration in one query, then the future points, for the
predictive one), the simulator's (the sampled intervals' substeps and x(k+1), 32 intervals per
query) and the Fig. 5 plan scoring (the true distance at every pose of every plan, 128 poses per
query); the batched patterns are given per simulated step (total time / steps).

Second part: every query timed on its own with ``time.perf_counter`` at random poses within the
joint limits (fixed seed), after a warm-up; the table gives the median and the 95th percentile.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import sys
import time
from collections.abc import Callable, Iterator
from importlib.metadata import version

import fcl
import numpy as np

from igtbench.control.registry import BUILT_IN, load_params, make_controller
from igtbench.model.distance import DistanceModel
from igtbench.model.specs import TABLE_ROBOT, TABLE_SCENARIO
from igtbench.model.world import World, load_world
from igtbench.sim.movements import generate_movements
from igtbench.sim.simulator import simulate
from igtbench.threads import one_blas_thread

one_blas_thread()  # as the CLI and its workers run

SCENES = {"table-only": (TABLE_ROBOT, TABLE_SCENARIO), "clinical": (None, None)}
BEFORE, AFTER = "ball", "box"  # the pruning before and after
PLAN_BATCH = 128  # poses per query of the Fig. 5 plan scoring (as igtbench.experiments.prediction)
Call = tuple[str, np.ndarray]  # a query: method name and argument


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Silence the file descriptor 1 (qpOASES prints its fallback messages there)."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def record_steps(world: World, name: str, movements: int, seed: int) -> dict[str, list[list[Call]]]:
    """Simulate controller ``name`` and return, per pattern, each step's distance queries."""
    dm = world.distances
    log: list[Call] = []
    methods = ("hull_distances", "link_distances_at", "point_distances", "min_distances_at")
    real = {m: getattr(dm, m) for m in methods}

    def spy(method: str) -> Callable[[np.ndarray], object]:
        def call(x: np.ndarray) -> object:
            log.append((method, np.array(x, copy=True)))
            return real[method](x)
        return call

    ctrl = make_controller(name, world, load_params(None, name))
    steps: dict[str, list[list[Call]]] = {"controller": [], "simulator": [], "plan scoring": []}
    for m in methods:
        setattr(dm, m, spy(m))  # instance attributes shadow the methods while recording
    try:
        with quiet_stdout():
            for movement in generate_movements(movements, seed).movements:
                log.clear()
                traj = simulate(world, ctrl, movement)
                # The controllers never ask min_distances_at; the simulator asks it for the start
                # pose (its first call, after the loop), then for the batched sampled intervals.
                for c in (c for c in log if c[0] != "min_distances_at"):
                    if c[0] != "point_distances":
                        steps["controller"].append([])
                    steps["controller"][-1].append(c)
                steps["simulator"] += [[c] for c in [c for c in log if c[0] == "min_distances_at"][1:]]
                k, n, nu = traj.plans.shape
                plan_poses = (traj.q[:k, None, :] + traj.ts_s * np.cumsum(traj.plans, axis=1)).reshape(-1, nu)
                batches = [[("min_distances_at", plan_poses[i:i + PLAN_BATCH])]
                           for i in range(0, len(plan_poses), PLAN_BATCH)]
                steps["plan scoring"] += batches
                steps.setdefault("_plan_steps", []).append([("steps", np.array([k]))])
    finally:
        for m in methods:
            delattr(dm, m)
    return steps


def replay(models: dict[str, DistanceModel], steps: list[list[Call]], repeats: int) -> dict[str, dict[str, float]]:
    """Each step's queries on every model in turn (the order alternating), timed per step."""
    stats = {label: model.count_queries() for label, model in models.items()}
    times: dict[str, list[float]] = {label: [] for label in models}
    calls: dict[str, float] = {}
    clock = time.perf_counter
    for r in range(repeats + 1):  # the first pass warms up and counts
        for step in steps:
            for label in (list(models) if r % 2 == 0 else list(models)[::-1]):
                model = models[label]
                t0 = clock()
                for method, x in step:
                    getattr(model, method)(x)
                if r:
                    times[label].append(clock() - t0)
        if r == 0:
            calls = {label: st.gjk_calls / len(steps) for label, st in stats.items()}
            for st in stats.values():
                st.reset()
    return {label: {"gjk_per_step": calls[label],
                    "us_per_gjk": 1e6 * stats[label].seconds_per_call,
                    "ms_per_step": 1e3 * float(np.median(times[label])),
                    "ms_total": 1e3 * float(np.sum(times[label])) / repeats}
            for label in models}


def patterns(movements: int, repeats: int, seed: int) -> None:
    """The first part of the module doc: before against after, per scene, controller and pattern."""
    rows = []
    for scene, (robot_path, scenario_path) in SCENES.items():
        world = load_world(robot_path, scenario_path)
        models = {label: DistanceModel(world.robot, world.scenario, label) for label in (BEFORE, AFTER)}
        for name in BUILT_IN:
            steps = record_steps(world, name, movements, seed)
            n_steps = sum(int(s[0][1][0]) for s in steps.pop("_plan_steps"))
            for pattern, per_step in steps.items():
                if pattern == "simulator" and name != BUILT_IN[0]:
                    continue  # the same pattern for both controllers
                res = replay(models, per_step, repeats)
                if pattern in ("simulator", "plan scoring"):  # per simulated step, not per batched query
                    for r in res.values():
                        r["gjk_per_step"] *= len(per_step) / n_steps
                        r["ms_per_step"] = r["ms_total"] / n_steps
                rows.append((scene, name if pattern != "simulator" else "both", pattern, res))
    print(f"Distance queries per simulated step, pruning '{BEFORE}' (before) against '{AFTER}' (after), "
          f"{movements} movement(s) (seed {seed}) per controller and scene, {repeats} replays; medians per step "
          "(simulator and plan scoring: total time / steps)\n")
    head = (f"{'scene':<11} {'controller':<11} {'pattern':<13} {'GJK/step':>17} {'us/GJK':>13} "
            f"{'ms/step':>15} {'ratio':>6}")
    print(head)
    print("-" * len(head))
    for scene, name, pattern, res in rows:
        b, a = res[BEFORE], res[AFTER]
        print(f"{scene:<11} {name:<11} {pattern:<13} {b['gjk_per_step']:>7.1f} -> {a['gjk_per_step']:>6.1f} "
              f"{b['us_per_gjk']:>5.2f} -> {a['us_per_gjk']:>4.2f} {b['ms_per_step']:>6.3f} -> {a['ms_per_step']:>5.3f} "
              f"{a['ms_per_step'] / b['ms_per_step']:>6.2f}")
    print()


def time_calls(fn: Callable[[int], object], n: int, warmup: int = 20) -> np.ndarray:
    """Seconds per call of fn(i) for i in 0..n-1 (each call timed on its own)."""
    for i in range(min(warmup, n)):
        fn(i)
    out = np.empty(n)
    clock = time.perf_counter
    for i in range(n):
        t0 = clock()
        fn(i)
        out[i] = clock() - t0
    return out


def fcl_object(mesh) -> fcl.CollisionObject:
    return fcl.CollisionObject(fcl.Convex(mesh.vertices, len(mesh.triangles), mesh.fcl_faces()), fcl.Transform())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=500, help="random joint configurations (default 500)")
    parser.add_argument("--rounds", type=int, default=4, help="passes over the poses per query (default 4)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--movements", type=int, default=2, help="movements per controller and scene (default 2)")
    parser.add_argument("--repeats", type=int, default=5, help="replays of the recorded queries (default 5)")
    parser.add_argument("--patterns-only", action="store_true", help="only the before/after part")
    args = parser.parse_args()

    patterns(args.movements, args.repeats, 11)
    if args.patterns_only:
        return

    world = load_world()
    robot, scenario, dm = world.robot, world.scenario, world.distances
    rng = np.random.default_rng(args.seed)
    qs = rng.uniform(robot.limits.q_min, robot.limits.q_max, size=(args.poses, robot.n_joints))
    n = args.poses * args.rounds
    q_of = lambda i: qs[i % args.poses]  # noqa: E731

    # One robot hull against the table top with python-fcl directly: the pose is set outside the
    # timed call, so this is the cost of a single fcl.distance between two convex hulls.
    names = [h.name for h in robot.hulls]
    table = scenario.obstacle_names.index("table_top")
    request = fcl.DistanceRequest(enable_nearest_points=True, enable_signed_distance=True)
    obstacle_objects = [fcl_object(m) for m in scenario.meshes]
    robot_objects = [fcl_object(h.mesh) for h in robot.hulls]
    poses = [robot.link_poses(q) for q in qs]

    def pair_call(hull: int) -> Callable[[int], object]:
        obj, link = robot_objects[hull], robot.hulls[hull].link_index
        transforms = [fcl.Transform(p[link, :3, :3], p[link, :3, 3]) for p in poses]

        def call(i: int) -> float:
            obj.setTransform(transforms[i % args.poses])  # not timed separately: ~1 us
            return fcl.distance(obj, obstacle_objects[table], request, fcl.DistanceResult())
        return call

    def all_pairs(i: int) -> float:
        """Every hull against every obstacle with fcl, no pruning (what a plain loop costs)."""
        p = poses[i % args.poses]
        best = np.inf
        for obj, h in zip(robot_objects, robot.hulls, strict=False):
            obj.setTransform(fcl.Transform(p[h.link_index, :3, :3], p[h.link_index, :3, 3]))
            for obs in obstacle_objects:
                best = min(best, fcl.distance(obj, obs, request, fcl.DistanceResult()))
        return best

    # points near the robot for the point query (the predictive controller's future points)
    points = np.array([robot.hull_world_vertices(q, int(rng.integers(len(robot.hulls)))).mean(axis=0) for q in qs])
    det = names.index("detector/housing")
    det_vertices = [robot.hull_world_vertices(q, det) for q in qs]
    table_vertices = scenario.meshes[table].vertices
    from igtbench import distance_between

    n_pairs = len(robot.hulls) * len(scenario.meshes)
    link = robot.hulls[det].link_index
    pooled = fcl.Transform()

    def set_pooled(i: int) -> None:
        pose = poses[i % args.poses]
        pooled.setRotation(pose[link, :3, :3])
        pooled.setTranslation(pose[link, :3, 3])

    rows = [
        (f"DistanceModel.hull_distances(q)  ({len(robot.hulls)} hulls x {len(scenario.meshes)} obstacles)",
         time_calls(lambda i: dm.hull_distances(q_of(i)), n)),
        ("DistanceModel.min_distance(q)", time_calls(lambda i: dm.min_distance(q_of(i)), n)),
        (f"plain fcl loop over all {n_pairs} pairs, no pruning", time_calls(all_pairs, n)),
        ("fcl.distance: detector/housing vs table_top", time_calls(pair_call(det), n)),
        ("fcl.distance: carc/arc_03 vs table_top", time_calls(pair_call(names.index("carc/arc_03")), n)),
        ("fcl.distance: larm/bearing vs table_top", time_calls(pair_call(names.index("larm/bearing")), n)),
        ("DistanceModel.point_distance(p)", time_calls(lambda i: dm.point_distance(points[i % args.poses]), n)),
        ("fcl.Transform(R, t): a link pose's transform, built",
         time_calls(lambda i: fcl.Transform(poses[i % args.poses][link, :3, :3], poses[i % args.poses][link, :3, 3]), n)),
        ("the same set on a pooled transform (what a query does)", time_calls(set_pooled, n)),
        ("distance_between(detector/housing, table_top)  (hulls + fcl objects built per call)",
         time_calls(lambda i: distance_between(det_vertices[i % args.poses], table_vertices), n)),
    ]

    print(f"igtbench distance benchmark: {args.poses} random poses x {args.rounds} rounds = {n} calls per query, "
          f"seed {args.seed}")
    print(f"python {platform.python_version()}, python-fcl {version('python-fcl')}, numpy {np.__version__}, "
          f"{platform.machine()} {platform.system()}")
    width = max(len(name) for name, _ in rows)
    print(f"\n{'query':<{width}}  {'median':>10}  {'p95':>10}  {'mean':>10}")
    print("-" * (width + 36))
    for name, t in rows:
        us = 1e6 * t
        print(f"{name:<{width}}  {np.median(us):>8.1f}us  {np.percentile(us, 95):>8.1f}us  {us.mean():>8.1f}us")


if __name__ == "__main__":
    main()
