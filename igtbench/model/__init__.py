"""The model: what the robot and its surroundings are, and how far apart.

- ``specs``: the robot and scenario file schemas (the strict loader is :mod:`igtbench.config`).
- ``geometry``: shape primitives and convex hulls.
- ``robot``: a serial robot's kinematics, symbolic and numeric (``Robot``).
- ``scenario``: the obstacles and the start pose (``Scenario``).
- ``pair_distance``: the certified signed distance of one hull pair (``distance_between``).
- ``distance``: the whole robot against the scene, batched (``DistanceModel``).
- ``world``: a robot in a scenario with its distance model (``World``, ``load_world``).
"""

from igtbench._exports import lazy_exports

_OFFERS = {
    "RobotSpec": "specs", "ScenarioSpec": "specs",
    "Robot": "robot", "Scenario": "scenario",
    "DistanceModel": "distance", "PairDistance": "pair_distance", "distance_between": "pair_distance",
    "World": "world", "build_world": "world", "load_world": "world",
}
__all__ = sorted(_OFFERS)
__getattr__, __dir__ = lazy_exports(__name__, _OFFERS)
