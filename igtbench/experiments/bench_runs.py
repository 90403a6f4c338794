"""Closed loops side by side, for the benchmarks: runs in turn, their median step, their difference.

Two or more controllers (or configurations) run every movement in turn, the order rotating from
one movement to the next, so that the machine's noise hits all alike and none always runs first.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Sequence
from typing import TypeVar

import numpy as np

from igtbench.control.controllers import MPCController
from igtbench.model.world import World
from igtbench.sim.movements import Movement
from igtbench.sim.simulator import Trajectory, simulate

T = TypeVar("T")


def in_turn(items: Sequence[T], k: int) -> list[T]:
    """``items`` in the order of the k-th movement: rotated to start at item ``k`` (cyclically)."""
    shift = k % len(items)
    return [*items[shift:], *items[:shift]]


def side_by_side(world: World, ctrls: Sequence[MPCController], movements: list[Movement],
                 contexts: Sequence[Callable[[], contextlib.AbstractContextManager[object]]] | None = None
                 ) -> list[list[Trajectory]]:
    """Every controller's closed loop on every movement, in turn (:func:`in_turn`); each of
    controller i's runs inside ``contexts[i]()`` where given. One list of runs per controller."""
    runs: list[list[Trajectory]] = [[] for _ in ctrls]
    for k, movement in enumerate(movements):
        for i in in_turn(range(len(ctrls)), k):
            with contexts[i]() if contexts is not None else contextlib.nullcontext():
                runs[i].append(simulate(world, ctrls[i], movement))
    return runs


def median_step(trajs: list[Trajectory]) -> float:
    """The median control step over every step of ``trajs`` [ms]."""
    return float(np.median(np.concatenate([t.step_ms for t in trajs])))


def max_abs_dq(a: list[Trajectory], b: list[Trajectory]) -> float:
    """The largest joint difference between two lists of closed loops of the same movements [rad]."""
    return max(float(np.abs(x.q - y.q).max()) for x, y in zip(a, b, strict=True))
