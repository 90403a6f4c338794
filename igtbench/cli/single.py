"""Commands on one robot, one movement set or one run: robot show/check, movements, simulate,
view, bench."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer
from rich.table import Table

from igtbench.cli import options as opt
from igtbench.cli.common import (
    app,
    check_plugin_builds,
    check_segments,
    console,
    load_plugin_files,
    options_of,
    parse_q,
    robot_app,
)
from igtbench.config import ConfigError, validated

# --------------------------------------------------------------------------- robot


def _floats(text: str | None, option: str) -> list[float] | None:
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError(f"{option}: expected comma-separated numbers, got '{text}'") from None
    if not all(np.isfinite(values)):
        raise ConfigError(f"{option}: values must be finite")
    return values


def _freeze(items: list[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        vals = _floats(value, "--freeze") if sep else None
        if not name or vals is None or len(vals) != 1:
            raise ConfigError(f"--freeze: expected JOINT=VALUE, got '{item}'")
        out[name] = vals[0]
    return out


@robot_app.command("import")
def robot_import(
    urdf: Path = typer.Argument(..., help="The robot's URDF file."),
    out: Path = typer.Option(..., "--out", help="Robot YAML file to write."),
    package_dir: list[Path] = typer.Option([], "--package-dir", help="Folder of package:// meshes (repeatable)."),
    geometry: str = typer.Option("collision", "--geometry", help="collision (what planners use) or visual."),
    decompose: str = typer.Option("none", "--decompose", help="none (a hull per element) or coacd (the decompose extra)."),
    threshold: float = typer.Option(0.05, "--threshold", help="coacd's concavity threshold."),
    max_hulls: int = typer.Option(16, "--max-hulls", help="At most this many hulls per link."),
    max_vertices: int = typer.Option(256, "--max-vertices", help="A hull with more vertices is replaced by its 26-DOP cover."),
    limits: Path | None = typer.Option(None, "--limits", help="YAML {joint: {acceleration: A, jerk: J}} (URDF has neither)."),
    home: str | None = typer.Option(None, "--home", help="Home pose Q1,..,Qn (default: the limits' midpoints)."),
    freeze: list[str] = typer.Option([], "--freeze", help="Hold a joint fixed: JOINT=VALUE (repeatable)."),
    srdf: Path | None = typer.Option(None, "--srdf", help="SRDF whose disable_collisions pairs are never checked."),
    task: str = typer.Option("linear_velocity", "--task", help="angular_velocity, linear_velocity or twist."),
    tool_link: str | None = typer.Option(None, "--tool-link", help="URDF link whose origin is the tool point."),
    tool_point: str = typer.Option("0,0,0", "--tool-point", help="Tool point X,Y,Z in the tool link's frame [m]."),
    posture_weight: float = typer.Option(0.0, "--posture-weight", help="Cost on q - home per step (redundant arms)."),
    tracking_weight: float = typer.Option(1.0, "--tracking-weight", help=(
        "Multiplies the controllers' Q: the task's units against the C-arm's rad/s (docs/robots.md).")),
    self_collision: str = typer.Option("constrain", "--self-collision", help=(
        "constrain: self pairs counted as collisions and kept apart by the MPC; check: counted only; off.")),
    note: list[str] = typer.Option([], "--note", help="A comment line for the file's header (repeatable): licence, origin."),
) -> None:
    """Write a robot file from a URDF: the chain, its hulls, its limits (docs/robots.md)."""
    import time

    from igtbench.config import dump_yaml
    from igtbench.io import check_out_file, write_atomic
    from igtbench.limits import MAX_CONFIG_BYTES
    from igtbench.model.robot import Robot
    from igtbench.model.urdf import ImportOptions, import_urdf

    check_out_file(out, (".yaml", ".yml"))
    for name, value, allowed in (("--geometry", geometry, ("collision", "visual")),
                                 ("--decompose", decompose, ("none", "coacd")),
                                 ("--task", task, ("angular_velocity", "linear_velocity", "twist")),
                                 ("--self-collision", self_collision, ("constrain", "check", "off"))):
        if value not in allowed:
            raise ConfigError(f"{name}: expected one of {', '.join(allowed)}, got '{value}'")
    for name, number, lo, hi in (("--threshold", threshold, 0.0, 1.0), ("--max-hulls", max_hulls, 1, 64),
                                 ("--max-vertices", max_vertices, 8, 10_000), ("--posture-weight", posture_weight, 0.0, 1e6),
                                 ("--tracking-weight", tracking_weight, 0.0, 1e6)):
        if not lo <= number <= hi or (name in ("--threshold", "--tracking-weight") and number == 0.0):
            raise ConfigError(f"{name}: {number:g} is outside [{lo:g}, {hi:g}]")
    point = _floats(tool_point, "--tool-point")
    if point is None or len(point) != 3:
        raise ConfigError(f"--tool-point: expected X,Y,Z, got '{tool_point}'")
    opts = ImportOptions(
        package_dirs=package_dir, geometry=geometry, decompose=decompose, coacd_threshold=threshold,
        max_hulls_per_link=max_hulls, max_vertices=max_vertices, limits_file=limits, home=_floats(home, "--home"),
        freeze=_freeze(freeze), srdf=srdf, task=task, tool_link=tool_link, tool_point=point,
        posture_weight=posture_weight, tracking_weight=tracking_weight, self_collision=self_collision)
    started = time.time()
    with console.status(f"importing {urdf.name} ..."):
        result = import_urdf(urdf, opts)
        robot = Robot(result.spec)
    if any("\n" in line or "\r" in line for line in note):
        raise ConfigError("--note: one line each (no line breaks)")
    header = [f"Imported from {urdf.name} by igtbench robot import (provenance below).", *note]
    text = "".join(f"# {line}\n" for line in header) + dump_yaml(result.data, flow_leaves=True)
    if len(text.encode("utf-8")) > MAX_CONFIG_BYTES:
        raise ConfigError(f"--out: the robot file would be {len(text.encode('utf-8'))} bytes, more than MAX_CONFIG_BYTES = "
                          f"{MAX_CONFIG_BYTES}; lower --max-vertices or --max-hulls")
    write_atomic(out, text)
    for w in result.warnings:
        console.print(f"[yellow]warning:[/yellow] {w}")
    hulls = ", ".join(f"{k} {v}" for k, v in result.hulls_per_link.items())
    console.print(f"wrote {out}: {robot.n_joints} joints, {len(robot.link_names)} moving links"
                  f" + static base {robot.base_link_names or 'none'}; hulls per link: {hulls}; "
                  f"task {result.spec.task.kind} of '{result.spec.task_link}' in {time.time() - started:.1f} s")


@robot_app.command("show")
def robot_show(
    out: Path = typer.Option(..., "--out", help="PNG file to write."),
    robot: Path | None = opt.Robot,
    scenario: Path | None = opt.Scenario,
    q: str | None = typer.Option(None, "--q", help="Configuration Q1,Q2,Q3 in rad (default: start pose)."),
) -> None:
    """Draw the hulls coloured by link, the obstacles, and each link's closest points."""
    from igtbench.io import check_out_file
    from igtbench.model.world import load_world
    from igtbench.report.plots import robot_figure, save

    check_out_file(out, (".png", ".pdf", ".svg"))
    world = load_world(robot, scenario)
    qv = parse_q(q, world.robot.n_joints, world.scenario.start_q)
    if not world.robot.within_limits(qv):
        raise ConfigError(f"--q: {qv.tolist()} is outside the joint limits")
    save(robot_figure(world, qv), out)
    console.print(f"wrote {out} (minimum distance {world.distances.min_distance(qv):.4f} m)")


