"""The named controllers: one entry per controller, built in or plugged in.

An entry (:class:`ControllerEntry`) holds everything the stages need of a controller: its name,
its label in the tables, how to build it, its parameter model and default parameters (the paper's
Table II for the two MPCs), and, for an MPC, its point selection (which Fig. 5 replays). A
controller registered here appears in ``evaluate``, ``tune``, ``study``, ``ablate``, ``report``,
``teleop`` and every table without other edits.

Plug-ins: a Python file that calls :func:`register` (``--plugin FILE.py`` on every command that
takes a controller), or an installed package that names a :class:`ControllerEntry` (or a
function returning one, or a list of them) in the entry-point group ``igtbench.controllers``.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from igtbench.control.controllers import (
    BaselineController,
    Controller,
    ControllerParams,
    PredictiveController,
)
from igtbench.control.params import PointSelectionName
from igtbench.model.config import ConfigError, load_model, validated
from igtbench.model.world import World

ENTRY_POINT_GROUP = "igtbench.controllers"


@dataclass(frozen=True)
class ControllerEntry:
    """One controller: ``build(world, params)`` returns a :class:`Controller`."""

    name: str
    label: str  # its short name in the tables ("Base", "New")
    build: Callable[[World, Any], Controller]
    params_model: type[BaseModel] = ControllerParams
    defaults: Mapping[str, Any] = field(default_factory=dict)  # its default parameters
    points: PointSelectionName | None = None  # an MPC's point selection (Fig. 5 replays it); None: no point model
    description: str = ""

    @property
    def tunable(self) -> bool:
        """Whether Table II's search over N, S and eps_ub applies (an MPC's parameters)."""
        return issubclass(self.params_model, ControllerParams)

    def params(self, path: Path | str | None = None, **overrides: object) -> Any:
        """The defaults, then what a YAML file sets, then command-line overrides (a file that sets
        only N keeps the controller's own S and eps_ub); a bad value is a one-line
        :class:`ConfigError` naming the file or the option."""
        base = dict(self.defaults)
        if path:
            base |= load_model(self.params_model, path).model_dump(exclude_unset=True)
        given = {k: v for k, v in overrides.items() if v is not None}
        options = {k: "--" + k.replace("_", "-") for k in given}
        return validated(self.params_model, base | given, str(path) if path else f"{self.name} parameters", options)

    def params_from(self, values: Mapping[str, Any], source: str) -> Any:
        """Parameters from a mapping (a stored spec's complete set), validated."""
        return validated(self.params_model, dict(values), source)

    def params_with(self, values: Mapping[str, Any]) -> Any:
        """The defaults with ``values`` on top, validated (pydantic's error on a bad value)."""
        return self.params_model.model_validate(dict(self.defaults) | dict(values))


_ENTRIES: dict[str, ControllerEntry] = {}
_PLUGIN_FILES: list[str] = []  # loaded by path, in order (workers load them again)
_entry_points_loaded = False


def register(entry: ControllerEntry, replace: bool = False) -> ControllerEntry:
    """Add ``entry``; a second entry of the same name is an error unless ``replace``."""
    if not entry.name.replace("_", "").replace("-", "").isalnum() or "__" in entry.name:
        raise ConfigError(f"controller name '{entry.name}': use letters, digits, '_' and '-' only")
    if entry.name in _ENTRIES and not replace and _ENTRIES[entry.name] is not entry:
        raise ConfigError(f"controller '{entry.name}' is registered twice")
    clash = [e.name for e in _ENTRIES.values() if e.label == entry.label and e.name != entry.name]
    if clash:
        raise ConfigError(f"controller '{entry.name}': its label '{entry.label}' is the label of '{clash[0]}' "
                          "(labels name the rows of the tables)")
    _ENTRIES[entry.name] = entry
    return entry


register(ControllerEntry(
    "baseline", "Base", BaselineController, defaults={"N": 16, "S": 1.1e5, "eps_ub": 0.12}, points="hull_current",
    description="the paper's baseline: one current closest point per convex hull"))
register(ControllerEntry(
    "predictive", "New", PredictiveController, defaults={"N": 16, "S": 1.8e5, "eps_ub": 5.2e-3},
    points="link_current_future",
    description="the paper's new controller (Alg. 1-3): per link, the current and the predicted future closest point"))
BUILT_IN = ("baseline", "predictive")  # the paper's two, in its order


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            obj = ep.load()
        except Exception as exc:  # a broken third-party package must not hide the others
            raise ConfigError(f"entry point {ep.name} ({ep.value}) of {ENTRY_POINT_GROUP}: {exc}") from None
        obj = obj() if callable(obj) and not isinstance(obj, ControllerEntry) else obj
        for entry in obj if isinstance(obj, list | tuple) else [obj]:
            if not isinstance(entry, ControllerEntry):
                raise ConfigError(f"entry point {ep.name} of {ENTRY_POINT_GROUP}: expected a ControllerEntry")
            register(entry)


def load_plugins(paths: Iterable[str | Path]) -> None:
    """Import each plug-in file once (it registers its controllers); a missing or broken file is
    a one-line :class:`ConfigError`."""
    for raw in paths:
        path = Path(raw).resolve()
        if str(path) in _PLUGIN_FILES:
            continue
        if not path.is_file():
            raise ConfigError(f"--plugin {raw}: file not found")
        module_name = "igtbench_plugin_" + hashlib.sha256(str(path).encode()).hexdigest()[:12]
        spec = importlib.util.spec_from_file_location(module_name, path)
        if spec is None or spec.loader is None:
            raise ConfigError(f"--plugin {raw}: not a Python file")
        module = importlib.util.module_from_spec(spec)
        sys.modules[module_name] = module
        _PLUGIN_FILES.append(str(path))
        try:
            spec.loader.exec_module(module)
        except ConfigError:
            raise
        except Exception as exc:
            _PLUGIN_FILES.remove(str(path))
            del sys.modules[module_name]
            raise ConfigError(f"--plugin {raw}: {type(exc).__name__}: {exc}") from None


def plugin_files() -> tuple[str, ...]:
    """The plug-in files loaded so far (a task carries them, so a worker loads them too)."""
    return tuple(_PLUGIN_FILES)


def plugin_digests() -> dict[str, str]:
    """The sha256 of every loaded plug-in file, by file name: part of a run's spec, so that a
    resume refuses a plug-in whose code changed (its results would mix two versions)."""
    return {Path(p).name: hashlib.sha256(Path(p).read_bytes()).hexdigest() for p in _PLUGIN_FILES}


def with_plugins(spec: dict[str, Any]) -> dict[str, Any]:
    """``spec`` with the loaded plug-ins' digests (unchanged when none is loaded)."""
    digests = plugin_digests()
    return spec | {"plugins_sha256": digests} if digests else spec


def names() -> tuple[str, ...]:
    """Every registered controller: the paper's two first, then the others in registration order."""
    _load_entry_points()
    return tuple(_ENTRIES)


def entry(name: str) -> ControllerEntry:
    """The entry of ``name``; an unknown name is a one-line :class:`ConfigError` listing the known."""
    _load_entry_points()
    if name not in _ENTRIES:
        raise ConfigError(f"unknown controller '{name}' (choose {', '.join(_ENTRIES)}; a plug-in: --plugin FILE.py)")
    return _ENTRIES[name]


def check_names(given: Iterable[str], option: str) -> list[str]:
    """``given`` as a list of known, distinct controller names; else a one-line error naming ``option``."""
    out: list[str] = []
    for name in given:
        if name in out:
            raise ConfigError(f"{option}: controller '{name}' given twice")
        try:
            entry(name)
        except ConfigError as exc:
            raise ConfigError(f"{option}: {exc}") from None
        out.append(name)
    return out


def make_controller(name: str, world: World, params: Any) -> Controller:
    """The controller ``name`` on ``world`` with ``params`` (its entry's parameter model)."""
    return entry(name).build(world, params)


def load_params(path: Path | str | None, controller: str, **overrides: object) -> Any:
    """``controller``'s parameters from ``path`` (or its defaults), with overrides."""
    return entry(controller).params(path, **overrides)
