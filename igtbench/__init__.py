"""igtbench: MPC collision avoidance with predicted closest points, for the C-arm and any serial robot."""

from igtbench.model.pair_distance import PairDistance, distance_between

__all__ = ["PairDistance", "distance_between"]
__version__ = "0.1.0"