@robot_app.command("check")
def robot_check(robot: Path | None = opt.Robot, scenario: Path | None = opt.Scenario) -> None:
    """Print links, hulls, vertices, limits and the minimum distance at the start pose."""
    from igtbench.model.world import load_world

    world = load_world(robot, scenario)
    r, s = world.robot, world.scenario
    q0 = s.start_q
    hd = world.distances.hull_distances(q0)
    lim = Table(title=f"robot '{r.name}': joints")
    for col in ("joint", "type", "axis", "q range (rad or m)", "v max (/s)", "a max (/s^2)", "j max (/s^3)"):
        lim.add_column(col)
    for j, name in enumerate(r.joint_names):
        lim.add_row(
            name, "prismatic" if r.prismatic[j] else "revolute", str(np.round(r.axes[j], 3).tolist()),
            f"[{r.limits.q_min[j]:.3g}, {r.limits.q_max[j]:.3g}]",
            f"{r.limits.v_max[j]:.3g}", f"{r.limits.a_max[j]:.3g}", f"{r.limits.j_max[j]:.3g}",
        )
    console.print(lim)
    hulls = Table(title=f"hulls at the start pose {q0.tolist()} (scenario '{s.name}')")
    for col in ("link", "hull", "vertices", "distance [m]", "nearest obstacle"):
        hulls.add_column(col)
    for h, hull in enumerate(r.hulls):
        hulls.add_row(
            r.link_names[hull.link_index], hull.name.split("/", 1)[1], str(len(hull.mesh.vertices)),
            f"{hd.distance_m[h]:.4f}", s.obstacle_names[hd.obstacle_index[h]],
        )
    console.print(hulls)
    obs = Table(title="obstacles")
    obs.add_column("obstacle")
    obs.add_column("vertices")
    for name, mesh in zip(s.obstacle_names, s.meshes, strict=False):
        obs.add_row(name, str(len(mesh.vertices)))
    console.print(obs)
    i = int(np.argmin(hd.distance_m))
    sid = r.spec.source_image_distance
    if sid is not None:
        console.print(f"source-image distance: {sid.value_m:.3f} m (range {sid.range_m[0]:.3f}-{sid.range_m[1]:.3f} m; "
                      f"'{sid.link}' hulls moved {sid.value_m - sid.nominal_m:+.3f} m from their nominal {sid.nominal_m:.3f} m)",
                      markup=False)
    held = [(j.name, j.type, j.held) for j in r.spec.joints if j.held is not None]
    if held:
        console.print("held joints (no input): " + ", ".join(
            f"{name} at {value:g} {'m' if kind == 'prismatic' else 'rad'}" for name, kind, value in held), markup=False)
    task = r.task
    base = f"; static base {', '.join(r.base_link_names)} ({len(r.base_hulls)} hulls)" if r.base_link_names else ""
    console.print(
        f"end effector: {r.link_names[r.ee_link]}; {len(r.link_names)} links, {len(r.hulls)} hulls{base}, "
        f"{len(s.meshes)} obstacles\ntask: {task.kind} of '{r.link_names[r.task_link]}' ({r.task_dim} axes"
        + (f", tool point {np.round(r.task_point, 4).tolist()}" if task.kind != "angular_velocity" else "")
        + (f", posture weight {task.posture_weight:g}" if task.posture_weight else "")
        + (f", tracking weight {task.tracking_weight:g}" if task.tracking_weight != 1.0 else "") + ")"
        f"\nminimum distance at the start pose: {hd.distance_m[i]:.4f} m "
        f"({r.hulls[i].name} to {s.obstacle_names[hd.obstacle_index[i]]})", markup=False,
    )
    if world.self_collision is not None:
        sc = world.self_collision
        d = sc.pair_distances(q0).distance_m
        k = int(np.argmin(d))
        mode = "constrained by the MPC" if r.spec.self_collision and r.spec.self_collision.constrain else "counted only"
        console.print(f"self-collision: {len(sc.pairs)} link pairs ({mode}); nearest at the start pose "
                      f"{sc.pair_names[k][0]} - {sc.pair_names[k][1]}, {d[k]:.4f} m", markup=False)


