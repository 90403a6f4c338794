"""URDF import: forward kinematics against yourdfpy's own, hulls that contain their elements,
prismatic Jacobians against finite differences, one-line errors, and the shipped Panda."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yourdfpy
from scipy.spatial import Delaunay

from igtbench.config import ConfigError, parse_model, read_yaml
from igtbench.defaults import CONFIG_DIR
from igtbench.model.robot import Robot
from igtbench.model.specs import RobotSpec
from igtbench.model.urdf import ImportOptions, import_urdf, kdop_cover

CHAIN_URDF = """<?xml version="1.0"?>
<robot name="test_chain">
  <link name="base">
    <collision><geometry><box size="0.3 0.3 0.1"/></geometry></collision>
  </link>
  <link name="l1">
    <collision><origin xyz="0 0 0.25" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.5"/></geometry></collision>
  </link>
  <link name="l2">
    <collision><origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/><geometry><box size="0.05 0.06 0.4"/></geometry></collision>
  </link>
  <link name="l2_cap">
    <collision><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <link name="l3">
    <collision><origin xyz="0 0 -0.05" rpy="0.3 0.2 0.1"/>
      <geometry><mesh filename="meshes/tool.stl" scale="1 1 2"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><origin xyz="0 0 0.05" rpy="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" velocity="1.0" effort="1"/>
  </joint>
  <joint name="j2" type="prismatic">
    <parent link="l1"/><child link="l2"/><origin xyz="0 0 0.5" rpy="0.2 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.3" velocity="0.2" effort="1"/>
  </joint>
  <joint name="cap" type="fixed">
    <parent link="l2"/><child link="l2_cap"/><origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="j3" type="continuous">
    <parent link="l2"/><child link="l3"/><origin xyz="0.4 0 -0.05" rpy="0 0.5 0"/><axis xyz="0 1 1"/>
    <limit velocity="2.0" effort="1"/>
  </joint>
</robot>
"""


@pytest.fixture(scope="module")
def chain(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("urdf")
    (d / "meshes").mkdir()
    mesh = trimesh.creation.icosphere(subdivisions=1, radius=0.03)
    mesh.vertices *= [1.0, 0.6, 0.8]
    mesh.export(d / "meshes" / "tool.stl")
    (d / "chain.urdf").write_text(CHAIN_URDF)
    return d / "chain.urdf"


@pytest.fixture(scope="module")
def imported(chain):
    return import_urdf(chain, ImportOptions(task="twist", max_vertices=10_000))


def reference_pose(urdf: yourdfpy.URDF, link: str, q: np.ndarray) -> np.ndarray:
    """yourdfpy's pose of ``link`` at ``q``, as the robot file's convention has it: the map from
    the link's q = 0 world coordinates to world coordinates at q."""
    urdf.update_cfg(np.zeros(len(q)))
    at_zero = urdf.get_transform(link, urdf.base_link)
    urdf.update_cfg(q)
    return urdf.get_transform(link, urdf.base_link) @ np.linalg.inv(at_zero)


def test_structure_limits_and_base(imported):
    spec = imported.spec
    assert [j.name for j in spec.joints] == ["j1", "j2", "j3"]
    assert [j.type for j in spec.joints] == ["revolute", "prismatic", "revolute"]
    assert [(lk.name, lk.after_joint) for lk in spec.links] == [("base", 0), ("l1", 1), ("l2", 2), ("l3", 3)]
    assert [h.name for h in spec.links[2].hulls] == ["l2_0", "l2_cap_0"]  # the fixed child merged into l2
    assert spec.joints[1].position_limits_rad == (-0.1, 0.3)
    assert spec.joints[2].position_limits_rad == pytest.approx((-2 * np.pi, 2 * np.pi))  # continuous
    assert spec.joints[0].acceleration_limit_rad_s2 == pytest.approx(4.0)  # the named defaults
    assert spec.joints[0].jerk_limit_rad_s3 == pytest.approx(40.0)
    assert any("acceleration or jerk" in w for w in imported.warnings)
    assert spec.home_q == pytest.approx([0.0, 0.1, 0.0])  # the limits' midpoints
    robot = Robot(spec)
    assert robot.link_names == ["l1", "l2", "l3"] and robot.base_link_names == ["base"]
    assert robot.task_dim == 6
    assert spec.provenance is not None and len(spec.provenance["urdf_sha256"]) == 64


