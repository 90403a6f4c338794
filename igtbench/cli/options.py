"""The command-line options that several commands share, each defined once: its flag, its
default and its help.

A command takes one as its parameter's default (``jobs: int = Jobs``), Typer's declaration of an
option; an option whose default or meaning differs between commands (``--count``, ``--seed``,
``--scenes``) stays with its command. :func:`config_option` gives the ``--config`` of a stage
that reads its own config file.
"""

from __future__ import annotations

from typing import Any

import typer

# --------------------------------------------------------------------------- where a run writes

Out = typer.Option(..., "--out", help="Output folder.")
Force = typer.Option(False, "--force", help="Overwrite a finished run in --out (start it afresh).")
Quick = typer.Option(False, "--quick", help="The config's small 'quick' sizes (a smoke run).")

# --------------------------------------------------------------------------- the scene

Robot = typer.Option(None, "--robot", help="Robot YAML (default configs/robot/carm.yaml).")
Scenario = typer.Option(None, "--scenario", help=(
    "Scenario YAML (default configs/scenario/clinical.yaml; configs/scenario/table.yaml with configs/robot/carm_sid_max.yaml"
    " is the table-only scene)."))
Family = typer.Option(None, "--family", help="A scene family YAML (experiments/families/): run on --scenes scenes "
                      "drawn from it with --scene-seed (igtbench scenes draws the same ones).")
MovementsFile = typer.Option(None, "--movements", help="Movement set YAML (else --count/--seed).")

# --------------------------------------------------------------------------- the controllers

Controller = typer.Option(..., "--controller", help="The controller: baseline, predictive or a plug-in's.")
Controllers = typer.Option(None, "--controller", help="A controller to run (repeatable; default baseline and predictive).")
ParamsFile = typer.Option(None, "--params", help="Parameter YAML (default: the paper's Table II).")
ParamsFiles = typer.Option([], "--params", help="NAME=FILE.yaml: that controller's parameters (repeatable; default its own).")
BaselineParams = typer.Option(None, "--baseline-params", help="Baseline parameters YAML (default: paper).")
PredictiveParams = typer.Option(None, "--predictive-params", help="Predictive parameters YAML (default: paper).")
Plugins = typer.Option([], "--plugin", help=(
    "A Python file that registers controllers, metrics, QP solvers or stages (repeatable; docs/extending.md)."))
MetricsConfig = typer.Option(None, "--metrics-config", help="Metrics config (default configs/metrics.yaml).")

# --------------------------------------------------------------------------- the workers

Jobs = typer.Option(0, "--jobs", help="Worker processes (0: one per core).")
Executor = typer.Option("local", "--executor", help="local (processes) or dask.")
Scheduler = typer.Option(None, "--scheduler", help="Dask scheduler address (default: a local cluster).")


def config_option(what: str, default_file: str) -> Any:
    """The ``--config`` of a stage that reads ``what``'s config (default ``default_file``)."""
    return typer.Option(None, "--config", help=f"{what} config (default {default_file}).")