# --------------------------------------------------------------------------- movements


@app.command("movements")
def movements_cmd(
    out: Path = typer.Option(..., "--out", help="YAML file to write."),
    count: int = typer.Option(60, "--count", help="Number of movements."),
    seed: int = typer.Option(2, "--seed", help="Seed of the set (SeedSequence(seed).spawn(count))."),
    speed_max: float = typer.Option(0.25, "--speed-max", help="Components uniform in [-v, v] rad/s."),
    segment_s: float = typer.Option(2.5, "--segment-s", help="Duration of one step input [s]."),
    segments: int = typer.Option(4, "--segments", help="Step inputs per movement."),
    robot: Path | None = opt.Robot,
    scenario: Path | None = opt.Scenario,
) -> None:
    """Generate random step-input movements and report their challenge rate."""
    from igtbench.experiments.stats import rate_text
    from igtbench.io import check_out_file
    from igtbench.model.world import load_world
    from igtbench.sim.movements import (
        MovementSettings,
        challenge_rate,
        generate_movements,
        save_movements,
        settings_for,
    )

    check_out_file(out, (".yaml", ".yml"))
    given = {"segments": segments, "segment_duration_s": segment_s, "speed_max_rad_s": speed_max}
    settings = validated(MovementSettings, given, "movement settings", options_of(given))
    world = load_world(robot, scenario)
    mset = generate_movements(count, seed, settings_for(world, settings))
    save_movements(mset, out)  # written before the (slower) challenge rate, which only reads it
    with console.status("following every movement with ideal tracking, no avoidance ..."):
        rate, runs = challenge_rate(world, mset)
    d = np.array([r.min_distance_m for r in runs])
    console.print(
        f"wrote {count} movements to {out}\nchallenge rate (ideal tracking without avoidance hits an obstacle): "
        f"{100 * rate:.0f} % ({rate_text(sum(r.collided for r in runs), count)}, exact 95 % interval); "
        f"samples within 2.5 cm of an obstacle "
        f"(or in it): {100 * np.mean([r.near_share for r in runs]):.0f} %\nclosest approach: "
        f"min {d.min():.3f} m, median {np.median(d):.3f} m, max {d.max():.3f} m"
    )


