"""The experiments: what a run scores, and the stages that run many.

- ``metrics``: the metric registry (Table I's six weighted metrics built in) and the extra counts.
- ``stats``: the one-tailed t-tests of Table III and the paired tests; ``factorial``: the paired
  factorial's tests.
- ``prediction``: the distance-prediction error of Fig. 5.
- ``task``: what one run is, for any worker (``RunTask``, ``run_task``).
- ``parallel``: the long-lived pool of workers (``Runner``).
- ``margins``: no run starts inside its own margin.
- ``scene_sets``: the scenes and movement seeds each stage uses, kept apart.
- ``evaluation``, ``family_evaluation``, ``tuning``, ``study``, ``ablation``, ``bench`` (with
  ``bench_qp`` and ``bench_screen``): the stages, each declaring its ``igtbench.folder.Stage``
  and writing its folder through a :class:`igtbench.folder.RunFolder`.
- ``report_inputs``, ``safety_report``: what a folder's report reads, and the safety tables.
- ``pipeline_config``, ``pipeline_state``, ``paper``, ``paper_report``: a pipeline (the paper's:
  ``experiments/paper.yaml``): its file's schema, the typed records of a run, the stages in order
  (``reproduce``), and its folder's Table II, manifest and README.
- ``tune_summary``: a tune's summary as a record, and Table II.
- ``bench_scenes``: the named scenes of ``igtbench bench``.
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
