"""igtbench: MPC collision avoidance with predicted closest points, on a C-arm model."""

from igtbench.distance import PairDistance, distance_between

__all__ = ["PairDistance", "distance_between"]
__version__ = "0.1.0"
