"""The pruned distance queries against a brute-force oracle that asks fcl about every pair.

The oracle places each hull, measures it against every obstacle with the certified single-pair
path (``robust_query``) and takes each group's nearest pair, exact ties going to the lower ball
bound, then the lower pair index (the rule ``DistanceModel`` documents). Pruning only decides
which pairs are asked, so every answer must agree to 1e-12 (in fact bit for bit), with either
pruning, on random poses, near obstacles and on a scene built to have ties and near-ties
(copies of the table top shifted by 0, 1e-12, 1e-9 and 1e-6 m).
"""

from __future__ import annotations

import fcl
import numpy as np
import pytest

from igtbench.model.distance import DistanceModel, HullDistances
from igtbench.model.pair_bounds import PRUNINGS, ball_bounds
from igtbench.model.pair_distance import POINT_RADIUS_M, Body, fcl_request, normal_between, robust_query
from igtbench.model.query_stats import QueryStats
from igtbench.model.robot import Robot
from igtbench.model.scenario import Scenario
from igtbench.model.specs import TABLE_ROBOT, TABLE_SCENARIO, load_scenario_spec

EXACT = 1e-12
SHIFTS_M = (0.0, 1e-12, 1e-9, 1e-6)  # copies of the table top, shifted up by these


def near_tie_scenario() -> Scenario:
    """The table scene with shifted copies of the table top: exact ties and near-ties everywhere."""
    spec = load_scenario_spec(TABLE_SCENARIO).model_dump(exclude_none=True)
    top = next(o for o in spec["obstacles"] if o["name"] == "table_top")
    for i, dz in enumerate(SHIFTS_M):
        copy = {**top, "name": f"table_top_{i}", "position": [*top["position"][:2], top["position"][2] + dz]}
        spec["obstacles"].append(copy)
    return Scenario.from_spec(type(load_scenario_spec(TABLE_SCENARIO)).model_validate(spec))


SCENES = {"table": (TABLE_ROBOT, TABLE_SCENARIO), "clinical": (None, None), "near_ties": (TABLE_ROBOT, None)}


@pytest.fixture(scope="module", params=sorted(SCENES))
def scene(request) -> tuple[Robot, Scenario]:
    robot_path, scenario_path = SCENES[request.param]
    robot = Robot.from_file(robot_path)
    scenario = near_tie_scenario() if request.param == "near_ties" else Scenario.from_file(scenario_path)
    return robot, scenario


