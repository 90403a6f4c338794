"""One BLAS thread per process, for the processes igtbench runs (the CLI, its workers, tests).

The matrices here are tiny, so extra BLAS threads only wake up and spin: with one worker process
per core they took the other workers' cores (t_c doubled with two workers on two cores). And the
thread count changes which BLAS kernels run, so results would depend on the machine's core count.
Importing igtbench changes nothing; a program that calls the library itself and wants the CLI's
numbers to the last bit calls :func:`one_blas_thread` first.
"""

from __future__ import annotations

import os

_LIMITED_IN: int | None = None  # the process that limited its BLAS (a forked child limits again)


def one_blas_thread() -> None:
    """Limit this process's BLAS, and the child processes it starts, to one thread (idempotent)."""
    global _LIMITED_IN
    if _LIMITED_IN == os.getpid():
        return
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"  # a BLAS loaded later, here or in a child, starts with one thread
    from threadpoolctl import threadpool_limits

    threadpool_limits(1, user_api="blas")  # a BLAS already loaded
    _LIMITED_IN = os.getpid()