# --------------------------------------------------------------------------- scenes


@app.command("scenes")
def scenes_cmd(
    family: Path = typer.Option(..., "--family", help="Family file (experiments/families/paper.yaml, clinical.yaml)."),
    out: Path = typer.Option(..., "--out", help="Folder to write the scenario files into."),
    count: int = typer.Option(10, "--count", help="Number of scenes."),
    seed: int = typer.Option(0, "--seed", help="Seed (scene i: SeedSequence(seed).spawn(count)[i])."),
    force: bool = typer.Option(False, "--force", help="Write into a folder that already holds files."),
) -> None:
    """Draw scenes from a family around its base scene, each starting outside every margin."""
    from igtbench.model.families import write_family

    if not 1 <= count <= 10_000:
        raise ConfigError(f"--count: must be in [1, 10000], got {count}")
    if not 0 <= seed <= 2**32 - 1:
        raise ConfigError(f"--seed: must be in [0, 2^32 - 1], got {seed}")
    if not family.is_file():
        raise ConfigError(f"--family: {family}: file not found")
    if out.exists() and (not out.is_dir() or (any(out.iterdir()) and not force)):
        raise ConfigError(f"--out: {out} is not an empty folder (--force writes into it)")
    scenes = write_family(out, family, count, seed)
    d = np.array([s.start_clearance_m for s in scenes])
    console.print(f"wrote {count} scenes to {out}/ (scenes.csv, family.yaml, manifest.json); start clearance "
                  f"min {d.min():.3f} m, median {np.median(d):.3f} m; redrawn {sum(s.tries - 1 for s in scenes)} times",
                  markup=False, soft_wrap=True)


# --------------------------------------------------------------------------- simulate


