"""Helpers shared by the tests that drive igtbench in subprocesses."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path


def signal_until_it_ends(proc: subprocess.Popen, sig: int, tries: int = 5, wait_s: float = 8.0) -> None:
    """Send ``sig`` until the process ends: CasADi's argument conversion can swallow a
    KeyboardInterrupt that arrives inside it, so one Ctrl-C is not always enough. The wait is
    generous: on a loaded machine, stopping the workers and exiting took more than 3 s."""
    for _ in range(tries):
        proc.send_signal(sig)
        try:
            proc.wait(timeout=wait_s)
            return
        except subprocess.TimeoutExpired:
            continue


def default_sigint() -> None:
    """``preexec_fn`` of a child that a test will Ctrl-C: SIGINT back at its default. A shell that
    starts the test run in the background (``make test &``) leaves SIGINT ignored, an ignored
    signal is inherited across exec, and Python then installs no KeyboardInterrupt at all."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


PLUGIN = Path(__file__).resolve().parents[1] / "examples" / "velocity_scaling.py"


def plugin_evaluate_command(out: Path, *extra: str) -> list[str]:
    """``igtbench evaluate`` of both MPCs and the example plug-in controller on 2 movements."""
    return [sys.executable, "-m", "igtbench.cli", "evaluate", "--count", "2", "--plugin", str(PLUGIN),
            "--controller", "baseline", "--controller", "predictive", "--controller", "velocity_scaling",
            "--out", str(out), *extra]
