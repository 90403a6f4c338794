"""The experiments: what a run scores, and the stages that run many.

- ``metrics``: the metric registry (Table I's six weighted metrics built in) and the extra counts.
- ``stats``: the one-tailed t-tests of Table III and the paired tests.
- ``prediction``: the distance-prediction error of Fig. 5.
- ``task``: what one run is, for any worker (``RunTask``, ``run_task``).
- ``parallel``: the long-lived pool of workers (``Runner``).
- ``evaluation``, ``family_evaluation``, ``tuning``, ``study``, ``ablation`` (with ``factorial``),
  ``bench`` (with ``bench_qp`` and ``bench_screen``): the stages, each declaring its
  ``igtbench.folder.Stage`` and writing its folder through a ``RunFolder`` (``run_evaluation``,
  ``tune``, ``run_study``, ``run_ablation``, ``run_bench``).
- ``paper``: the whole pipeline of the paper (``reproduce``).
"""

from igtbench._exports import lazy_exports

_OFFERS = {
    "trajectory_metrics": "metrics", "weighted_cost": "metrics", "load_metrics_config": "metrics",
    "table_iii": "stats", "RunTask": "task", "run_task": "task", "Runner": "parallel",
    "run_evaluation": "evaluation", "tune": "tuning", "run_study": "study", "run_ablation": "ablation",
    "reproduce": "paper", "run_bench": "bench",
}
__all__ = sorted(_OFFERS)
__getattr__, __dir__ = lazy_exports(__name__, _OFFERS)