@app.command("simulate")
def simulate_cmd(
    controller: str = opt.Controller,
    movements: Path = typer.Option(..., "--movements", help="Movement set YAML (igtbench movements)."),
    index: int = typer.Option(0, "--index", help="Movement index in the set."),
    out: Path = opt.Out,
    params: Path | None = opt.ParamsFile,
    n: int | None = typer.Option(None, "--N", help="Horizon N (overrides --params)."),
    s: float | None = typer.Option(None, "--S", help="Slack weight S (overrides --params)."),
    eps_ub: float | None = typer.Option(None, "--eps-ub", help="Slack bound eps_ub [m] (overrides --params)."),
    solver: str | None = typer.Option(None, "--solver", help="qpoases (default), osqp, daqp, qrqp, ipopt."),
    robot: Path | None = opt.Robot,
    scenario: Path | None = opt.Scenario,
    force: bool = opt.Force,
    plugins: list[Path] = opt.Plugins,
    allow_start_inside_margin: bool = typer.Option(
        False, "--allow-start-inside-margin",
        help="Run even if the start pose is closer to an obstacle than the controller's margin d_lb."),
) -> None:
    """Run one controller on one movement; write trajectory.csv, summary.json and plots."""
    from igtbench.control.registry import check_names, load_params, make_controller
    from igtbench.experiments.margins import check_start_outside_margins, margin_of
    from igtbench.folder import check_out_dir
    from igtbench.io import keep_configs, manifest, write_json
    from igtbench.model.specs import DEFAULT_ROBOT, DEFAULT_SCENARIO
    from igtbench.model.world import load_world
    from igtbench.report.runs import write_run
    from igtbench.sim.movements import check_axes, load_movements
    from igtbench.sim.simulator import simulate

    load_plugin_files(plugins)
    check_names([controller], "--controller")
    prm = load_params(params, controller, N=n, S=s, eps_ub=eps_ub, solver=solver)
    mset = load_movements(movements)
    by_index = {m.index: m for m in mset.movements}
    if index not in by_index:
        raise ConfigError(f"--index: {index} is not in {movements} (indices {min(by_index)}..{max(by_index)})")
    world = load_world(robot, scenario)
    check_axes(world, mset.settings.axes)
    check_plugin_builds(world, {controller: prm})
    if not allow_start_inside_margin:
        check_start_outside_margins(world, {controller: margin_of(prm)}, "simulate")
    check_segments(mset, {controller: prm.ts_s}, str(movements))
    check_out_dir(out, "simulate", force, must_be_empty=True)
    try:
        ctrl = make_controller(controller, world, prm)
    except ValueError as err:
        raise ConfigError(f"{params or 'parameters'}: {err}") from None
    from igtbench.control.qp import quiet_stdout
    from igtbench.experiments.task import failures_named

    with console.status(f"simulating {controller} on movement {index} ..."), quiet_stdout(), \
            failures_named(controller, f"movement {index}"):
        traj = simulate(world, ctrl, by_index[index])
    summ = write_run(traj, out, prm, {"params": prm.model_dump()})
    digests = keep_configs(out, robot or DEFAULT_ROBOT, scenario or DEFAULT_SCENARIO)
    write_json(out / "manifest.json", manifest(
        {"controller": controller, "params": prm.model_dump(), "movements_file": str(movements), "index": index,
         "robot": str(robot or "default"), "scenario": str(scenario or "default"), **digests},
        seed=mset.seed,
    ))
    console.print(
        f"{controller} on movement {index}: collided={summ['collided']}, min distance {summ['min_distance_m']:.4f} m, "
        f"QP failures {summ['qp_failures']}, {summ['steps']} steps, mean step {summ['mean_step_ms']:.2f} ms -> {out}"
    )