def test_forward_kinematics_equal_yourdfpy(chain, imported):
    robot = Robot(imported.spec)
    urdf = yourdfpy.URDF.load(str(chain), load_meshes=False, build_collision_scene_graph=False)
    rng = np.random.default_rng(4)
    worst = 0.0
    for _ in range(20):
        q = rng.uniform(robot.limits.q_min, robot.limits.q_max)
        poses = robot.link_poses(q)
        for li, name in enumerate(robot.link_names):
            worst = max(worst, float(np.abs(poses[li] - reference_pose(urdf, name, q)).max()))
    assert worst < 1e-9


def _element_points(chain: Path) -> dict[str, np.ndarray]:
    """Each collision element's own points at q = 0 (world): box corners, points on the true
    cylinder and sphere surfaces, the mesh's vertices."""
    urdf = yourdfpy.URDF.load(str(chain), load_meshes=False, build_collision_scene_graph=False)
    urdf.update_cfg(np.zeros(3))
    rng = np.random.default_rng(0)
    out = {}
    for link in urdf.robot.links:
        for el in link.collisions:
            g = el.geometry
            if g.box is not None:
                local = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * 0.5 * np.asarray(g.box.size)
            elif g.cylinder is not None:
                a = rng.uniform(0, 2 * np.pi, 400)
                z = rng.uniform(-0.5, 0.5, 400) * g.cylinder.length
                local = np.column_stack([g.cylinder.radius * np.cos(a), g.cylinder.radius * np.sin(a), z])
            elif g.sphere is not None:
                v = rng.normal(size=(400, 3))
                local = g.sphere.radius * v / np.linalg.norm(v, axis=1, keepdims=True)
            else:
                local = np.asarray(trimesh.load(str(chain.parent / g.mesh.filename)).vertices) * np.asarray(g.mesh.scale)
            tf = urdf.get_transform(link.name, urdf.base_link) @ (np.eye(4) if el.origin is None else el.origin)
            out[link.name] = local @ tf[:3, :3].T + tf[:3, 3]
    return out


def _inside(points: np.ndarray, hull_vertices: np.ndarray, tol: float = 1e-9) -> bool:
    from scipy.spatial import ConvexHull

    eq = ConvexHull(hull_vertices).equations
    return bool(np.all(points @ eq[:, :3].T + eq[:, 3] <= tol))


def test_each_hull_contains_its_element(chain, imported):
    robot = Robot(imported.spec)
    elements = _element_points(chain)
    hulls = {h.name.split("/")[1].rsplit("_", 1)[0]: h.mesh.vertices for h in robot.hulls + robot.base_hulls}
    assert set(hulls) == set(elements)
    for name, pts in elements.items():
        assert _inside(pts, hulls[name]), name


def test_kdop_cover_contains_the_points():
    pts = np.random.default_rng(1).normal(size=(500, 3)) * [0.1, 0.2, 0.05]
    cover = kdop_cover(pts)
    assert len(cover) <= 50 and _inside(pts, cover)
    assert Delaunay(cover).find_simplex(pts.mean(axis=0)) >= 0


def test_prismatic_jacobians_equal_finite_differences(imported):
    robot = Robot(imported.spec)
    q = np.array([0.3, 0.12, -0.7])
    p_link = np.array([0.45, 0.02, 0.4])  # a point on l3, q = 0 world coordinates
    jac_fd = np.empty((3, 3))
    pose0 = robot.link_pose(q, 2)
    p_world = pose0[:3, :3] @ p_link + pose0[:3, 3]
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = 1e-7
        pj = robot.link_pose(q + dq, 2)
        jac_fd[:, j] = (pj[:3, :3] @ p_link + pj[:3, 3] - p_world) / 1e-7
    assert np.abs(robot.point_jacobian(q, 2, p_world) - jac_fd).max() < 1e-6
    f = robot.casadi_functions()
    assert np.abs(np.asarray(f["Jp_l3"](q, p_world)) - jac_fd).max() < 1e-6
    assert np.abs(np.asarray(f["J"](q)) - robot.jacobian(q)).max() < 1e-12
    assert np.allclose(robot.jacobian(q)[3:, 1], 0.0)  # a prismatic joint turns nothing


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "igtbench.cli", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('<joint name="j3" type="continuous">',
                         '<joint name="j3" type="continuous"><mimic joint="j1" multiplier="2"/>'), "mimics 'j1'"),
    (lambda t: t.replace("meshes/tool.stl", "meshes/missing.stl"), "mesh file 'meshes/missing.stl' not found"),
    (lambda t: t.replace('<robot name="test_chain">', '<robot name="test_chain"'), "not a readable URDF"),
])
def test_bad_urdfs_are_one_line_errors(chain, tmp_path, edit, message):
    bad = chain.parent / f"bad_{abs(hash(message))}.urdf"
    bad.write_text(edit(CHAIN_URDF))
    r = _cli("robot", "import", str(bad), "--out", str(tmp_path / "r.yaml"))
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "r.yaml").exists()


