"""Figures: the robot and scenario in 3-D, and the traces of a closed-loop run."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from igtbench.model.world import World  # noqa: E402
from igtbench.report.colours import LINK_COLOURS  # noqa: E402
from igtbench.sim.simulator import Trajectory  # noqa: E402


def _add_hull(ax, vertices: np.ndarray, triangles: np.ndarray, colour: str, alpha: float) -> None:
    ax.add_collection3d(Poly3DCollection(vertices[triangles], facecolor=colour, edgecolor="k", linewidths=0.15, alpha=alpha))


def _draw_scene(ax, world: World, q: np.ndarray, alpha: float) -> None:
    """The robot's hulls at ``q`` coloured by link, and the obstacles in grey."""
    for hull, v in zip(world.robot.hulls, world.robot.all_hull_world_vertices(q), strict=False):
        _add_hull(ax, v, hull.mesh.triangles, LINK_COLOURS[hull.link_index % len(LINK_COLOURS)], alpha)
    for mesh in world.scenario.meshes:
        _add_hull(ax, mesh.vertices, mesh.triangles, "#999999", 0.35)


def save(fig, path: Path | str) -> None:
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


def robot_figure(world: World, q: np.ndarray):
    """Hulls coloured by link, the obstacles in grey, and each link's closest point pair."""
    robot, scen = world.robot, world.scenario
    hd = world.distances.hull_distances(q)
    fig = plt.figure(figsize=(9, 8))
    ax = fig.add_subplot(projection="3d")
    _draw_scene(ax, world, q, 0.55)
    best = hd.link_argmin(robot.hull_links, len(robot.link_names))
    for li, h in enumerate(best):
        pr, po = hd.robot_point[h], hd.obstacle_point[h]
        ax.plot(*np.column_stack([pr, po]), color=LINK_COLOURS[li % len(LINK_COLOURS)], lw=2)
        ax.scatter(*pr, color="k", s=12)
        ax.scatter(*po, color="r", s=12)
        ax.text(*(0.5 * (pr + po)), f"{hd.distance_m[h]:.3f} m", fontsize=7)
    for li, name in enumerate(robot.link_names):
        ax.plot([], [], color=LINK_COLOURS[li % len(LINK_COLOURS)], lw=6, label=name)
    ax.plot([], [], color="#999999", lw=6, label="obstacles")
    i_min = int(np.argmin(hd.distance_m))
    ax.set_title(
        f"{robot.name} in '{scen.name}' at q = {np.round(q, 3).tolist()} rad\n"
        f"minimum distance {hd.distance_m[i_min]:.4f} m ({robot.hulls[i_min].name} to "
        f"{scen.obstacle_names[hd.obstacle_index[i_min]]})",
        fontsize=9,
    )
    ax.legend(loc="upper left", fontsize=8)
    ax.set_xlim(-1.5, 1.5)
    ax.set_ylim(-1.5, 1.5)
    ax.set_zlim(-1.1, 1.9)
    ax.set_box_aspect((3.0, 3.0, 3.0))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=18, azim=-60)
    return fig


def replay_axes(ax, world: World, q: np.ndarray, points: np.ndarray, n_current: int, title: str) -> None:
    """One replay frame on a 3-D axes: hulls by link, obstacles, tracked points, true closest pair."""
    _draw_scene(ax, world, q, 0.5)
    ax.scatter(*points[:n_current].T, color="#111111", s=16, depthshade=False)
    if len(points) > n_current:
        ax.scatter(*points[n_current:].T, color="#ff8c00", s=28, depthshade=False)
    pair = world.distances.nearest_pair(q)
    ax.plot(*np.column_stack([pair.point_a, pair.point_b]), color="#d62728", lw=2)
    ax.set_xlim(-1.3, 1.3)
    ax.set_ylim(-1.3, 1.3)
    ax.set_zlim(-1.0, 1.6)
    ax.set_box_aspect((2.6, 2.6, 2.6), zoom=1.15)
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
