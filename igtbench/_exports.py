"""Lazy re-exports for the subpackages' ``__init__`` (PEP 562).

``igtbench.experiments.run_evaluation`` imports ``igtbench.experiments.evaluation`` on first
use, so a worker that imports one module of a subpackage does not pay for the others (pandas,
scikit-optimize, matplotlib).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_exports(package: str, offers: dict[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``: ``offers`` maps each name to its module."""

    def __getattr__(name: str) -> Any:
        if name in offers:
            return getattr(importlib.import_module(f"{package}.{offers[name]}"), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(offers)

    return __getattr__, __dir__
