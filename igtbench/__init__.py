"""igtbench: MPC collision avoidance with predicted closest points, on a C-arm model."""

import os as _os

# One BLAS thread per process. The matrices here are tiny, so extra BLAS threads only wake up and
# spin: with one worker process per core they took the other workers' cores (t_c doubled with two
# workers on two cores). And the thread count changes which BLAS kernels run, so results would
# depend on the machine's core count. Set before numpy loads its BLAS; limited again below for a
# BLAS loaded earlier (numpy imported before igtbench).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ[_var] = "1"

import numpy as _np  # noqa: E402, F401  (loads the BLAS that the limit below applies to)
from threadpoolctl import threadpool_limits as _threadpool_limits  # noqa: E402

_threadpool_limits(1, user_api="blas")

from igtbench.model.pair_distance import PairDistance, distance_between  # noqa: E402

__all__ = ["PairDistance", "distance_between"]
__version__ = "0.1.0"
