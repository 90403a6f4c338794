"""The built-in stages, declared from above: importing this module imports every module that
declares a :class:`~igtbench.folder.Stage`, so that a folder of any kind is recognised.

The package registers it as a loader of :data:`igtbench.folder.STAGES` (``igtbench/__init__.py``),
run on the first look-up of a folder's kind, whether the caller is the command line or a program
using the library; ``folder.py`` itself names no module above it.
"""

from igtbench.experiments import (  # noqa: F401
    ablation,
    bench,
    evaluation,
    family_evaluation,
    paper,
    study,
    tuning,
)
from igtbench.report import runs  # noqa: F401
from igtbench.teleop import drive  # noqa: F401
from igtbench.teleop import study as human_study  # noqa: F401
