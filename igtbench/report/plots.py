"""Figures: the robot and scenario in 3-D, and the traces of a closed-loop run."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from igtbench.model.world import World  # noqa: E402
from igtbench.report.colours import BASE_COLOUR, link_colour, scene_obstacle_colour  # noqa: E402
from igtbench.sim.simulator import Trajectory  # noqa: E402


def scene_bounds(world: World, q: np.ndarray, margin: float = 0.15) -> tuple[np.ndarray, float]:
    """The centre and half-width of a cube holding the obstacles, the static base and the robot
    at ``q`` and at its start pose (a frame that fits every robot, not only the C-arm)."""
    pts = [m.vertices for m in world.scenario.meshes] + [h.mesh.vertices for h in world.robot.base_hulls]
    for pose in (q, world.scenario.start_q):
        pts += world.robot.all_hull_world_vertices(pose)
    allv = np.vstack(pts)
    lo, hi = allv.min(axis=0), allv.max(axis=0)
    return 0.5 * (lo + hi), 0.5 * float((hi - lo).max()) * (1.0 + margin)


def _frame(ax: Any, world: World, q: np.ndarray, zoom: float = 1.0) -> None:
    centre, half = scene_bounds(world, q)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    ax.set_box_aspect((1.0, 1.0, 1.0), zoom=zoom)


def _add_hull(ax: Any, vertices: np.ndarray, triangles: np.ndarray, colour: str, alpha: float) -> None:
    ax.add_collection3d(Poly3DCollection(vertices[triangles], facecolor=colour, edgecolor="k", linewidths=0.15, alpha=alpha))


def _draw_scene(ax: Any, world: World, q: np.ndarray, alpha: float) -> None:
    """The robot's hulls at ``q`` coloured by link, and the obstacles in grey."""
    for hull, v in zip(world.robot.hulls, world.robot.all_hull_world_vertices(q), strict=False):
        _add_hull(ax, v, hull.mesh.triangles, link_colour(hull.link_index), alpha)
    for hull in world.robot.base_hulls:
        _add_hull(ax, hull.mesh.vertices, hull.mesh.triangles, BASE_COLOUR, 0.5)
    for i, mesh in enumerate(world.scenario.meshes):
        _add_hull(ax, mesh.vertices, mesh.triangles, scene_obstacle_colour(world.scenario.colours, i), 0.35)


def save(fig: Figure, path: Path | str) -> None:
    from igtbench.io import named_os_errors

    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    try:
        with named_os_errors(path):  # a full disk names the figure
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp.unlink(missing_ok=True)  # a link left there is removed, not written through
            fig.savefig(tmp, dpi=130, bbox_inches="tight")
            tmp.replace(path)
    finally:
        plt.close(fig)


def robot_figure(world: World, q: np.ndarray) -> Figure:
    """Hulls coloured by link, the obstacles in grey, and each link's closest point pair."""
    robot, scen = world.robot, world.scenario
    hd = world.distances.hull_distances(q)
    fig = plt.figure(figsize=(9, 8))
    ax = fig.add_subplot(projection="3d")
    _draw_scene(ax, world, q, 0.55)
    best = hd.link_argmin(robot.hull_links, len(robot.link_names))
    for li, h in enumerate(best):
        pr, po = hd.robot_point[h], hd.obstacle_point[h]
        ax.plot(*np.column_stack([pr, po]), color=link_colour(li), lw=2)
        ax.scatter(*pr, color="k", s=12)
        ax.scatter(*po, color="r", s=12)
        ax.text(*(0.5 * (pr + po)), f"{hd.distance_m[h]:.3f} m", fontsize=7)
    for li, name in enumerate(robot.link_names):
        ax.plot([], [], color=link_colour(li), lw=6, label=name)
    if robot.base_hulls:
        ax.plot([], [], color=BASE_COLOUR, lw=6, label="static base")
    for i, name in enumerate(scen.obstacle_names):
        ax.plot([], [], color=scene_obstacle_colour(scen.colours, i), lw=6, label=name)
    i_min = int(np.argmin(hd.distance_m))
    ax.set_title(
        f"{robot.name} in '{scen.name}' at q = {np.round(q, 3).tolist()} rad\n"
        f"minimum distance {hd.distance_m[i_min]:.4f} m ({robot.hulls[i_min].name} to "
        f"{scen.obstacle_names[hd.obstacle_index[i_min]]})",
        fontsize=9,
    )
    ax.legend(loc="upper left", fontsize=8)
    _frame(ax, world, q)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=18, azim=-60)
    return fig


def replay_axes(ax: Any, world: World, q: np.ndarray, points: np.ndarray, n_current: int, title: str) -> None:
    """One replay frame on a 3-D axes: hulls by link, obstacles, tracked points, true closest pair."""
    _draw_scene(ax, world, q, 0.5)
    ax.scatter(*points[:n_current].T, color="#111111", s=16, depthshade=False)
    if len(points) > n_current:
        ax.scatter(*points[n_current:].T, color="#ff8c00", s=28, depthshade=False)
    pair = world.distances.nearest_pair(q)
    ax.plot(*np.column_stack([pair.point_a, pair.point_b]), color="#d62728", lw=2)
    _frame(ax, world, world.scenario.start_q, zoom=1.15)
    ax.set_axis_off()
    ax.view_init(elev=18, azim=-60)
    ax.set_title(title, fontsize=8)


def trajectory_figures(traj: Trajectory, d_lb_m: float | None, eps_ub_m: float | None, out_dir: Path) -> list[Path]:
    """distance.png, joints.png and velocity.png for one run (the margin lines where the
    controller has a margin); returns the paths written."""
    t = traj.t_s
    t_q = np.append(t, t[-1] + traj.ts_s)
    paths = []

    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t_q, traj.distance_m, label="true minimum distance")
    if d_lb_m is not None:
        ax.axhline(d_lb_m, color="g", ls="--", lw=1, label="d_lb")
        if eps_ub_m is not None:
            ax.axhline(d_lb_m - eps_ub_m, color="r", ls=":", lw=1, label="d_lb - eps_ub (hard)")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance [m]")
    ax.set_title(f"{traj.controller}, movement {traj.movement}: min {traj.min_distance_m:.4f} m")
    ax.legend(fontsize=8)
    paths.append(out_dir / "distance.png")
    save(fig, paths[-1])

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for j in range(traj.q.shape[1]):
        axes[0].plot(t_q, traj.q[:, j], label=f"q{j + 1}")
        axes[1].step(t, traj.u[:, j], where="post", label=f"u{j + 1}")
    axes[0].set_ylabel("q [rad]")
    axes[1].set_ylabel("u [rad/s]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=8)
    axes[1].legend(fontsize=8)
    paths.append(out_dir / "joints.png")
    save(fig, paths[-1])

    fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    for j, name in enumerate(("x", "y", "z")):
        axes[j].step(t, traj.xd[:, j], where="post", color="k", ls="--", label="desired")
        axes[j].plot(t, traj.xe_dot[:, j], label="actual")
        axes[j].set_ylabel(f"omega_{name} [rad/s]")
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t [s]")
    paths.append(out_dir / "velocity.png")
    save(fig, paths[-1])
    return paths