@app.command("view")
def view_cmd(
    run_dir: Path = typer.Argument(..., help="Folder of igtbench simulate, evaluate or study."),
    out: Path = typer.Option(..., "--out", help="HTML file to write (self-contained, opens offline)."),
    movement: int | None = typer.Option(None, "--movement", "--trial", help=(
        "Movement (or trial index) of an evaluate/study folder, or drive of a teleop folder (default: the first; a teleop"
        " folder's last).")),
    controller: str = typer.Option("predictive", "--controller", help="Controller of an evaluate/study folder."),
    gif: bool = typer.Option(False, "--gif", help="Also write a short GIF next to the HTML file (same name, .gif)."),
    max_frames: int = typer.Option(200, "--max-frames", help="Samples shown in the HTML animation at most."),
    plugins: list[Path] = opt.Plugins,
) -> None:
    """Replay a run in 3-D: hulls, table, current and predicted closest points, distance; play / pause / scrub."""
    load_plugin_files(plugins)
    from igtbench.report.viewer import load_replay, write_gif, write_html

    if max_frames < 2:
        raise ConfigError(f"--max-frames: must be at least 2, got {max_frames}")
    from igtbench.io import check_out_file

    check_out_file(out, (".html", ".htm"))
    from igtbench.teleop.record import recorded_run

    live = recorded_run(run_dir, movement, controller) if run_dir.is_dir() else None
    with console.status("loading the run ..."):
        replay = load_replay(live, None, controller) if live is not None else load_replay(run_dir, movement, controller)
    with console.status(f"writing {out} ..."):
        write_html(replay, out, max_frames)
    console.print(f"wrote {out} ({len(replay.q)} samples, {len(replay.world.robot.hulls)} hulls)", markup=False)
    if gif:
        path = out.with_suffix(".gif")
        with console.status(f"writing {path} ..."):
            write_gif(replay, path)
        console.print(f"wrote {path}", markup=False)


@app.command("bench")
def bench_cmd(
    out: Path = typer.Option(Path("results/bench"), "--out", help="Output folder (bench.json, bench.md)."),
    quick: bool = typer.Option(False, "--quick", help="Fewer movements and steps."),
    compiled: str = typer.Option("tcc", "--compiled", help=(
        "The compiled column's build of the linearisation (IGTBENCH_JIT), timed beside the interpreted one: tcc "
        "(the default's first build, a fraction of a second), gcc (the optimised one; a first run compiles every "
        "size, minutes at N = 32) or off.")),
    scene: str = typer.Option("paper", "--scene", help=(
        "paper: the scene and movements of experiments/paper.yaml; table: the table-only scene with the default "
        "movements (the scene of earlier versions' benchmarks); panda: the Franka Panda's scene and movements "
        "(experiments/panda.yaml). --robot and --scenario replace it.")),
    robot: Path | None = opt.Robot,
    scenario: Path | None = opt.Scenario,
    speed_max: float | None = typer.Option(None, "--speed-max", help="With --robot/--scenario: the movements' speed "
                                           "per task axis (default: the movements' default)."),
) -> None:
    """Time the control step: breakdown, IPOPT NLP reference, bare floor, scaling."""
    from igtbench.experiments.bench import BenchScene, bench_markdown, run_bench, write_bench
    from igtbench.experiments.bench_scenes import bench_scene
    from igtbench.folder import check_out_dir

    check_out_dir(out, "bench")
    if robot is not None or scenario is not None:
        from igtbench.model.world import load_world
        from igtbench.sim.movements import MovementSettings, settings_for

        world = load_world(robot, scenario)
        given = {} if speed_max is None else {"speed_max_rad_s": speed_max}
        settings = settings_for(world, validated(MovementSettings, given, "movement settings", options_of(given)))
        where = BenchScene(world.scenario.name, f"robot '{world.robot.name}' in scene '{world.scenario.name}', "
                           f"default movements at +-{settings.speed_max_rad_s:g} per task axis", robot, scenario, settings)
    else:
        if speed_max is not None:
            raise ConfigError("--speed-max: only with --robot or --scenario (a named scene has its own movements)")
        where = bench_scene(scene)
    if compiled not in ("tcc", "gcc", "off"):
        raise ConfigError(f"--compiled: must be tcc, gcc or off, got '{compiled}'")
    res = run_bench(where, quick, say=lambda m: console.print(m, markup=False), with_compiled=compiled)  # type: ignore[arg-type]
    write_bench(res, out)
    print(bench_markdown(res))
    console.print(f"wrote {out}/bench.json and bench.md", markup=False)
