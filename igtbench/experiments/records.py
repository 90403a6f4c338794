"""A checkpointed run as the reports read it: :class:`RunRow`, and the Fig. 5 sums it carries
(:class:`ErrorSums`).

On disk a run is one flat JSON object, a row of metrics.csv plus ``pe``; its columns beyond the
controller and the movement are the registered metrics (a plug-in adds its own), an operator
trial's identity and outcome, and an ablation's cell, so they are kept by name with typed values.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NotRequired, TypedDict

from igtbench.folder import CONTENT

Column = str | int | float | bool | None  # one value of a run's row


class NearSums(TypedDict):
    """:class:`ErrorSums` over the steps whose true distance is below ``prediction.NEAR_M``: one
    entry per horizon step i (the counts of steps differ with i)."""

    n: list[int]
    sum: list[float]
    sumsq: list[float]
    sumabs: list[float]
    optimistic: list[int | None]


class ErrorSums(TypedDict):
    """One point model's prediction errors over one run's K steps, per horizon step i: the sums
    Fig. 5's summaries pool. A record of an older version may lack all but ``n`` and ``sum``."""

    n: int  # steps K
    sum: list[float]
    sumsq: NotRequired[list[float]]
    sumabs: NotRequired[list[float]]
    optimistic: NotRequired[list[int | None]]  # errors above the model's margin (None: no margin known)
    margin_m: NotRequired[float | None]
    near: NotRequired[NearSums]
    selection: NotRequired[str | None]  # the point selection the model ran


@dataclass(frozen=True)
class RunRow:
    """One run: its controller and movement (or trial index), its other columns by name, and the
    Fig. 5 sums of every point model scored on its plans (name -> sums; empty: none scored)."""

    controller: str
    movement: int
    columns: Mapping[str, Column] = field(default_factory=dict)
    pe: Mapping[str, ErrorSums] = field(default_factory=dict)

    def __getitem__(self, name: str) -> Column:
        """The row's value of ``name`` (controller and movement included), as metrics.csv has it."""
        if name == "controller":
            return self.controller
        if name == "movement":
            return self.movement
        return self.columns[name]

    def __contains__(self, name: str) -> bool:
        return name in ("controller", "movement") or name in self.columns

    def get(self, name: str, default: Column = None) -> Column:
        return self[name] if name in self else default

    def integer(self, name: str) -> int:
        """A column that holds a whole number (an operator trial's participant)."""
        value = self[name]
        if not isinstance(value, int):
            raise TypeError(f"column {name} holds {value!r}, not a whole number")
        return value

    def with_columns(self, extra: Mapping[str, Column]) -> RunRow:
        """The row with ``extra`` columns added (a human trial's labels)."""
        return RunRow(self.controller, self.movement, {**self.columns, **extra}, self.pe)

    def to_json(self) -> dict[str, Column | Mapping[str, ErrorSums]]:
        """The checkpoint's content: one flat object (metrics.csv's row, plus ``pe``)."""
        return {"controller": self.controller, "movement": self.movement, **self.columns, "pe": self.pe}

    @classmethod
    def from_json(cls, record: dict[str, Any]) -> RunRow:
        """The row of a checkpoint that :class:`~igtbench.folder.RunFolder` has checked."""
        columns = {k: v for k, v in record.items() if k not in ("controller", "movement", "pe", CONTENT)}
        return cls(record["controller"], record["movement"], columns, record.get("pe") or {})
