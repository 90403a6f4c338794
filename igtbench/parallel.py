"""Running many closed-loop simulations in parallel: local processes or a Dask cluster.

A :class:`RunTask` is self-contained (robot and scenario paths, controller name and parameters,
the movement), so any worker can run it; a worker keeps its world and its controllers (one per
parameter set) between tasks, because building a controller's symbolic functions costs far more
than a run. Results come back as soon as each task finishes, so callers can checkpoint them.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from igtbench.config import ConfigError

EXECUTORS = ("local", "dask")


@dataclass(frozen=True)
class RunTask:
    controller: str
    params: dict[str, Any]  # ControllerParams dump
    movement: dict[str, Any]  # index, segments_rad_s, segment_duration_s; or an operator trial record
    robot: str | None = None
    scenario: str | None = None
    d_min_m: float = 0.025
    # Fig. 5: None skips the prediction error; otherwise the run's own point model is scored on its
    # plans, and so is every point model named here (name -> its controller's parameters).
    point_models: dict[str, dict[str, Any]] | None = None
    tag: dict[str, Any] = field(default_factory=dict)  # caller's bookkeeping, returned as is


_CACHE: dict[str, Any] = {}


def _world(robot: str | None, scenario: str | None):
    from igtbench.world import load_world

    key = f"world|{robot}|{scenario}"
    if key not in _CACHE:
        _CACHE[key] = load_world(robot, scenario)
    return _CACHE[key]


def _controller(name: str, params: dict[str, Any], task: RunTask, world):
    from igtbench.controllers import ControllerParams, make_controller

    key = f"ctrl|{task.robot}|{task.scenario}|{name}|{json.dumps(params, sort_keys=True)}"
    if key not in _CACHE:
        # Keep a few controllers only: a tune visits many parameter sets.
        for old in [k for k in _CACHE if k.startswith("ctrl|")][:-5]:
            del _CACHE[old]
        _CACHE[key] = make_controller(name, world, ControllerParams.model_validate(params))
    return _CACHE[key]


def source_from_record(rec: dict[str, Any], robot, ts_s: float):
    """The simulator's input source of a task record: a step movement or an operator trial."""
    if rec.get("kind") == "operator":  # a closed-loop trial of the virtual-operator study
        from igtbench.operators import trial_from_record

        return trial_from_record(rec, robot, ts_s)
    from igtbench.movements import Movement

    return Movement(int(rec["index"]), np.asarray(rec["segments_rad_s"], float), float(rec["segment_duration_s"]))


def run_task(task: RunTask) -> dict[str, Any]:
    """Simulate one task; return its metrics (and prediction-error sums), plus the task's tag."""
    from igtbench.metrics import trajectory_metrics
    from igtbench.mpc import quiet_stdout
    from igtbench.simulator import simulate

    world = _world(task.robot, task.scenario)
    ctrl = _controller(task.controller, task.params, task, world)
    rec = task.movement
    source = source_from_record(rec, world.robot, ctrl.params.ts_s)
    with quiet_stdout():  # qpOASES prints every infeasible QP to stdout, whatever its print level
        traj = simulate(world, ctrl, source)
    out: dict[str, Any] = {"controller": task.controller, "movement": source.index,
                           **trajectory_metrics(traj, task.d_min_m)}
    if rec.get("kind") == "operator":
        out |= {"participant": rec["participant"], "trial": rec["trial"], **source.outcome()}
    if task.point_models is not None:
        from igtbench.prediction import error_sums, point_model_params, replayed_predictions, true_plan_distances

        true = true_plan_distances(world, traj)
        out["pe"] = {task.controller: error_sums(traj.predicted_min_distance_m - true)}
        for name, params in task.point_models.items():
            model_params = point_model_params(params, ctrl.params.N).model_dump()
            model = _controller(name, model_params, task, world)
            out["pe"][name] = error_sums(replayed_predictions(model, traj) - true)
    out["tag"] = task.tag
    return out


def default_jobs() -> int:
    return max(1, min(os.cpu_count() or 1, 8))


def run_parallel(
    tasks: Sequence[RunTask],
    jobs: int = 0,
    executor: str = "local",
    scheduler: str | None = None,
    on_done: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run ``tasks``; call ``on_done`` with each result as it finishes; return them in task order."""
    if executor not in EXECUTORS:
        raise ConfigError(f"--executor: must be one of {', '.join(EXECUTORS)}, got '{executor}'")
    results: list[dict[str, Any] | None] = [None] * len(tasks)
    runner = _run_dask if executor == "dask" else _run_local
    for i, res in runner(tasks, jobs or default_jobs(), scheduler):
        results[i] = res
        if on_done:
            on_done(res)
    return [r for r in results if r is not None]


def _run_local(tasks: Sequence[RunTask], jobs: int, scheduler: str | None) -> Iterator[tuple[int, dict[str, Any]]]:
    if jobs <= 1 or len(tasks) <= 1:
        # CasADi's bindings can swallow a KeyboardInterrupt raised inside them; remember the
        # signal and raise it again between tasks, so Ctrl-C always stops the run.
        hit: list[int] = []

        def on_sigint(signum: int, frame: Any) -> None:
            hit.append(signum)
            raise KeyboardInterrupt

        main = threading.current_thread() is threading.main_thread()
        old = signal.signal(signal.SIGINT, on_sigint) if main else None
        try:
            for i, t in enumerate(tasks):
                res = run_task(t)
                if hit:
                    raise KeyboardInterrupt
                yield i, res
        finally:
            if main:
                signal.signal(signal.SIGINT, old)
        return
    pool = ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), initializer=_worker_init, initargs=(os.getpid(),))
    try:
        futures = {pool.submit(run_task, t): i for i, t in enumerate(tasks)}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                yield futures[fut], fut.result()
    except BaseException:
        # Interrupted (Ctrl-C, SIGTERM, an error): stop the workers now rather than let them
        # finish runs nobody will record.
        workers = list(getattr(pool, "_processes", {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for w in workers:
            if w.is_alive():
                w.terminate()
        for w in workers:
            w.join(timeout=5)
        raise
    else:
        pool.shutdown(wait=True)


def _worker_init(parent_pid: int) -> None:
    """In each worker: die with the parent, whatever kills it (SIGKILL included: Linux's
    PR_SET_PDEATHSIG), and leave Ctrl-C to the parent, which stops the workers itself."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if os.getppid() != parent_pid:  # the parent died before the line above took effect
        os._exit(1)


def _run_dask(tasks: Sequence[RunTask], jobs: int, scheduler: str | None) -> Iterator[tuple[int, dict[str, Any]]]:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise ConfigError("--executor dask: install the extra first: pip install -e '.[distributed]'") from None
    cluster = None
    try:
        if scheduler:
            client = Client(scheduler, timeout="20s")
        else:
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None)
            client = Client(cluster)
    except OSError as exc:
        raise ConfigError(f"--scheduler: cannot connect to '{scheduler}' ({exc})") from None
    try:
        futures = [client.submit(run_task, t, pure=False) for t in tasks]
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in as_completed(futures):
            yield index[fut.key], fut.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def task_dict(task: RunTask) -> dict[str, Any]:
    return asdict(task)
