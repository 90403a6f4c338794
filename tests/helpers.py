"""Helpers shared by the tests that drive igtbench in subprocesses."""

from __future__ import annotations

import subprocess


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
