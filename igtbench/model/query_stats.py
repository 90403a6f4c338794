"""A counter of the GJK (``fcl.distance``) calls a distance model makes, for benchmarks.

The model holds ``None`` unless a benchmark attaches a :class:`QueryStats`, so counting costs
one attribute test per batch of calls when unused.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class QueryStats:
    """GJK calls and the wall time spent in them, summed over a distance model's queries."""

    gjk_calls: int = 0  # fcl.distance calls of the batched passes (one per visited pair)
    gjk_seconds: float = 0.0  # wall time of those calls, with their Python loop
    robust_pairs: int = 0  # answers that failed their certificate and were recomputed (1-3 calls each)
    robust_seconds: float = 0.0

    def add_gjk(self, calls: int, seconds: float) -> None:
        self.gjk_calls += calls
        self.gjk_seconds += seconds

    def add_robust(self, pairs: int, seconds: float) -> None:
        self.robust_pairs += pairs
        self.robust_seconds += seconds

    def reset(self) -> None:
        self.gjk_calls, self.gjk_seconds, self.robust_pairs, self.robust_seconds = 0, 0.0, 0, 0.0

    @property
    def seconds_per_call(self) -> float:
        """Mean wall time of one GJK call of the batched passes (nan before any call)."""
        return self.gjk_seconds / self.gjk_calls if self.gjk_calls else float("nan")
