"""Time the distance queries: whole robot against the scenario, and one fcl hull-pair call.

Run with ``.venv/bin/python benchmarks/bench_distance.py`` (``--help`` for the options). Every
query is timed on its own with ``time.perf_counter`` at random poses within the joint limits
(fixed seed), after a warm-up; the table gives the median and the 95th percentile per call.
"""

from __future__ import annotations

import argparse
import platform
import time
from collections.abc import Callable
from importlib.metadata import version

import fcl
import numpy as np

from igtbench.model.world import load_world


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
    args = parser.parse_args()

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
    rows = [
        (f"DistanceModel.hull_distances(q)  ({len(robot.hulls)} hulls x {len(scenario.meshes)} obstacles)",
         time_calls(lambda i: dm.hull_distances(q_of(i)), n)),
        ("DistanceModel.min_distance(q)", time_calls(lambda i: dm.min_distance(q_of(i)), n)),
        (f"plain fcl loop over all {n_pairs} pairs, no pruning", time_calls(all_pairs, n)),
        ("fcl.distance: detector/housing vs table_top", time_calls(pair_call(det), n)),
        ("fcl.distance: carc/arc_03 vs table_top", time_calls(pair_call(names.index("carc/arc_03")), n)),
        ("fcl.distance: larm/bearing vs table_top", time_calls(pair_call(names.index("larm/bearing")), n)),
        ("DistanceModel.point_distance(p)", time_calls(lambda i: dm.point_distance(points[i % args.poses]), n)),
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
