"""The reports: figures, run folders and the replay viewer.

- ``plots``: matplotlib figures of the robot and of a run.
- ``runs``: one simulated run written as a folder (``write_run``).
- ``viewer``: the replay of a run as HTML (three.js, the live page's 3-D view) or GIF (``load_replay``, ``write_html``).
"""

from igtbench._exports import lazy_exports

_OFFERS = {
    "robot_figure": "plots", "trajectory_figures": "plots", "write_run": "runs",
    "load_replay": "viewer", "write_html": "viewer", "write_gif": "viewer",
}
__all__ = sorted(_OFFERS)
__getattr__, __dir__ = lazy_exports(__name__, _OFFERS)
