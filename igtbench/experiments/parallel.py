"""Spreading runs over workers: local processes or a Dask cluster, behind one long-lived runner.

A :class:`Runner` is made once per command and serves every stage of it (each call of a tune,
the evaluation, the study, the ablation): its worker processes live as long as it does, so they
import igtbench, load the worlds and build the controllers' CasADi functions once, not once per
call. Results come back as soon as each task finishes, so callers can checkpoint them.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict

from igtbench.config import ConfigError
from igtbench.experiments.task import RunRecord, RunTask, run_task

if TYPE_CHECKING:  # the distributed extra, imported when the Dask executor is chosen
    from dask.distributed import Client, LocalCluster

EXECUTORS = ("local", "dask")


def default_jobs() -> int:
    return max(1, min(os.cpu_count() or 1, 8))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextlib.contextmanager
def loopback_cluster(workers: int, logs: Path, cwd: Path, env: Mapping[str, str] | None = None,
                     timeout_s: float = 120.0) -> Iterator[str]:
    """A Dask cluster as a user starts one, on 127.0.0.1: ``dask scheduler`` and ``workers``
    single-threaded ``dask worker`` processes (the commands of this environment, run in ``cwd``
    with ``env``; their output in ``logs/dask_<i>.log``). Yields the scheduler's address once
    every worker has joined; stops them all on exit. For the tests and benchmarks of the Dask
    executor (``--executor dask --scheduler ADDRESS``)."""
    from dask.distributed import Client

    dask = Path(sys.executable).parent / "dask"
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs.mkdir(parents=True, exist_ok=True)
    files = [open(logs / f"dask_{i}.log", "w") for i in range(1 + workers)]  # noqa: SIM115 (closed below)
    procs = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--dashboard-address", ":0"], stdout=files[0], stderr=subprocess.STDOUT, cwd=cwd, env=env)]
    try:
        deadline = time.time() + timeout_s
        while True:  # the scheduler listens before any worker is started
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if time.time() > deadline:
                    raise RuntimeError("the dask scheduler did not start: " + (logs / "dask_0.log").read_text()) from None
                time.sleep(0.2)
        for i in range(workers):
            procs.append(subprocess.Popen([str(dask), "worker", address, "--nworkers", "1", "--nthreads", "1",
                                           "--no-dashboard"], stdout=files[1 + i], stderr=subprocess.STDOUT,
                                          cwd=cwd, env=env))
        with Client(address, timeout="60s") as client:
            client.wait_for_workers(workers, timeout=timeout_s)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
        for f in files:
            f.close()


class RunnerInfo(TypedDict):
    """How the runs ran, as manifests record it."""

    jobs: int
    executor: str


class Runner:
    """Runs tasks in ``jobs`` worker processes (``executor`` local) or on a Dask cluster (a local
    one, or ``scheduler``'s). Workers start at the first parallel call and stop at :meth:`close`
    (or on an interrupt or an error, after which the next call starts new ones)."""

    def __init__(self, jobs: int = 0, executor: str = "local", scheduler: str | None = None) -> None:
        if executor not in EXECUTORS:
            raise ConfigError(f"--executor: must be one of {', '.join(EXECUTORS)}, got '{executor}'")
        self.jobs = jobs or default_jobs()
        self.executor = executor
        self.scheduler = scheduler
        self._pool: ProcessPoolExecutor | None = None
        self._client: Client | None = None
        self._cluster: LocalCluster | None = None

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def describe(self) -> RunnerInfo:
        """For manifests."""
        return {"jobs": self.jobs, "executor": self.executor}

    def run(self, tasks: Sequence[RunTask], on_done: Callable[[RunRecord], None] | None = None) -> list[RunRecord]:
        """Run ``tasks``; call ``on_done`` with each result as it finishes; return them in task order."""
        results: list[RunRecord | None] = [None] * len(tasks)
        if not tasks:
            return []
        if self.executor == "dask":
            stream = self._run_dask(tasks)
        elif self.jobs <= 1 or len(tasks) <= 1:
            stream = _run_here(tasks)
        else:
            stream = self._run_pool(tasks)
        for i, res in stream:
            results[i] = res
            if on_done:
                on_done(res)
        return [r for r in results if r is not None]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    # ------------------------------------------------------------------ local processes

    def _run_pool(self, tasks: Sequence[RunTask]) -> Iterator[tuple[int, RunRecord]]:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.jobs, initializer=_worker_init, initargs=(os.getpid(),))
        pool = self._pool
        try:
            with _remembered_interrupts() as hit:
                futures = {pool.submit(run_task, t): i for i, t in enumerate(tasks)}
                pending = set(futures)
                while pending:
                    done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                    if hit:  # a Ctrl-C whose KeyboardInterrupt was swallowed
                        raise KeyboardInterrupt
                    for fut in done:
                        yield futures[fut], fut.result()
        except BaseException:
            # Interrupted (Ctrl-C, SIGTERM, an error): stop the workers now rather than let them
            # finish runs nobody will record. A repeated Ctrl-C must not cut this short (the
            # workers would run on and the exit would wait for them), so it is ignored meanwhile.
            self._pool = None
            with _signals_held():
                workers = list(getattr(pool, "_processes", {}).values())
                manager = getattr(pool, "_executor_manager_thread", None)  # shutdown drops it
                pool.shutdown(wait=False, cancel_futures=True)
                for w in workers:
                    if w.is_alive():
                        w.terminate()
                for w in workers:
                    w.join(timeout=5)
                # The pool's manager thread now closes its wake-up pipe, while Python 3.11's exit
                # handler writes to that pipe without its lock: a race that printed a traceback
                # (EBADF) after the resume hint. Once the thread has ended, the pipe is marked
                # closed and the exit handler leaves it alone.
                if manager is not None:
                    manager.join(timeout=5)
            raise

    # ------------------------------------------------------------------ Dask

    def _run_dask(self, tasks: Sequence[RunTask]) -> Iterator[tuple[int, RunRecord]]:
        try:
            from dask.distributed import Client, LocalCluster, as_completed
        except ImportError:
            raise ConfigError("--executor dask: install the extra first: pip install -e '.[distributed]'") from None
        if self._client is None:
            try:
                if self.scheduler:
                    self._client = Client(self.scheduler, timeout="20s")
                else:
                    self._cluster = LocalCluster(n_workers=self.jobs, threads_per_worker=1, processes=True,
                                                 dashboard_address=None)
                    self._client = Client(self._cluster)
            except OSError as exc:
                self.close()
                raise ConfigError(f"--scheduler: cannot connect to '{self.scheduler}' ({exc})") from None
        futures = [self._client.submit(run_task, t, pure=False) for t in tasks]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in as_completed(futures):
                yield index[fut.key], fut.result()
        except BaseException:
            self._client.cancel(futures)
            raise


@contextlib.contextmanager
def _installed(handlers: dict[int, Any]) -> Iterator[None]:
    """Signal handlers for the block, in the main thread (elsewhere none can be set); restored after."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {sig: signal.signal(sig, handler) for sig, handler in handlers.items()}
    try:
        yield
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)


