"""The control: the two MPC controllers of the paper and the QP they solve each step.

- ``problem``: the MPC problem (Eq. 16): parameters, point prediction, one builder of the
  constraint rows and bounds that every formulation uses.
- ``qp``: the QP solvers through CasADi (qpOASES and its fallbacks), buffer binding.
- ``mpc``: the solver paths (fused real-time SQP, reference QP, IPOPT NLP) (``MPCCore``).
- ``shrink``: the convex-hull shrinking and point smoothing of Alg. 2 and 3.
- ``controllers``: the baseline and the predictive controller (``make_controller``, ``load_params``).
"""

from igtbench._exports import lazy_exports

_OFFERS = {
    "MPCParams": "problem", "PointSet": "problem", "MPCCore": "mpc", "quiet_stdout": "qp",
    "ControllerParams": "controllers", "MPCController": "controllers", "BaselineController": "controllers",
    "PredictiveController": "controllers", "make_controller": "controllers", "load_params": "controllers",
    "CONTROLLERS": "controllers",
}
__all__ = sorted(_OFFERS)
__getattr__, __dir__ = lazy_exports(__name__, _OFFERS)
