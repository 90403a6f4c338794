"""Replay of a recorded run: a self-contained HTML animation (plotly) and a short GIF (matplotlib).

The HTML page inlines plotly.js, so it opens offline; it animates every robot hull and obstacle
over the run, with the tracked closest points (current ones in black, the predictive
controller's future points carried back to the current pose in orange), the true closest pair
of the whole robot as a red segment, and the time and true distance in the title; plotly's
play / pause buttons and slider scrub through the samples.

A run is either a folder written by ``igtbench simulate`` (its ``trajectory.npz``), or a folder
written by ``igtbench evaluate`` or ``igtbench study``: their runs keep only metrics, so the
chosen movement is simulated again from the folder's ``evaluation.json`` (deterministic: the
same numbers as the recorded run, computation time aside).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from igtbench.defaults import SAMPLE_TIME_S
from igtbench.io import kept_configs, write_atomic
from igtbench.model.config import ConfigError
from igtbench.model.world import World, load_world

CURRENT_COLOUR, FUTURE_COLOUR, PAIR_COLOUR = "#111111", "#ff8c00", "#d62728"
MAX_FRAMES = 200


@dataclass(frozen=True)
class Replay:
    """What the viewer draws: per sample k the pose, the tracked points and the true distance."""

    world: World
    controller: str
    title: str
    t_s: np.ndarray  # (K,)
    q: np.ndarray  # (K, n_joints)
    points_world: np.ndarray  # (K, M, 3)
    n_current: int  # the first n_current points are current closest points, the rest future ones
    distance_m: np.ndarray  # (K,)


def _world_of(run_dir: Path, robot: str | None, scenario: str | None) -> World:
    """The world a run folder was made in: its kept copies of the robot and scenario files, or
    (a folder written before they were kept) the files its manifest names."""
    kept_robot, kept_scenario = kept_configs(run_dir)
    return load_world(kept_robot or robot, kept_scenario or scenario)


def _n_current(world: World, controller: str, n_points: int) -> int:
    return len(world.robot.link_names) if controller == "predictive" else n_points


def _from_simulate_dir(run_dir: Path) -> Replay:
    manifest = json.loads((run_dir / "manifest.json").read_text())["config"]
    world = _world_of(run_dir, *(None if manifest.get(k) in (None, "default") else manifest[k] for k in ("robot", "scenario")))
    with np.load(run_dir / "trajectory.npz") as npz:
        q, points = npz["q"][:-1], npz["points_world"]
    ts = float(manifest["params"].get("ts_s", SAMPLE_TIME_S))
    t = np.arange(len(q)) * ts
    dist = np.array([world.distances.min_distance(qk) for qk in q])
    ctrl = manifest["controller"]
    return Replay(world, ctrl, f"{ctrl}, movement {manifest['index']}", t, q, points,
                  _n_current(world, ctrl, points.shape[1]), dist)


def _from_evaluation_dir(run_dir: Path, movement: int | None, controller: str) -> Replay:
    from igtbench.control.registry import entry
    from igtbench.sim.simulator import simulate, source_from_json

    spec = json.loads((run_dir / "evaluation.json").read_text())
    if controller not in spec["params"]:
        raise ConfigError(f"--controller: '{controller}' is not in {run_dir} (has {', '.join(spec['params'])})")
    records = {int(r["index"]): r for r in spec["movements"]}
    index = min(records) if movement is None else movement
    if index not in records:
        raise ConfigError(f"--movement: {index} is not in {run_dir} (indices {min(records)}..{max(records)})")
    world = _world_of(run_dir, spec.get("robot"), spec.get("scenario"))
    ctrl_entry = entry(controller)
    params = ctrl_entry.params_from(spec["params"][controller], f"{run_dir / 'evaluation.json'}: params of {controller}")
    ctrl = ctrl_entry.build(world, params)
    traj = simulate(world, ctrl, source_from_json(records[index]).source(world.robot, params.ts_s))
    what = "trial" if records[index].get("kind") == "operator" else "movement"
    return Replay(world, controller, f"{controller}, {what} {index}", traj.t_s, traj.q[:-1], traj.points_world,
                  ctrl.n_current_points, traj.distance_m[:-1])


def load_replay(run_dir: Path, movement: int | None = None, controller: str = "predictive") -> Replay:
    """A replay of ``run_dir`` (see the module doc for the folders it reads)."""
    if not run_dir.is_dir():
        raise ConfigError(f"{run_dir}: no such folder")
    if (run_dir / "trajectory.npz").is_file() and (run_dir / "manifest.json").is_file():
        if movement is not None:
            raise ConfigError(f"--movement: {run_dir} holds one run (of igtbench simulate); leave --movement out")
        return _from_simulate_dir(run_dir)
    if (run_dir / "evaluation.json").is_file():
        return _from_evaluation_dir(run_dir, movement, controller)
    raise ConfigError(f"{run_dir}: not a run folder (needs trajectory.npz of igtbench simulate, or evaluation.json "
                      "of igtbench evaluate / study)")


def _frames(n: int, max_frames: int) -> np.ndarray:
    return np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))


def html_figure(replay: Replay, max_frames: int = MAX_FRAMES):
    """The plotly figure: one trace per hull and obstacle, the points, and one frame per shown sample."""
    import plotly.graph_objects as go

    from igtbench.report.plots import LINK_COLOURS

    world, robot = replay.world, replay.world.robot
    shown = _frames(len(replay.q), max_frames)

    def dynamic(k: int) -> list:
        traces = []
        for hull, v in zip(robot.hulls, robot.all_hull_world_vertices(replay.q[k]), strict=False):
            traces.append(go.Mesh3d(x=v[:, 0], y=v[:, 1], z=v[:, 2], i=hull.mesh.triangles[:, 0],
                                    j=hull.mesh.triangles[:, 1], k=hull.mesh.triangles[:, 2], name=hull.name,
                                    color=LINK_COLOURS[hull.link_index % len(LINK_COLOURS)], opacity=0.6,
                                    flatshading=True, hoverinfo="name", showlegend=False))
        pts = replay.points_world[k]
        cur, fut = pts[:replay.n_current], pts[replay.n_current:]
        traces.append(go.Scatter3d(x=cur[:, 0], y=cur[:, 1], z=cur[:, 2], mode="markers", name="current closest points",
                                   marker={"size": 3, "color": CURRENT_COLOUR}))
        traces.append(go.Scatter3d(x=fut[:, 0], y=fut[:, 1], z=fut[:, 2], mode="markers",
                                   name="future closest points (Alg. 1)", marker={"size": 4, "color": FUTURE_COLOUR}))
        pair = world.distances.nearest_pair(replay.q[k])
        pr, po = pair.point_a, pair.point_b
        traces.append(go.Scatter3d(x=[pr[0], po[0]], y=[pr[1], po[1]], z=[pr[2], po[2]], mode="lines+markers",
                                   name="true closest pair", line={"color": PAIR_COLOUR, "width": 6},
                                   marker={"size": 2, "color": PAIR_COLOUR}))
        return traces

    def title(k: int) -> str:
        return (f"{robot.name} in '{world.scenario.name}': {replay.title}; t = {replay.t_s[k]:.1f} s, "
                f"true minimum distance {replay.distance_m[k]:.3f} m")

    static = [go.Mesh3d(x=m.vertices[:, 0], y=m.vertices[:, 1], z=m.vertices[:, 2], i=m.triangles[:, 0],
                        j=m.triangles[:, 1], k=m.triangles[:, 2], name=name, color="#9a9a9a", opacity=0.45,
                        flatshading=True, hoverinfo="name", showlegend=False)
              for name, m in zip(world.scenario.obstacle_names, world.scenario.meshes, strict=False)]
    first = dynamic(int(shown[0]))
    n_static = len(static)
    moving = list(range(n_static, n_static + len(first)))
    frames = [go.Frame(data=dynamic(int(k)), traces=moving, name=str(int(k)), layout={"title": {"text": title(int(k))}})
              for k in shown]
    fig = go.Figure(data=static + first, frames=frames)
    play = {"frame": {"duration": 1000 * float(np.median(np.diff(replay.t_s[shown]))) if len(shown) > 1 else 100,
                      "redraw": True}, "fromcurrent": True, "transition": {"duration": 0}}
    fig.update_layout(
        title={"text": title(int(shown[0])), "font": {"size": 13}},
        scene={"xaxis": {"range": [-1.6, 1.6], "title": "x [m]"}, "yaxis": {"range": [-1.6, 1.6], "title": "y [m]"},
               "zaxis": {"range": [-1.2, 2.0], "title": "z [m]"}, "aspectmode": "cube"},
        legend={"x": 0.0, "y": 0.95},
        margin={"l": 0, "r": 0, "t": 40, "b": 0},
        updatemenus=[{"type": "buttons", "direction": "left", "x": 0.05, "y": 0.02, "xanchor": "left",
                      "buttons": [{"label": "play", "method": "animate", "args": [None, play]},
                                  {"label": "pause", "method": "animate",
                                   "args": [[None], {"frame": {"duration": 0, "redraw": False}, "mode": "immediate"}]}]}],
        sliders=[{"x": 0.2, "len": 0.78, "y": 0.02, "currentvalue": {"prefix": "t = ", "suffix": " s"},
                  "steps": [{"label": f"{replay.t_s[k]:.1f}", "method": "animate",
                             "args": [[str(int(k))], {"frame": {"duration": 0, "redraw": True}, "mode": "immediate"}]}
                            for k in shown]}],
    )
    return fig


def write_html(replay: Replay, out: Path, max_frames: int = MAX_FRAMES) -> None:
    """One self-contained page (plotly.js inlined, no network needed)."""
    html = html_figure(replay, max_frames).to_html(include_plotlyjs=True, full_html=True, auto_play=False)
    write_atomic(out, html)


def write_gif(replay: Replay, out: Path, frames: int = 36, fps: int = 6) -> None:
    """A short GIF of the run (matplotlib, the same drawing as ``igtbench robot show``)."""
    from matplotlib.animation import PillowWriter

    from igtbench.report.plots import plt, replay_axes

    fig = plt.figure(figsize=(6, 5.5))
    ax = fig.add_subplot(projection="3d")
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.95)
    tmp = out.with_name(f".{out.stem}.tmp{out.suffix}")
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, str(tmp), dpi=72):
        for k in _frames(len(replay.q), frames):
            ax.cla()
            replay_axes(ax, replay.world, replay.q[int(k)], replay.points_world[int(k)], replay.n_current,
                        f"{replay.title}, t = {replay.t_s[int(k)]:.1f} s, d = {replay.distance_m[int(k)]:.3f} m")
            writer.grab_frame()
    plt.close(fig)
    tmp.replace(out)
