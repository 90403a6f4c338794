"""The control: the two MPC controllers of the paper and the QP they solve each step.

- ``problem``: the MPC problem (Eq. 16): parameters, point prediction, one builder of the
  constraint rows and bounds that every formulation uses.
- ``qp``: the QP solvers through CasADi (qpOASES and its fallbacks), buffer binding.
- ``mpc``: the solver paths (fused real-time SQP, reference QP, IPOPT NLP) (``MPCCore``).
- ``shrink``: the convex-hull shrinking and point smoothing of Alg. 2 and 3.
- ``params``: the controller parameters and the point selection (``PointSelection``: per hull or per
  link, current or current + future).
- ``points``: finding a selection's closest points step by step, Alg. 1-3 (``PointSelector``).
- ``controllers``: the :class:`Controller` protocol and the MPC controller.
- ``registry``: the named controllers, built in and plugged in (``make_controller``, ``load_params``).
"""

from igtbench._exports import lazy_exports

_OFFERS = {
    "MPCParams": "problem", "PointSet": "problem", "MPCCore": "mpc", "quiet_stdout": "qp",
    "ControllerParams": "controllers", "MPCController": "controllers", "BaselineController": "controllers",
    "PredictiveController": "controllers", "Controller": "controllers", "PointSelection": "params",
    "PointSelector": "points", "PointModel": "points", "POINT_SELECTIONS": "params",
    "ControllerEntry": "registry", "register": "registry",
    "make_controller": "registry", "load_params": "registry", "names": "registry", "load_plugins": "registry",
}
__all__ = sorted(_OFFERS)
__getattr__, __dir__ = lazy_exports(__name__, _OFFERS)
