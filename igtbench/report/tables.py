"""One writer for every table: Markdown and LaTeX from the same rows.

A :class:`Table` holds its header and its cells as text (each producer formats its numbers with
:func:`number` or :func:`sci`), so the Markdown of a results README and the LaTeX of a paper
come from one place and cannot disagree.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field


def number(v: float | int | None) -> str:
    """Two significant digits in plain notation for 0.01 <= |v| < 1000, else scientific; blank
    for a missing value."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if v == 0.0:
        return "0"
    return f"{v:.2g}" if 1e-2 <= abs(v) < 1e3 else f"{v:.2e}"


def distinct(values: Sequence[float]) -> dict[float, str]:
    """Each value in the fewest significant digits (at least 3, ``g`` style) that keep distinct
    values distinct: margins of 0.01 and 0.0100000001 print as 0.01 and 0.0100000001."""
    unique = sorted(set(values))
    for digits in range(3, 18):
        shown = {v: f"{v:.{digits}g}" for v in unique}
        if len(set(shown.values())) == len(unique):
            return shown
    return {v: repr(v) for v in unique}


def sci(v: float) -> str:
    """Scientific notation with two significant digits where it reads better (Table II)."""
    if v == 0.0:
        return "0"
    v = float(v)
    return f"{v:.2g}" if 1e-2 <= abs(v) < 1e3 else f"{v:.1e}"


_LATEX_SPECIAL = re.compile(r"([%&#_])")


def latex_text(cell: str) -> str:
    """A Markdown cell as LaTeX text: ``*x*`` and ``**x**`` dropped to plain, specials escaped
    (cells that already hold LaTeX, e.g. ``$d_{ob}$``, pass unchanged)."""
    if "$" in cell or "\\" in cell:
        return cell
    return _LATEX_SPECIAL.sub(r"\\\1", cell.replace("**", "").replace("*", ""))


@dataclass
class Table:
    """A table's header and rows as text; ``latex_header`` overrides the header in LaTeX."""

    header: Sequence[str]
    rows: list[list[str]] = field(default_factory=list)
    title: str | None = None  # Markdown: a bold line above the table
    caption: str | None = None  # LaTeX caption
    latex_header: Sequence[str] | None = None
    align: str = "l"  # LaTeX column alignment of every column after the first

    def add(self, *cells: object) -> None:
        self.rows.append([str(c) for c in cells])

    def markdown(self) -> str:
        lines = [f"**{self.title}**", ""] if self.title else []
        lines += ["| " + " | ".join(self.header) + " |", "|" + "---|" * len(self.header)]
        lines += ["| " + " | ".join(r) + " |" for r in self.rows]
        return "\n".join(lines) + "\n"

    def latex(self) -> str:
        header = self.latex_header or [latex_text(h) for h in self.header]
        lines = ["\\begin{table}[htbp]"]
        if self.caption:
            lines.append(f"\\caption{{{self.caption}}}")
        lines += ["\\centering", "\\begin{tabular}{l|" + self.align * (len(header) - 1) + "}",
                  " & ".join(header) + " \\\\ \\hline"]
        lines += [" & ".join(latex_text(c) for c in r) + " \\\\" for r in self.rows]
        lines += ["\\end{tabular}", "\\end{table}"]
        return "\n".join(lines) + "\n"