def _signals_held() -> contextlib.AbstractContextManager[None]:
    """Ignore SIGINT and SIGTERM inside the block."""
    return _installed({signal.SIGINT: signal.SIG_IGN, signal.SIGTERM: signal.SIG_IGN})


@contextlib.contextmanager
def _remembered_interrupts() -> Iterator[list[int]]:
    """Ctrl-C (and SIGTERM) raise KeyboardInterrupt as usual and are also remembered in the
    yielded list, so that a loop can raise it again when something swallowed the exception
    (CasADi's bindings do, for one raised inside them). A signal the process was started with
    ignored (``nohup``, ``cmd &`` in a script) stays ignored."""
    hit: list[int] = []

    def on_signal(signum: int, frame: Any) -> None:
        hit.append(signum)
        raise KeyboardInterrupt

    with _installed({sig: on_signal for sig in (signal.SIGINT, signal.SIGTERM)
                     if signal.getsignal(sig) is not signal.SIG_IGN}):
        yield hit


def _run_here(tasks: Sequence[RunTask]) -> Iterator[tuple[int, RunRecord]]:
    """In this process, one after the other; a Ctrl-C swallowed inside a run stops it after the run."""
    with _remembered_interrupts() as hit:
        for i, t in enumerate(tasks):
            res = run_task(t)
            if hit:
                raise KeyboardInterrupt
            yield i, res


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
