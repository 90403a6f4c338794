"""The limits on input sizes and magnitudes, in one place.

Each bounds the work one input can ask for (parse time, hull count, run count, simulated time),
or refuses a magnitude that is a typo rather than a setting. Every error that a limit raises
names the limit, e.g. ``more than MAX_OBSTACLES = 256 obstacles``, so the constant is found here.
"""

from __future__ import annotations

from typing import Any

# ---- parsing (every YAML config and movement file)
# Size: libyaml's parser reads the densest YAML (flow lists of one-digit numbers, lists nested to
# the depth limit) at about 120 kB/s on a loaded 2-core machine (the pure-Python parser, used
# where PyYAML lacks libyaml, at about 40 kB/s); at this size any accepted file parses in under
# 1 s (docs/reliability.md gives the measurement and its command).
MAX_CONFIG_BYTES = 100_000
MAX_YAML_DEPTH = 32  # nested lists and mappings (the shipped configs nest 8 deep)
MAX_YAML_NODES = 200_000  # values after expanding aliases (an "alias bomb" expands 9 levels of 9 to 4e8)

# ---- geometry
MAX_COORD_M = 100.0  # a scene of a medical robot fits in 100 m
MAX_HULL_VERTICES = 10_000  # per hull
MAX_HULLS_PER_LINK = 64
MAX_HULLS = 256  # over all links of a robot (the C-arm has 14)
MAX_OBSTACLES = 256  # in a scenario (the clinical scene has 8)
MAX_JOINTS = 32  # of a robot (the C-arm has 3)
MAX_ANGLE_DEG = 360.0  # an arc segment's start and end angles, in [-MAX_ANGLE_DEG, MAX_ANGLE_DEG]

# ---- movements
MAX_SEGMENTS = 1000  # step inputs per movement
MAX_MOVEMENT_DURATION_S = 600.0  # one movement (the paper's: 10 s)
MAX_MOVEMENTS = 100_000  # in a set
MAX_SET_DURATION_S = 100_000.0  # all movements of a set together (the evaluation's: 600 s)
MAX_ABLATION_RUNS = 100_000  # scenes x variants x N x eps_ub values x movements (the default 900, the factorial 16,000)

# ---- tuning
MAX_TUNING_CALLS = 1000  # objective evaluations (the paper's: 40)
MAX_RANDOM_STATE = 2**32 - 1  # the optimiser's seed (numpy's range)
MAX_SEED = 2**63 - 1  # seeds of generated movements, populations and targets

# ---- study
MAX_PARTICIPANTS = 1000
MAX_TRIALS = 100  # per participant and controller
MAX_TARGETS = 100  # targets.count
MAX_TARGET_DRAWS = 100_000  # targets.max_draws
TARGET_PROBE_DRAWS = 2000  # no target among this many draws: the clearance band is refused (the default finds 6 in ~200)
MAX_TARGET_CLEARANCE_M = 1.0  # a target within this of an obstacle (the default: 4-9 cm)
MAX_TRIAL_DURATION_S = 600.0  # max_duration_s of a trial (the default: 25 s)
MAX_REACTION_DELAY_S = 5.0  # population.delay_s (the default: 0.15-0.4 s)
MAX_TOLERANCE_RAD = 0.5  # tolerance_rad (the default: 0.035 rad, 2 degrees)
MAX_GAIN_PER_S = 100.0  # population.gain_per_s
MAX_STICK_RAD_S = 10.0  # population.noise_rad_s and saturation_rad_s (joint speeds are at most 10 rad/s)

# ---- metrics
MAX_D_MIN_M = 1.0  # d_min_m of t_ob (the paper's: 2.5 cm)
MAX_COST_FACTOR = 1e6  # a metric's weight or scale, and the collision penalty


def at_most(name: str) -> Any:
    """A pydantic validator (``Annotated[int, at_most("MAX_TRIALS")]``) refusing a value above
    the limit ``name``, naming it: ``1000000 is above MAX_PARTICIPANTS = 1000``."""
    from pydantic import AfterValidator

    limit = globals()[name]

    def check(value: Any) -> Any:
        if value > limit:
            raise ValueError(f"{_shown(value)} is above {name} = {_shown(limit)}")
        return value

    return AfterValidator(check)


def _shown(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)
