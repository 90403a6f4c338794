"""The live command: drive the C-arm in the browser, or run the user study with a person."""

from __future__ import annotations

from pathlib import Path

import typer

from igtbench.cli import options as opt
from igtbench.cli.common import (
    app,
    load_plugin_files,
)


@app.command("teleop")
def teleop_cmd(
    controller: str | None = typer.Option(None, "--controller", help=(
        "baseline, predictive (default) or a plug-in's (free driving; the study runs both of the paper).")),
    robot: Path | None = opt.Robot,
    scenario: Path | None = opt.Scenario,
    params: Path | None = opt.ParamsFile,
    port: int = typer.Option(8000, "--port", help="TCP port (0: any free one)."),
    host: str = typer.Option("127.0.0.1", "--host", help="Address to listen on (default: this machine only)."),
    out: Path | None = typer.Option(None, "--out", help="Folder to record drives in (study: the study folder)."),
    study: Path | None = typer.Option(None, "--study", help="Study config (e.g. configs/study.yaml): run the user study."),
    participant: str | None = typer.Option(None, "--participant", help="Participant ID (study mode)."),
    baseline_params: Path | None = opt.BaselineParams,
    predictive_params: Path | None = opt.PredictiveParams,
    speed_max: float = typer.Option(0.25, "--speed-max", help="Full stick = this detector angular velocity per axis [rad/s]."),
    plugins: list[Path] = opt.Plugins,
) -> None:
    """Drive the C-arm yourself in the browser with the real controller (live, at Ts); or run the user study with a person."""
    from igtbench.teleop.app import run_teleop

    load_plugin_files(plugins)
    run_teleop(controller, robot, scenario, params, host, port, out, study, participant, baseline_params,
               predictive_params, speed_max)