def test_import_command_writes_a_loadable_file(chain, tmp_path):
    out = tmp_path / "chain.yaml"
    r = _cli("robot", "import", str(chain), "--out", str(out), "--home", "0.1,0,0.2", "--task", "linear_velocity")
    assert r.returncode == 0, r.stderr
    spec = parse_model(RobotSpec, read_yaml(out), str(out))
    assert spec.home_q == [0.1, 0.0, 0.2] and spec.task.kind == "linear_velocity"
    r = _cli("robot", "import", str(chain), "--out", str(tmp_path / "x.yaml"), "--home", "0,9,0")
    assert r.returncode == 2 and "--home: j2 outside the joint limits" in r.stderr


def test_a_mimic_joint_of_a_frozen_joint_is_frozen(chain):
    text = CHAIN_URDF.replace('<joint name="j3" type="continuous">',
                              '<joint name="j3" type="continuous"><mimic joint="j2" multiplier="2"/>')
    path = chain.parent / "mimic.urdf"
    path.write_text(text)
    with pytest.raises(ConfigError, match="no moving joint|mimics"):
        import_urdf(path, ImportOptions())
    spec = import_urdf(path, ImportOptions(freeze={"j2": 0.1})).spec
    assert [j.name for j in spec.joints] == ["j1"]


def _panda_description() -> Path | None:
    root = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
    return root / "panda_description" if (root / "panda_description" / "urdf" / "panda.urdf").is_file() else None


@pytest.mark.skipif(_panda_description() is None, reason="example-robot-data is not installed (extra 'robots')")
def test_the_shipped_panda_is_the_import_of_its_urdf():
    d = _panda_description()
    assert d is not None
    committed = read_yaml(CONFIG_DIR / "robot" / "panda.yaml")
    opts = ImportOptions(**committed["provenance"]["options"] | {
        "package_dirs": [d.parent.parent.parent], "srdf": d / "srdf" / "panda.srdf", "limits_file": None})
    fresh = import_urdf(d / "urdf" / "panda.urdf", opts).data
    fresh["provenance"].pop("versions"), committed["provenance"].pop("versions")
    fresh["provenance"]["options"]["package_dirs"] = committed["provenance"]["options"]["package_dirs"]
    assert fresh == committed


@pytest.mark.skipif(importlib.util.find_spec("coacd") is None, reason="coacd is not installed (extra 'decompose')")
def test_a_concave_mesh_is_decomposed_and_cached(tmp_path, monkeypatch):
    """An L-shaped mesh becomes several convex parts (coacd approximates; it does not promise a
    cover); the second import reads them from the cache (keyed by the mesh's sha256)."""
    monkeypatch.setenv("IGTBENCH_CACHE_DIR", str(tmp_path / "cache"))
    arm = trimesh.creation.box([0.1, 0.3, 0.1], trimesh.transformations.translation_matrix([-0.1, 0.2, 0]))
    ell = trimesh.util.concatenate([trimesh.creation.box([0.3, 0.1, 0.1]), arm])
    (tmp_path / "ell.stl").write_bytes(trimesh.exchange.stl.export_stl(ell))
    (tmp_path / "ell.urdf").write_text(
        '<robot name="ell"><link name="base"/><link name="l1"><collision><geometry><mesh filename="ell.stl"/></geometry>'
        '</collision></link><joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" velocity="1" effort="1"/></joint></robot>')
    opts = ImportOptions(decompose="coacd", coacd_threshold=0.05, max_hulls_per_link=8)
    first = import_urdf(tmp_path / "ell.urdf", opts)
    hulls = [np.asarray(h.hull.vertices) for h in first.spec.links[0].hulls]
    assert len(hulls) >= 2
    assert list((tmp_path / "cache" / "coacd").glob("*.npz"))
    again = import_urdf(tmp_path / "ell.urdf", opts)
    assert again.data["links"] == first.data["links"]
