"""The closed loop: what drives the robot and the one time loop that runs a controller.

- ``movements``: the joystick step-input movement sets, and their challenge rate.
- ``operators``: the simulated joystick operators of the virtual-operator study.
- ``simulator``: the time loop and its record (``simulate``, ``Trajectory``).
"""

from igtbench._exports import lazy_exports

_OFFERS = {
    "Movement": "movements", "MovementSet": "movements", "generate_movements": "movements",
    "load_movements": "movements", "save_movements": "movements", "challenge_rate": "movements",
    "StudyConfig": "operators", "OperatorTrial": "operators", "load_study_config": "operators",
    "Trajectory": "simulator", "InputSource": "simulator", "simulate": "simulator",
}
__all__ = sorted(_OFFERS)
__getattr__, __dir__ = lazy_exports(__name__, _OFFERS)
