"""``igtbench teleop``: check the inputs, build the mode, serve until Ctrl-C, keep what was done."""

from __future__ import annotations

import asyncio
import errno
import secrets
import socket
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from igtbench.config import ConfigError
from igtbench.control.controllers import ControllerParams
from igtbench.control.registry import check_names, check_plugin_build, load_params, make_controller
from igtbench.experiments.metrics import load_metrics_config
from igtbench.folder import check_out_dir
from igtbench.model.robot import Robot
from igtbench.model.world import load_world
from igtbench.sim.movements import MovementSettings
from igtbench.teleop.console import SolverConsole

LOOPBACK = ("127.0.0.1", "localhost", "::1")
DEFAULT_SPEED_MAX_RAD_S = MovementSettings().speed_max_rad_s  # the movements' speed limit


def speed_bound_rad_s(robot: Robot, q: np.ndarray) -> float:
    """The largest ``--speed-max`` the joints can deliver at pose ``q``: full stick in every
    direction of the cube (each axis at +-speed) needs joint velocities ``J(q)^-1 x_d_dot``
    within the velocity limits; the worst direction of each joint is the sum of its row's
    absolute values. 0 at a singular pose."""
    jac = np.asarray(robot.jacobian(np.asarray(q, float)), float)
    if np.linalg.matrix_rank(jac, tol=1e-9) < 3:
        return 0.0
    need = np.abs(np.linalg.pinv(jac)).sum(axis=1)
    return float(np.min(robot.limits.v_max / need))


MAX_SPEED_RAD_S = 10.0  # MAX_STICK_RAD_S: no robot's bound lifts --speed-max above it


def check_speed(speed_max_rad_s: float, bound_rad_s: float) -> None:
    """``--speed-max`` within what the joints deliver (and at most MAX_SPEED_RAD_S): one range."""
    bound = min(bound_rad_s, MAX_SPEED_RAD_S)
    if not 0.0 < speed_max_rad_s <= bound * (1 + 1e-9):
        raise ConfigError(f"--speed-max: must be in (0, {bound:.4g}] rad/s (what the joint velocity limits "
                          f"deliver in every stick direction at the start pose), got {speed_max_rad_s:g}")


def live_params(params: Any) -> Any:
    """Driving live, an MPC whose QP failed brakes the robot at once (``on_qp_failure: brake``);
    a controller without a QP keeps its parameters."""
    if not isinstance(params, ControllerParams):
        return params
    return ControllerParams.model_validate({**params.model_dump(), "on_qp_failure": "brake"})


def check_network(host: str, port: int) -> None:
    if not 0 <= port <= 65535:
        raise ConfigError(f"--port: must be in 0..65535 (0: any free port), got {port}")
    if not host or any(c.isspace() for c in host):
        raise ConfigError(f"--host: '{host}' is not a host name or address")


def run_teleop(controller: str | None, robot: Path | None, scenario: Path | None, params: Path | None, host: str, port: int,
               out: Path | None, study: Path | None, participant: str | None, baseline_params: Path | None,
               predictive_params: Path | None, speed_max_rad_s: float) -> None:
    """Everything the command does; bad input is a :class:`ConfigError` before the server starts."""
    # qpOASES prints its banner when a controller's solver first runs and a line for every QP it
    # cannot start from the last one, on stdout from C, from the live step and from a finished
    # trial's Fig. 5 replay in a saving thread alike: counted process-wide from here on (the
    # page shows the counts), never printed.
    with SolverConsole() as console:
        _run_teleop(console, controller, robot, scenario, params, host, port, out, study, participant,
                    baseline_params, predictive_params, speed_max_rad_s, console.say)