class Oracle:
    """Every hull against every obstacle, certified, at one configuration."""

    def __init__(self, robot: Robot, scenario: Scenario) -> None:
        self.robot, self.scenario = robot, scenario
        self.bodies = [Body.of(h.mesh) for h in robot.hulls]
        self.obstacles = [Body.of(m) for m in scenario.meshes]
        self.lo = np.array([m.vertices.min(axis=0) for m in scenario.meshes])
        self.hi = np.array([m.vertices.max(axis=0) for m in scenario.meshes])
        self.request = fcl_request()

    def pairs(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """Per (hull, obstacle): signed distance, witness points, the tie key; hull centres."""
        poses = self.robot.link_poses(q)
        n_h, n_m = len(self.bodies), len(self.obstacles)
        d, pa, pb = np.empty((n_h, n_m)), np.empty((n_h, n_m, 3)), np.empty((n_h, n_m, 3))
        centres = np.empty((n_h, 3))
        for h, body in enumerate(self.bodies):
            pose = poses[self.robot.hulls[h].link_index]
            rot, trans = pose[:3, :3], pose[:3, 3]
            body.place(fcl.Transform(rot, trans), rot, trans)
            centres[h] = rot @ body.mesh.centre + trans
            for m, obstacle in enumerate(self.obstacles):
                d[h, m], pa[h, m], pb[h, m] = robust_query(body, obstacle, self.request)
        radii = np.array([np.linalg.norm(b.mesh.vertices - b.mesh.centre, axis=1).max() for b in self.bodies])
        return {"d": d, "pa": pa, "pb": pb, "key": ball_bounds(centres, radii, self.lo, self.hi), "centres": centres}

    def nearest(self, p: dict[str, np.ndarray], hulls: np.ndarray) -> tuple[int, int]:
        """The nearest (hull, obstacle) among ``hulls`` x all obstacles, by the tie rule."""
        rows = [(p["d"][h, m], p["key"][h, m], h * p["d"].shape[1] + m, h, m)
                for h in hulls.tolist() for m in range(p["d"].shape[1])]
        _, _, _, h, m = min(rows)
        return h, m

    def answer(self, p: dict[str, np.ndarray], groups: list[np.ndarray]) -> dict[str, np.ndarray]:
        picks = [self.nearest(p, g) for g in groups]
        h, m = np.array([x[0] for x in picks]), np.array([x[1] for x in picks])
        d, pa, pb = p["d"][h, m], p["pa"][h, m], p["pb"][h, m]
        centres_obs = np.array([mesh.centre for mesh in self.scenario.meshes])
        normal = np.array([normal_between(pa[i], pb[i], d[i], p["centres"][h[i]] - centres_obs[m[i]])
                           for i in range(len(h))])
        return {"distance_m": d, "robot_point": pa, "obstacle_point": pb, "normal": normal,
                "obstacle_index": m, "hull": h}


def poses(robot: Robot, scenario: Scenario, rng: np.random.Generator, n: int) -> np.ndarray:
    """Random poses within the limits, half of them near the start pose (near the patient)."""
    far = rng.uniform(robot.limits.q_min, robot.limits.q_max, size=(n // 2, robot.n_joints))
    near = np.clip(scenario.start_q + rng.normal(0.0, 0.15, size=(n - n // 2, robot.n_joints)),
                   robot.limits.q_min, robot.limits.q_max)
    return np.vstack([far, near])


def assert_same(got: HullDistances, want: dict[str, np.ndarray], hull: np.ndarray | None = None) -> None:
    for field in ("distance_m", "robot_point", "obstacle_point", "normal"):
        np.testing.assert_allclose(getattr(got, field), want[field], rtol=0.0, atol=EXACT, err_msg=field)
    np.testing.assert_array_equal(got.obstacle_index, want["obstacle_index"])
    if hull is not None:
        np.testing.assert_array_equal(hull, want["hull"])


@pytest.mark.parametrize("pruning", PRUNINGS)
def test_queries_equal_the_all_pairs_oracle(scene, pruning):
    robot, scenario = scene
    model, oracle = DistanceModel(robot, scenario, pruning), Oracle(robot, scenario)
    stats = model.count_queries()
    links = robot.hull_links
    link_groups = [np.flatnonzero(links == li) for li in range(len(robot.link_names))]
    all_hulls = np.arange(len(robot.hulls))
    qs = poses(robot, scenario, np.random.default_rng(31), 24)
    per_q = [oracle.pairs(q) for q in qs]
    for q, p in zip(qs, per_q, strict=True):
        assert_same(model.hull_distances(q), oracle.answer(p, [np.array([h]) for h in all_hulls]), all_hulls)
        pair = model.nearest_pair(q)
        whole = oracle.answer(p, [all_hulls])
        assert abs(pair.distance_m - whole["distance_m"][0]) <= EXACT
        np.testing.assert_allclose(pair.point_a, whole["robot_point"][0], rtol=0.0, atol=EXACT)
        np.testing.assert_allclose(pair.normal, whole["normal"][0], rtol=0.0, atol=EXACT)
    # Batched: several configurations per call, as the predictive controller and Fig. 5 ask.
    for start in range(0, len(qs), 6):
        batch, answers = qs[start:start + 6], per_q[start:start + 6]
        for (got, _), p in zip(model.link_distances_at(batch), answers, strict=True):
            assert_same(got, oracle.answer(p, link_groups), got.hull_index)
        want = [oracle.answer(p, [all_hulls])["distance_m"][0] for p in answers]
        np.testing.assert_allclose(model.min_distances_at(batch), want, rtol=0.0, atol=EXACT)
    assert stats.gjk_calls > 0 and stats.gjk_seconds > 0.0


def test_point_queries_equal_every_obstacle_asked(scene):
    """Points near the robot: the nearest obstacle of each, as asking every obstacle gives."""
    robot, scenario = scene
    model = DistanceModel(robot, scenario)
    lo = np.array([m.vertices.min(axis=0) for m in scenario.meshes])
    hi = np.array([m.vertices.max(axis=0) for m in scenario.meshes])
    rng = np.random.default_rng(32)
    for q in poses(robot, scenario, rng, 6):
        pts = model.hull_distances(q).robot_point[::3] + rng.normal(0.0, 0.03, size=(7, 3))
        dist, normal = model.point_distances(pts)
        for i, p in enumerate(pts):
            each = [model.point_distance(p, m) for m in range(len(scenario.meshes))]
            key = ball_bounds(p[None], POINT_RADIUS_M, lo, hi)[0]
            best = min(range(len(each)), key=lambda m: (each[m].distance_m, key[m], m))  # the tie rule
            assert abs(dist[i] - each[best].distance_m) <= EXACT
            np.testing.assert_allclose(normal[i], each[best].normal, rtol=0.0, atol=EXACT)


def test_prunings_agree_bit_for_bit_and_box_asks_fewer(scene):
    robot, scenario = scene
    models = {p: DistanceModel(robot, scenario, p) for p in PRUNINGS}
    counts = {p: m.count_queries() for p, m in models.items()}
    qs = poses(robot, scenario, np.random.default_rng(33), 40)
    for q in qs:
        ball, box = (models[p].link_distances_at(np.vstack([q, q + 0.01]))[0][0] for p in ("ball", "box"))
        for field in ("distance_m", "robot_point", "obstacle_point", "normal", "obstacle_index", "hull_index"):
            np.testing.assert_array_equal(getattr(ball, field), getattr(box, field))
        np.testing.assert_array_equal(models["ball"].min_distances_at(qs[:8]), models["box"].min_distances_at(qs[:8]))
    assert counts["box"].gjk_calls < counts["ball"].gjk_calls


def test_counter_is_off_unless_attached():
    model = DistanceModel(Robot.from_file(TABLE_ROBOT), Scenario.from_file(TABLE_SCENARIO))
    assert model.stats is None
    model.hull_distances(np.zeros(3))
    stats = model.count_queries()
    model.hull_distances(np.zeros(3))
    assert stats.gjk_calls >= len(model.robot.hulls) and stats.seconds_per_call > 0.0
    stats.reset()
    assert stats == QueryStats()


def test_unknown_pruning_is_refused():
    with pytest.raises(ValueError, match="unknown pruning"):
        DistanceModel(Robot.from_file(TABLE_ROBOT), Scenario.from_file(TABLE_SCENARIO), "sphere")  # type: ignore[arg-type]
