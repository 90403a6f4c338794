"""Faults while a command runs: a config edited between a kill and the resume, the parent killed
with its workers busy, Ctrl-C and SIGTERM. Nothing is mixed, nothing is orphaned."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from helpers import default_sigint, signal_until_it_ends

from igtbench.cli import INTERRUPTED
from igtbench.model.specs import DEFAULT_ROBOT

TIMEOUT_S = 180
ENV = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200"}


def start(args: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "igtbench.cli", *args], cwd=cwd, env=ENV, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, preexec_fn=default_sigint)


def children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (Linux /proc)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def alive(pid: int) -> bool:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return False
    return fields[0] != "Z"


def wait_for(predicate, what: str, timeout: float = TIMEOUT_S) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.02)


def runs(out: Path) -> list[Path]:
    return sorted((out / "runs").glob("*.json")) if (out / "runs").is_dir() else []


def cleanup(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


pytestmark = [pytest.mark.slow, pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")]


def test_robot_edited_between_kill_and_resume_is_refused(tmp_path):
    robot = tmp_path / "my.yaml"
    shutil.copy(DEFAULT_ROBOT, robot)
    out = tmp_path / "ev"
    args = ["evaluate", "--count", "4", "--seed", "5", "--jobs", "1", "--robot", str(robot), "--out", str(out)]
    proc = start(args, tmp_path)
    try:
        wait_for(lambda: len(runs(out)) >= 1 or proc.poll() is not None, "the first run")
        assert proc.poll() is None, proc.stderr.read()
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    finally:
        cleanup(proc)
    before = {p.name: p.stat().st_mtime_ns for p in out.rglob("*")}
    data = yaml.safe_load(robot.read_text())
    data["joints"][0]["velocity_limit_rad_s"] = 0.2
    robot.write_text(yaml.safe_dump(data, sort_keys=False))
    again = subprocess.run([sys.executable, "-m", "igtbench.cli", *args], cwd=tmp_path, env=ENV, capture_output=True,
                           text=True, timeout=TIMEOUT_S)
    lines = [ln for ln in again.stderr.splitlines() if ln.strip()]
    assert again.returncode == 2 and len(lines) == 1, again.stderr
    assert "robot_sha256" in lines[0] and "other settings" in lines[0], lines[0]
    assert {p.name: p.stat().st_mtime_ns for p in out.rglob("*")} == before


def test_killed_parent_leaves_no_workers(tmp_path):
    out = tmp_path / "ev"
    proc = start(["evaluate", "--count", "6", "--seed", "5", "--jobs", "2", "--out", str(out)], tmp_path)
    try:
        wait_for(lambda: len(children(proc.pid)) >= 2 or proc.poll() is not None, "two worker processes")
        workers = children(proc.pid)
        assert proc.poll() is None and len(workers) >= 2, proc.stderr.read()
        os.kill(proc.pid, signal.SIGKILL)  # the parent only: no clean-up code of its own runs
        proc.wait()
        wait_for(lambda: not any(alive(w) for w in workers), "the workers to die with their parent", timeout=20)
    finally:
        cleanup(proc)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupt_prints_the_resume_hint_and_stops_the_workers(tmp_path, sig):
    out = tmp_path / "ev"
    # 60 runs: far more than can finish while the signal is repeated (CasADi can swallow one)
    proc = start(["evaluate", "--count", "30", "--seed", "5", "--jobs", "2", "--out", str(out)], tmp_path)
    try:
        wait_for(lambda: len(runs(out)) >= 2 or proc.poll() is not None, "two finished runs")
        workers = children(proc.pid)
        assert proc.poll() is None, proc.stderr.read()
        signal_until_it_ends(proc, sig)
        err = proc.stderr.read()
        assert proc.returncode == 130, err
        assert INTERRUPTED in err and "Traceback" not in err, err
        wait_for(lambda: not any(alive(w) for w in workers), "the workers to stop", timeout=20)
        assert not (out / "manifest.json").exists()
        assert len(runs(out)) >= 2
    finally:
        cleanup(proc)


def _echo_after(task: int) -> int:
    """A stand-in for a run: the first returns at once, the others take a while."""
    time.sleep(0.0 if task == 0 else 2.0)
    return task


def test_an_interrupted_pool_is_shut_down_before_the_exit(monkeypatch):
    """After an interrupt, the pool's manager thread has ended and closed its wake-up pipe before
    the interpreter's exit handler writes to it: Python 3.11 does that write without a lock, and
    the race printed a traceback (EBADF) after the resume hint, under load."""
    from igtbench.experiments import parallel

    monkeypatch.setattr(parallel, "run_task", _echo_after)
    runner = parallel.Runner(jobs=2)
    stream = runner._run_pool(list(range(6)))  # type: ignore[arg-type]  # ints stand in for tasks
    assert next(stream) == (0, 0)
    pool = runner._pool
    assert pool is not None
    # Taken now: the pool's shutdown drops its references to both.
    manager, wakeup = pool._executor_manager_thread, pool._executor_manager_thread_wakeup
    assert manager.is_alive() and not wakeup._closed
    with pytest.raises(KeyboardInterrupt):
        stream.throw(KeyboardInterrupt)
    assert runner._pool is None
    assert not manager.is_alive()
    assert wakeup._closed
