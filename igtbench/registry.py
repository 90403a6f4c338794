"""One registry pattern for everything that can be plugged in: controllers, metrics, QP solvers
and stages.

A :class:`Registry` holds named entries in registration order. An entry is added with
:meth:`Registry.register` (by the module that defines it, or by a plug-in file passed with
``--plugin FILE.py``, which may register entries of any kind), read with :meth:`Registry.get`
(an unknown name is a one-line :class:`~igtbench.config.ConfigError` listing the known ones) and
iterated with :meth:`Registry.names`, :meth:`Registry.values` or ``for entry in registry``.

An installed package adds entries through an entry-point group (``igtbench.controllers``,
``igtbench.metrics``, ``igtbench.solvers``, ``igtbench.stages``), loaded on a registry's first
read: each entry point names an entry, a list of them, a function returning either, or a module
that registers its entries when imported. Code above a registry can add a *loader* too
(:meth:`Registry.add_loader`), run once before the first read, so that a low module never names
the modules above it that fill it.

This module sits at the bottom of the package: it imports nothing of igtbench but the config's
error type.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from importlib.metadata import entry_points
from types import ModuleType
from typing import Generic, TypeVar

from igtbench.config import ConfigError

T = TypeVar("T")

PLUGIN_HINT = "a plug-in: --plugin FILE.py"


class Registry(Generic[T]):
    """Named entries of one kind (``kind``: the word in messages, "metric"), in registration
    order. ``name_of`` reads an entry's name, ``check`` (optional) refuses a bad entry with a
    :class:`ConfigError`, ``group`` is the entry-point group read on first use."""

    def __init__(self, kind: str, entry_type: type[T], name_of: Callable[[T], str], group: str | None = None,
                 check: Callable[[T], None] | None = None, hint: str = PLUGIN_HINT) -> None:
        self.kind, self.entry_type, self.group, self.hint = kind, entry_type, group, hint
        self._name_of, self._check = name_of, check
        self._entries: dict[str, T] = {}
        self._loaders: list[Callable[[], None]] = []
        self._loaded = False
        REGISTRIES.append(self)

    # ------------------------------------------------------------------ writing

    def register(self, entry: T, replace: bool = False) -> T:
        """Add ``entry`` (checked first); a second entry of the same name is an error unless
        ``replace`` or it is the same entry. Returns ``entry``, so that a module can write
        ``NAME = registry.register(Entry(...))``."""
        if not isinstance(entry, self.entry_type):
            raise ConfigError(f"expected a {self.entry_type.__name__}, got {type(entry).__name__}")
        if self._check is not None:
            self._check(entry)
        name = self._name_of(entry)
        old = self._entries.get(name)
        if old is not None and old is not entry and old != entry and not replace:
            raise ConfigError(f"{self.kind} '{name}' is registered twice")
        self._entries[name] = entry
        return entry

    def unregister(self, name: str) -> None:
        """Remove ``name`` (a plug-in that failed half-way takes back what it registered)."""
        self._entries.pop(name, None)

    def state(self) -> dict[str, T]:
        """A copy of the entries (tests put it back with :meth:`restore`)."""
        return dict(self._entries)

    def restore(self, state: dict[str, T]) -> None:
        """The entries as :meth:`state` returned them."""
        self._entries.clear()
        self._entries.update(state)

    def add_loader(self, loader: Callable[[], None]) -> None:
        """Run ``loader`` once before the first read (or at once if the registry was read already)."""
        self._loaders.append(loader)
        if self._loaded:
            loader()

    # ------------------------------------------------------------------ reading

    def _load(self) -> None:
        if self._loaded:
            return
        self._loaded = True
        for loader in self._loaders:
            loader()
        if self.group:
            self._load_entry_points(self.group)

    def _load_entry_points(self, group: str) -> None:
        for ep in entry_points(group=group):
            try:
                obj = ep.load()
            except Exception as exc:  # a broken third-party package must not hide the others
                raise ConfigError(f"entry point {ep.name} ({ep.value}) of {group}: {exc}") from None
            if isinstance(obj, ModuleType):
                continue  # importing it registered its entries
            if callable(obj) and not isinstance(obj, self.entry_type):
                obj = obj()
            for entry in obj if isinstance(obj, list | tuple) else [obj]:
                if not isinstance(entry, self.entry_type):
                    raise ConfigError(f"entry point {ep.name} of {group}: expected a {self.entry_type.__name__}")
                self.register(entry)

    def names(self) -> tuple[str, ...]:
        """Every registered name, in registration order."""
        self._load()
        return tuple(self._entries)

    def values(self) -> tuple[T, ...]:
        """Every registered entry, in registration order."""
        self._load()
        return tuple(self._entries.values())

    def __iter__(self) -> Iterator[T]:
        return iter(self.values())

    def __len__(self) -> int:
        return len(self.names())

    def __getitem__(self, name: str) -> T:
        return self.get(name)

    def items(self) -> tuple[tuple[str, T], ...]:
        """(name, entry) pairs, in registration order."""
        self._load()
        return tuple(self._entries.items())

    def __contains__(self, name: object) -> bool:
        self._load()
        return name in self._entries

    def get(self, name: str) -> T:
        """The entry ``name``; an unknown name is one line naming the known ones."""
        self._load()
        if name not in self._entries:
            raise ConfigError(f"unknown {self.kind} '{name}' (choose {', '.join(self._entries)}; {self.hint})")
        return self._entries[name]

    def find(self, name: str) -> T | None:
        """The entry ``name``, None if there is none."""
        self._load()
        return self._entries.get(name)


REGISTRIES: list[Registry] = []  # every registry, so a failed plug-in can take back its entries


def snapshot() -> list[set[str]]:
    """The names in every registry now (what a plug-in file adds is told apart by it)."""
    return [set(r._entries) for r in REGISTRIES]


def added_since(before: list[set[str]]) -> list[tuple[Registry, str]]:
    """The (registry, name) pairs registered since :func:`snapshot` returned ``before``."""
    out: list[tuple[Registry, str]] = []
    for k, reg in enumerate(REGISTRIES):
        old = before[k] if k < len(before) else set()
        out += [(reg, name) for name in reg._entries if name not in old]
    return out