def _run_teleop(console: SolverConsole, controller: str | None, robot: Path | None, scenario: Path | None,
                params: Path | None, host: str, port: int, out: Path | None, study: Path | None,
                participant: str | None, baseline_params: Path | None, predictive_params: Path | None,
                speed_max_rad_s: float, say: Callable[[str], None]) -> None:
    from igtbench.experiments.margins import check_start_outside_margins, margin_of
    from igtbench.folder import RunFolder
    from igtbench.teleop.drive import FreeDrive
    from igtbench.teleop.server import TeleopServer
    from igtbench.teleop.session import Session

    if study is not None and params is not None:
        raise ConfigError("--params: not used with --study (the study runs both controllers of the paper; give "
                          "--baseline-params and --predictive-params)")
    if study is not None and controller is not None:
        raise ConfigError("--controller: not used with --study (the study runs both controllers of the paper, "
                          "shown as A and B)")
    check_network(host, port)
    mcfg = load_metrics_config()
    held: RunFolder | None = None
    if study is not None:
        from igtbench.sim.operators import load_study_config
        from igtbench.teleop.study import HumanStudy, check_participant_id

        if participant is None or out is None:
            raise ConfigError("--study: needs --participant ID and --out DIR (the study folder)")
        check_participant_id(participant)
        cfg = load_study_config(study)
        models = {"baseline": live_params(load_params(baseline_params, "baseline")),
                  "predictive": live_params(load_params(predictive_params, "predictive"))}
        world = load_world(robot, scenario)
        check_speed(speed_max_rad_s, speed_bound_rad_s(world.robot, world.scenario.start_q))
        check_start_outside_margins(world, {c: margin_of(m) for c, m in models.items()}, "teleop")
        check_out_dir(out, "human-study")
        mode: HumanStudy | FreeDrive = HumanStudy(out, world, cfg, models, mcfg.d_min_m, participant, speed_max_rad_s,
                                                  robot, scenario)
    else:
        if participant is not None:
            raise ConfigError("--participant: only with --study")
        given = [o for o, v in (("--baseline-params", baseline_params), ("--predictive-params", predictive_params)) if v]
        if given:
            raise ConfigError(f"{given[0]}: only with --study; free driving takes --controller and --params")
        controller = controller or "predictive"
        check_names([controller], "--controller")
        prm1 = live_params(load_params(params, controller))
        world = load_world(robot, scenario)
        check_speed(speed_max_rad_s, speed_bound_rad_s(world.robot, world.scenario.start_q))
        check_start_outside_margins(world, {controller: margin_of(prm1)}, "teleop")
        check_plugin_build(controller, world, prm1)  # a plug-in's trial build and step, before serving
        if out is not None:
            from igtbench.teleop.drive import TELEOP

            check_out_dir(out, "teleop")
            held = RunFolder(TELEOP, out).lock()  # one server per folder, and none in a folder another command holds
        try:
            ctrl = make_controller(controller, world, prm1)
        except ValueError as err:
            if held is not None:
                held.close()
            raise ConfigError(f"{params or 'parameters'}: {err}") from None
        mode = FreeDrive(Session(world, ctrl, speed_max_rad_s, guard_m=mcfg.d_min_m), prm1, out, robot, scenario)
    # Beyond loopback the page and the websocket need a token, printed here and carried by the
    # page's address (a page of another site cannot know it).
    token = None if host in LOOPBACK else secrets.token_urlsafe(18)
    server = TeleopServer(world, mode, mcfg.d_min_m, token=token, console=console)

    def ready(h: str, p: int) -> None:
        if token is not None:  # once listening: a refused --host or --port is its one line alone
            print(f"warning: --host {host}: the page is reachable from other machines; whoever has the address "
                  "with its token can drive", file=sys.stderr)
        if token is None:
            shown = f"[{h}]" if ":" in h else h
            say(f"igtbench teleop: open http://{shown}:{p}/ (Ctrl-C to stop)")
        elif h in ("0.0.0.0", "::"):
            say(f"igtbench teleop: open http://127.0.0.1:{p}/?token={token} here, or "
                f"http://<this machine's address>:{p}/?token={token} from another machine (Ctrl-C to stop)")
        else:
            shown = f"[{h}]" if ":" in h else h
            say(f"igtbench teleop: open http://{shown}:{p}/?token={token} (Ctrl-C to stop)")
        sys.stdout.flush()

    try:
        try:
            asyncio.run(server.run(host, port, ready))
        finally:
            server.drain_saving()  # the saves queued before the end are finished first
    except KeyboardInterrupt:
        if study is not None:
            raise  # the study's trial is kept as incomplete: rerunning resumes it (the resume hint)
        mode.abandon("interrupted")
        kept = f"; the drives are in {out}" if out is not None else ""
        say(f"igtbench teleop: stopped{kept}")
        return
    except socket.gaierror:
        raise ConfigError(f"--host: cannot resolve '{host}'") from None
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            raise ConfigError(f"--port: {port} is already in use on {host}; choose another --port") from None
        if exc.errno in (errno.EADDRNOTAVAIL, errno.EACCES, errno.EAFNOSUPPORT):
            raise ConfigError(f"--host/--port: cannot listen on {host}:{port} ({exc.strerror})") from None
        raise
    finally:
        # Ctrl-C, SIGTERM or an error: the open trial (or drive) is kept, marked incomplete.
        mode.abandon("interrupted")
        if held is not None:
            held.close()
