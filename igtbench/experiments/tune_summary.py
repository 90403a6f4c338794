"""A tune's summary as a record (its best call, cost and parameters), and Table II: the summaries
of a pipeline's tunes side by side, beside the published values.

:class:`TuneSummary` is what a tune's manifest keeps under ``summary`` and the pipeline's under
``tuning``; it is written by :meth:`TuneSummary.to_json` and read by :meth:`TuneSummary.from_json`
only (:func:`read_tune_summary` reads a tune folder's).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import pandas as pd
from pydantic import Field, ValidationError

from igtbench.config import ConfigError, StrictModel, validation_message
from igtbench.experiments.records import Column
from igtbench.report.tables import Table, sci


class TunedParams(StrictModel, frozen=True):
    """N, S and eps_ub: what a tune searches, and the paper's Table II lists."""

    N: int
    S: float
    eps_ub: float


class SafeOutcome(StrictModel, frozen=True):
    """A safe-objective tune's best call against the bound, and how many calls met it."""

    feasible_calls: int
    best_feasible: bool
    best_events: int
    best_runs: int
    best_event_ucb: float
    best_table_i_cost: float


class TuneSummary(StrictModel, frozen=True):
    """A finished tune: its best call and cost, the parameters there, the searched ones that lie
    at a bound, and whether the GP's proposals beat the initial points."""

    best_call: int
    best_cost: float
    best: TunedParams
    at_bound: tuple[str, ...] = ()
    calls: int
    best_initial_cost: float
    best_gp_cost: Annotated[float, Field(allow_inf_nan=True)]  # NaN: no GP proposal (no more calls than initial points)
    gp_improved_on_initial_points: bool
    safe: SafeOutcome | None = None  # None: the paper's objective

    def to_json(self) -> dict[str, Any]:
        """The manifest's ``summary``: a safe tune's outcome keys first, then the rest."""
        data = self.model_dump(mode="json", exclude={"safe"})
        data["best_gp_cost"] = self.best_gp_cost  # NaN stays NaN (write_json's choice), not null
        data["at_bound"] = list(self.at_bound)
        return ({} if self.safe is None else self.safe.model_dump()) | data

    @classmethod
    def from_json(cls, data: Mapping[str, Any], source: str = "tune summary") -> TuneSummary:
        """The record of a manifest's ``summary``; a bad one is one line naming ``source``."""
        safe_keys = set(SafeOutcome.model_fields)
        rest = {k: v for k, v in data.items() if k not in safe_keys and k in cls.model_fields}
        try:
            safe = SafeOutcome.model_validate({k: data[k] for k in safe_keys}) if safe_keys <= set(data) else None
            return cls.model_validate(rest | {"safe": safe})
        except ValidationError as err:
            raise ConfigError(validation_message(err, source)) from None


def read_tune_summary(folder: Path) -> TuneSummary:
    """The summary of the finished tune in ``folder`` (its manifest's); a missing or damaged one
    is one line naming the file."""
    path = folder / "manifest.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))["summary"]
        if not isinstance(data, dict):
            raise TypeError
    except (OSError, ValueError, KeyError, TypeError):
        raise ConfigError(f"{path}: missing or damaged, or not the manifest of a finished tune") from None
    return TuneSummary.from_json(data, f"{path}: summary")


@dataclass(frozen=True)
class TuneRecord:
    """One tune of a pipeline: its controller, horizon setting, optimiser seed and summary."""

    controller: str
    setting: str
    bo_seed: int
    summary: TuneSummary

    def to_json(self) -> dict[str, Any]:
        """The pipeline manifest's entry: the summary, then what the tune was."""
        return self.summary.to_json() | {"controller": self.controller, "setting": self.setting, "bo_seed": self.bo_seed}


def table_ii(tunes: list[TuneRecord], reference: Mapping[str, TunedParams]) -> pd.DataFrame:
    """One row per controller and horizon setting (N fixed, N free): the best parameters over the
    optimiser seeds, their cost, the spread (min, max) of each over the seeds, and the published
    values (``reference``; NaN for a controller it does not list)."""
    groups: dict[tuple[str, str], list[TuneRecord]] = {}
    for t in tunes:
        groups.setdefault((t.controller, t.setting), []).append(t)
    rows = []
    for (c, setting), group in groups.items():
        ss = [t.summary for t in group]
        best = min(ss, key=lambda x: x.best_cost)
        ref = reference.get(c)
        row: dict[str, Column] = {"controller": c, "tuned_with": setting, "bo_seeds": len(ss),
                                  "best_bo_seed": group[ss.index(best)].bo_seed, "N": best.best.N,
                                  "S": best.best.S, "eps_ub_m": best.best.eps_ub, "cost": best.best_cost}
        for name, key in (("N", "N"), ("S", "S"), ("eps_ub_m", "eps_ub")):
            values = [getattr(x.best, key) for x in ss]
            row[f"{name}_min"], row[f"{name}_max"] = min(values), max(values)
        row["cost_min"], row["cost_max"] = min(x.best_cost for x in ss), max(x.best_cost for x in ss)
        row["at_bound"] = ", ".join(sorted({b for x in ss for b in x.at_bound}))
        published = {"paper_N": ref.N, "paper_S": ref.S, "paper_eps_ub_m": ref.eps_ub} if ref is not None else \
            {"paper_N": float("nan"), "paper_S": float("nan"), "paper_eps_ub_m": float("nan")}
        rows.append(row | published)
    return pd.DataFrame(rows)


def _span(lo: float, hi: float, fmt: Callable[[float], str]) -> str:
    return fmt(lo) if fmt(lo) == fmt(hi) else f"{fmt(lo)}-{fmt(hi)}"


def _beside(ours: str, published: float, fmt: Callable[[float], str]) -> str:
    """``ours (published)``, or ours alone where nothing was published."""
    return ours if pd.isna(published) else f"{ours} ({fmt(published)})"


def _table_ii(t: pd.DataFrame) -> Table:
    table = Table(["controller", "tuned with", "N", "S", "eps_ub [m]", "cost", "over the BO seeds: N / S / eps_ub / cost",
                   "best at a search bound"],
                  title="Table II: tuned MPC parameters (ours, the best of the optimiser seeds; the paper's in brackets)",
                  caption="Optimized MPC parameters (paper's values in brackets); ranges over the optimiser seeds.",
                  align="c", latex_header=["Method", "tuned with", "$N$ [-]", "$S$ [-]", "$\\epsilon_{ub}$ [m]", "cost",
                                           "range over seeds", "at a bound"])
    for _, r in t.iterrows():
        spread = " / ".join([_span(r.N_min, r.N_max, lambda v: str(int(v))), _span(r.S_min, r.S_max, sci),
                             _span(r.eps_ub_m_min, r.eps_ub_m_max, sci), _span(r.cost_min, r.cost_max, lambda v: f"{v:.3f}")])
        table.add(r.controller, f"{r.tuned_with} ({int(r.bo_seeds)} seeds)",
                  _beside(str(int(r.N)), r.paper_N, lambda v: str(int(v))),
                  _beside(sci(r.S), r.paper_S, sci), _beside(sci(r.eps_ub_m), r.paper_eps_ub_m, sci), f"{r.cost:.4f}", spread,
                  r.at_bound or "no")
    return table


def table_ii_markdown(t: pd.DataFrame) -> str:
    return _table_ii(t).markdown()


def table_ii_latex(t: pd.DataFrame) -> str:
    return _table_ii(t).latex()
