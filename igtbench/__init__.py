"""igtbench: MPC collision avoidance with predicted closest points, for the C-arm and any serial robot."""

from igtbench.folder import STAGES as _STAGES
from igtbench.model.pair_distance import PairDistance, distance_between


def _declare_stages() -> None:
    """The built-in stages, on the first look-up of a folder's kind (:mod:`igtbench.builtin_stages`)."""
    import igtbench.builtin_stages  # noqa: F401


_STAGES.add_loader(_declare_stages)

__all__ = ["PairDistance", "distance_between"]
__version__ = "0.1.0"
