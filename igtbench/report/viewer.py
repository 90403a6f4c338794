"""Replay of a recorded run: a self-contained HTML animation (three.js) and a short GIF (matplotlib).

The HTML page is drawn by the 3-D view of the live page (``igtbench/teleop/static/scene.js``,
three.js vendored in the package, with a depth buffer), both inlined, so it opens offline and
is a fraction of a megabyte beside the run's data; it animates every robot hull over the
obstacles, with the tracked closest points (current ones in black, the predictive controller's
future points carried back to the current pose in orange), the true closest pair of the whole
robot as a thick red segment on top, and the time and true distance in the title; play / pause
buttons and a slider scrub through the samples.

A run is either a folder written by ``igtbench simulate`` (its ``trajectory.npz``), or a folder
written by ``igtbench evaluate`` or ``igtbench study``: their runs keep only metrics, so the
chosen movement is simulated again from the folder's ``evaluation.json`` (deterministic: the
same numbers as the recorded run, computation time aside).
"""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from igtbench.config import ConfigError
from igtbench.defaults import SAMPLE_TIME_S
from igtbench.io import kept_configs, write_atomic
from igtbench.model.world import World, load_world
from igtbench.report.colours import BASE_COLOUR, link_colour, scene_obstacle_colour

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


def _json_object(path: Path, needs: tuple[str, ...]) -> dict:
    """A run's JSON file as an object holding ``needs``; a damaged one is one line naming it."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise ConfigError(f"{path}: damaged (not JSON); rerun the command that wrote the folder") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: damaged (a JSON {type(data).__name__}, not an object)")
    missing = [k for k in needs if k not in data]
    if missing:
        raise ConfigError(f"{path}: damaged (no {', '.join(missing)})")
    return data


def _trajectory_arrays(path: Path, n_joints: int) -> tuple[np.ndarray, np.ndarray]:
    """``q`` ((K, n_joints), finite) and ``points_world`` ((K - 1, M, 3)) of a ``trajectory.npz``;
    a file that is not one (text, truncated, arrays missing or of the wrong shape, NaN poses,
    which no distance query may see) is one line naming it."""
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: np.asarray(npz[k], dtype=float) for k in ("q", "points_world") if k in npz.files}
    except Exception as exc:  # noqa: BLE001 (numpy and zipfile raise many kinds on a damaged file)
        raise ConfigError(f"{path}: damaged (not a readable .npz: {type(exc).__name__}); rerun igtbench simulate") from None
    missing = [k for k in ("q", "points_world") if k not in arrays]
    if missing:
        raise ConfigError(f"{path}: damaged (no array {', '.join(missing)})")
    q, points = arrays["q"], arrays["points_world"]
    if q.ndim != 2 or q.shape[1] != n_joints or len(q) < 2:
        raise ConfigError(f"{path}: damaged (q has shape {q.shape}, expected (K >= 2, {n_joints}))")
    if points.ndim != 3 or points.shape[0] != len(q) - 1 or points.shape[2] != 3:
        raise ConfigError(f"{path}: damaged (points_world has shape {points.shape}, expected ({len(q) - 1}, M, 3))")
    if not np.isfinite(q).all():
        raise ConfigError(f"{path}: damaged (q holds NaN or infinite values)")
    return q[:-1], points


def _from_simulate_dir(run_dir: Path) -> Replay:
    path = run_dir / "manifest.json"
    manifest = _json_object(path, ("config",))["config"]
    if not isinstance(manifest, dict) or not isinstance(manifest.get("controller"), str) \
            or not isinstance(manifest.get("params"), dict):
        raise ConfigError(f"{path}: damaged (config needs a controller and its params)")
    world = _world_of(run_dir, *(None if manifest.get(k) in (None, "default") else manifest[k] for k in ("robot", "scenario")))
    q, points = _trajectory_arrays(run_dir / "trajectory.npz", world.robot.n_joints)
    with np.load(run_dir / "trajectory.npz") as npz:
        # A run that did not record which of its points are current (an older folder): all drawn as current.
        recorded = int(npz["n_current_points"]) if "n_current_points" in npz.files else None
        selection = str(npz["point_selection"]) if "point_selection" in npz.files else ""
    ts = manifest["params"].get("ts_s", SAMPLE_TIME_S)
    if not isinstance(ts, (int, float)) or not 0.0 < ts < 10.0:
        raise ConfigError(f"{path}: damaged (params.ts_s is {ts!r})")
    ts = float(ts)
    t = np.arange(len(q)) * ts
    dist = np.array([world.distances.min_distance(qk) for qk in q])
    ctrl = manifest["controller"]
    n_current = recorded if recorded is not None else points.shape[1]
    title = _run_title(run_dir, manifest) + (f" ({selection} points)" if selection else "")
    return Replay(world, ctrl, title, t, q, points, n_current, dist)


def _run_title(run_dir: Path, manifest: dict) -> str:
    """What the run was: a trial of the study with people, a live drive, or a movement."""
    ctrl = manifest["controller"]
    if "participant_id" in manifest:  # igtbench teleop --study
        status = manifest.get("status", "finished")
        return (f"{ctrl} ({manifest.get('label', '?')}), study with people: participant {manifest['participant_id']}, "
                f"trial {manifest.get('trial', manifest['index'])}" + ("" if status == "finished" else f" ({status})"))
    if (run_dir / "stick.csv").is_file():  # igtbench teleop --out
        return f"{ctrl}, live drive {manifest['index']}"
    return f"{ctrl}, movement {manifest['index']}"


def _from_evaluation_dir(run_dir: Path, movement: int | None, controller: str) -> Replay:
    from igtbench.control.registry import entry
    from igtbench.sim.simulator import simulate, source_from_json

    path = run_dir / "evaluation.json"
    spec = _json_object(path, ("params", "movements"))
    if not isinstance(spec["params"], dict) or not isinstance(spec["movements"], list) or not spec["movements"] \
            or not all(isinstance(r, dict) and isinstance(r.get("index"), int) for r in spec["movements"]):
        raise ConfigError(f"{path}: damaged (params must be an object, movements a list of movements with an index)")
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
    try:
        source = source_from_json(records[index]).source(world.robot, params.ts_s)
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f"{path}: damaged (movement {index}: {type(exc).__name__}: {exc})") from None
    traj = simulate(world, ctrl, source)
    what = "trial" if records[index].get("kind") == "operator" else "movement"
    points = f" ({traj.point_selection} points)" if traj.point_selection else ""
    return Replay(world, controller, f"{controller}, {what} {index}{points}", traj.t_s, traj.q[:-1], traj.points_world,
                  traj.n_current_points, traj.distance_m[:-1])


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


def static_scene(world: World) -> dict:
    """The scene a 3-D page draws once (the replay and the live page): the robot's hulls in link
    coordinates with a colour per link, the obstacles and the static base in world coordinates
    with a colour each (by index, not by name), and the task link."""
    robot, scen = world.robot, world.scenario
    fixed = [(n, m, scene_obstacle_colour(scen.colours, i))
             for i, (n, m) in enumerate(zip(scen.obstacle_names, scen.meshes, strict=True))]
    fixed += [(f"static base {h.name}", h.mesh, BASE_COLOUR) for h in robot.base_hulls]
    return {
        "hulls": [{"link": h.link_index, "name": h.name, "vertices": h.mesh.vertices.round(5).tolist(),
                   "faces": h.mesh.triangles.tolist(), "colour": link_colour(h.link_index)} for h in robot.hulls],
        "obstacles": [{"name": n, "vertices": m.vertices.round(5).tolist(), "faces": m.triangles.tolist(), "colour": c}
                      for n, m, c in fixed],
        "ee_link": robot.task_link,
    }


def replay_data(replay: Replay, max_frames: int = MAX_FRAMES) -> dict:
    """What the page draws: the static scene (hulls in link coordinates, obstacles) and, per shown
    sample, the link poses (3 x 4, row-major), the tracked points, the true closest pair, t and d."""
    world, robot = replay.world, replay.world.robot
    shown = _frames(len(replay.q), max_frames)
    frames = []
    for k in (int(k) for k in shown):
        pair = world.distances.nearest_pair(replay.q[k])
        frames.append({"k": k, "t": round(float(replay.t_s[k]), 6), "d": float(replay.distance_m[k]),
                       "poses": [p[:3, :].ravel().round(6).tolist() for p in robot.link_poses(replay.q[k])],
                       "points": replay.points_world[k].round(5).tolist(), "n_current": replay.n_current,
                       "pair": [pair.point_a.round(5).tolist(), pair.point_b.round(5).tolist()]})
    return {
        "title": f"{robot.name} in '{world.scenario.name}': {replay.title}",
        **static_scene(world),
        "frame_ms": 1000 * float(np.median(np.diff(replay.t_s[shown]))) if len(shown) > 1 else 100.0,
        "frames": frames,
    }


def _static_code(name: str) -> str:
    return base64.b64encode(resources.files("igtbench.teleop").joinpath("static", name).read_bytes()).decode("ascii")


PAGE = """<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>igtbench replay: __TITLE__</title>
<style>
  body { margin: 0; font: 13px/1.4 system-ui, sans-serif; color: #222; background: #f2f4f7; }
  #wrap { position: fixed; inset: 0; display: flex; flex-direction: column; }
  #title { padding: 8px 12px; background: #fff; border-bottom: 1px solid #d8dbe0; }
  #scene { flex: 1; width: 100%; min-height: 0; display: block; cursor: grab; }
  #controls { display: flex; gap: 8px; align-items: center; padding: 8px 12px; background: #fff; border-top: 1px solid #d8dbe0; }
  #slider { flex: 1; }
  .legend span { display: inline-block; width: 10px; height: 10px; border-radius: 50%; margin: 0 3px 0 10px;
                 vertical-align: middle; }
</style>
</head>
<body>
<div id="wrap">
  <div id="title">loading ...</div>
  <canvas id="scene" aria-label="3-D replay of the run"></canvas>
  <div id="controls">
    <button id="play" type="button">play</button>
    <button id="pause" type="button">pause</button>
    <input id="slider" type="range" min="0" max="0" value="0" aria-label="sample">
    <span class="legend"><span style="background:#111"></span>current closest points
      <span style="background:#ff8c00"></span>future (Alg. 1)<span style="background:#d62728"></span>true closest pair</span>
  </div>
</div>
<script type="application/json" id="replay-data">__DATA__</script>
<script type="application/json" id="replay-code">__CODE__</script>
<script type="module">
// The vendored three.js and the 3-D view of the live page, inlined (base64): no address is fetched.
const code = JSON.parse(document.getElementById("replay-code").textContent);
const load = (b64) => import(URL.createObjectURL(new Blob([Uint8Array.from(atob(b64), (c) => c.charCodeAt(0))],
                                                          { type: "text/javascript" })));
const THREE = await load(code.three);
const { createView } = await load(code.scene);
const data = JSON.parse(document.getElementById("replay-data").textContent);
const view = createView(THREE, document.getElementById("scene"), data);
window.igtView = view;
window.igtReplay = data;
const slider = document.getElementById("slider"), title = document.getElementById("title");
slider.max = String(data.frames.length - 1);
function show(i) {
  const f = data.frames[i];
  view.update(f);
  view.render();
  slider.value = String(i);
  title.textContent = `${data.title}; t = ${f.t.toFixed(1)} s, true minimum distance ${f.d.toFixed(3)} m`;
}
view.update(data.frames[0]);
view.frame();
show(0);
let timer = null;
const stop = () => { if (timer) clearInterval(timer); timer = null; };
document.getElementById("play").onclick = () => {
  stop();
  if (Number(slider.value) >= data.frames.length - 1) show(0);
  timer = setInterval(() => { const i = Number(slider.value) + 1; if (i >= data.frames.length) stop(); else show(i); },
                      data.frame_ms);
};
document.getElementById("pause").onclick = stop;
slider.oninput = () => { stop(); show(Number(slider.value)); };
window.igtShow = show;
</script>
</body>
</html>
"""


def replay_html(replay: Replay, max_frames: int = MAX_FRAMES) -> str:
    """One self-contained page: the data, three.js and the view inlined, no network needed."""
    data = replay_data(replay, max_frames)
    safe = lambda obj: json.dumps(obj, separators=(",", ":")).replace("</", "<\\/")  # noqa: E731
    code = {"three": _static_code("three.module.min.js"), "scene": _static_code("scene.js")}
    title = data["title"].replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return PAGE.replace("__TITLE__", title).replace("__CODE__", safe(code)).replace("__DATA__", safe(data))


def write_html(replay: Replay, out: Path, max_frames: int = MAX_FRAMES) -> None:
    """One self-contained page (three.js and the 3-D view inlined, no network needed)."""
    write_atomic(out, replay_html(replay, max_frames))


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
