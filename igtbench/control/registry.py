"""The named controllers: one entry per controller, built in or plugged in.

An entry (:class:`ControllerEntry`) holds everything the stages need of a controller: its name,
its label in the tables, how to build it, its parameter model and default parameters (the paper's
Table II for the two MPCs), and, for an MPC, its point selection (which Fig. 5 replays). A
controller registered here appears in ``evaluate``, ``tune``, ``study``, ``ablate``, ``report``,
``teleop`` and every table without other edits.

The entries live in :data:`CONTROLLERS`, a :class:`igtbench.registry.Registry` like those of the
metrics, the QP solvers and the stages. Plug-ins: a Python file that calls :func:`register`
(``--plugin FILE.py`` on every command that takes a controller; the file may register metrics,
solvers and stages too), or an installed package that names a :class:`ControllerEntry` (or a
function returning one, or a list of them) in the entry-point group ``igtbench.controllers``.
"""

from __future__ import annotations

import hashlib
import importlib.util
import re
import sys
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypedDict

import numpy as np
from pydantic import BaseModel

from igtbench.config import ConfigError, load_model, validated
from igtbench.control.controllers import (
    BaselineController,
    Controller,
    ControllerParams,
    PredictiveController,
)
from igtbench.control.params import PointSelection
from igtbench.model.world import World
from igtbench.registry import Registry, added_since, snapshot

ENTRY_POINT_GROUP = "igtbench.controllers"


@dataclass(frozen=True)
class ControllerEntry:
    """One controller: ``build(world, params)`` returns a :class:`Controller`."""

    name: str
    label: str  # its short name in the tables ("Base", "New")
    build: Callable[[World, Any], Controller]
    params_model: type[BaseModel] = ControllerParams
    defaults: Mapping[str, Any] = field(default_factory=dict)  # its default parameters
    # An MPC's point selection (Fig. 5 replays it; a plug-in may give its name); None: its build
    # class's ``default_points``, or no point model.
    points: PointSelection | None = None
    description: str = ""

    def __post_init__(self) -> None:
        own = getattr(self.build, "default_points", None)
        given = self.points
        try:
            chosen = PointSelection.parse(given) if given is not None else own
        except ValueError as exc:
            raise ConfigError(f"controller '{self.name}': {exc}") from None
        if own is not None and chosen != own:
            raise ConfigError(f"controller '{self.name}': points '{chosen}' differ from its class's '{own}' "
                              "(Fig. 5 would replay another point model than the one it runs)")
        object.__setattr__(self, "points", chosen)

    def point_selection(self, params: Any) -> PointSelection | None:
        """The selection a run with ``params`` uses: the parameters' ``points``, else the entry's."""
        chosen: PointSelection | None = getattr(params, "points", None) or self.points
        return chosen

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


_PLUGIN_FILES: list[str] = []  # loaded by path, in order (workers load them again)


_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}")  # as the run folders' names (igtbench.folder.check_name)
MAX_LABEL_CHARS = 32


def _check_entry(entry: ControllerEntry) -> None:
    """Everything of an entry that can be checked without a world: an ASCII name of 1-64 letters,
    digits, '_' or '-' (it names checkpoint files), a one-line label that no other controller
    has, a pydantic parameter model whose defaults validate, and a callable build."""
    name = entry.name
    if not isinstance(name, str) or not _NAME.fullmatch(name) or "__" in name:
        raise ConfigError(f"controller name {name!r}: use 1-64 ASCII letters, digits, '_' and '-', starting with a "
                          "letter or digit, without '__'")
    label = entry.label
    if not isinstance(label, str) or not label.strip() or not label.isprintable() or len(label) > MAX_LABEL_CHARS:
        raise ConfigError(f"controller '{name}': label {label!r}: expected 1-{MAX_LABEL_CHARS} printable characters "
                          "on one line (it names a row of the tables)")
    clash = [e.name for e in CONTROLLERS.state().values() if e.label == label and e.name != name]
    if clash:
        raise ConfigError(f"controller '{name}': its label '{label}' is the label of '{clash[0]}' "
                          "(labels name the rows of the tables)")
    if not (isinstance(entry.params_model, type) and issubclass(entry.params_model, BaseModel)):
        raise ConfigError(f"controller '{name}': params_model must be a pydantic model class, got {entry.params_model!r}")
    if not callable(entry.build):
        raise ConfigError(f"controller '{name}': build must be callable")
    try:
        entry.params_with({})
    except Exception as exc:  # noqa: BLE001 (a plug-in's validator may raise anything)
        raise ConfigError(f"controller '{name}': its defaults are not valid parameters "
                          f"({_one_line(exc)})") from None


def _one_line(exc: BaseException) -> str:
    """An exception as one line: its type and its message with line breaks folded."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


CONTROLLERS: Registry[ControllerEntry] = Registry("controller", ControllerEntry, lambda e: e.name,
                                                  group=ENTRY_POINT_GROUP, check=_check_entry)


def register(entry: ControllerEntry, replace: bool = False) -> ControllerEntry:
    """Add ``entry`` (checked by :func:`_check_entry`); a second entry of the same name is an
    error unless ``replace``."""
    return CONTROLLERS.register(entry, replace)


register(ControllerEntry(
    "baseline", "Base", BaselineController, defaults={"N": 16, "S": 1.1e5, "eps_ub": 0.12},
    description="the paper's baseline: one current closest point per convex hull"))
register(ControllerEntry(
    "predictive", "New", PredictiveController, defaults={"N": 16, "S": 1.8e5, "eps_ub": 5.2e-3},
    description="the paper's new controller (Alg. 1-3): per link, the current and the predicted future closest point"))
BUILT_IN = ("baseline", "predictive")  # the paper's two, in its order


_PLUGIN_IMPORTS: dict[str, str] = {}  # module name -> file: what the plug-ins imported from outside the installed packages
_PLUGIN_ENTRIES: dict[str, str] = {}  # controller name -> the plug-in file that registered it


def _installed_roots() -> tuple[Path, ...]:
    """Where installed code lives (the standard library, site-packages) and this package: a
    module there is versioned by the manifest's package versions, not by a digest."""
    import sysconfig

    roots = {Path(sysconfig.get_paths()[k]).resolve() for k in ("stdlib", "platstdlib", "purelib", "platlib")}
    roots |= {Path(sys.prefix).resolve(), Path(sys.base_prefix).resolve(), Path(__file__).resolve().parents[1]}
    return tuple(roots)


def _record_imports(before: set[str]) -> None:
    """Remember the modules imported since ``before`` whose files lie outside the installed code."""
    roots = _installed_roots()
    for name in sorted(set(sys.modules) - before):
        file = getattr(sys.modules.get(name), "__file__", None)
        if not file or name.startswith("igtbench_plugin_"):
            continue
        path = Path(file).resolve()
        if path.is_file() and not any(path.is_relative_to(r) for r in roots):
            _PLUGIN_IMPORTS[name] = str(path)


def load_plugins(paths: Iterable[str | Path]) -> None:
    """Import each plug-in file once (it registers its controllers, and any metrics, QP solvers or
    stages it offers); a missing or broken file is a one-line :class:`ConfigError`, whatever it
    raised at import (``SystemExit`` and ``KeyboardInterrupt`` included: nothing has run yet),
    and what it registered before it failed is taken back."""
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
        before_modules, before_entries = set(sys.modules), snapshot()
        try:
            spec.loader.exec_module(module)
        except BaseException as exc:  # noqa: BLE001 (a plug-in may raise anything, SystemExit included)
            _PLUGIN_FILES.remove(str(path))
            del sys.modules[module_name]
            for reg, name in added_since(before_entries):
                reg.unregister(name)
            if isinstance(exc, ConfigError):
                raise ConfigError(f"--plugin {raw}: {exc}") from None
            if isinstance(exc, SystemExit | KeyboardInterrupt):
                raise ConfigError(f"--plugin {raw}: raised {type(exc).__name__}({exc}) at import; nothing ran") from None
            raise ConfigError(f"--plugin {raw}: {_one_line(exc)}") from None
        _record_imports(before_modules)
        for reg, name in added_since(before_entries):
            if reg is CONTROLLERS:
                _PLUGIN_ENTRIES[name] = str(path)


def plugin_files() -> tuple[str, ...]:
    """The plug-in files loaded so far (a task carries them, so a worker loads them too)."""
    return tuple(_PLUGIN_FILES)


def _labels(paths: list[str]) -> dict[str, str]:
    """Each path by its file name, or, where two share a name, by as many of its last parts as
    tell them apart (``a/p.py``, ``b/p.py``): keys of the spec that do not depend on the working folder."""
    out: dict[str, str] = {}
    for p in paths:
        parts = Path(p).parts
        for n in range(1, len(parts) + 1):
            label = "/".join(parts[-n:])
            if sum(1 for q in paths if "/".join(Path(q).parts[-n:]) == label) == 1:
                break
        out[p] = label
    return out


def _sha256(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def plugin_digests() -> dict[str, str]:
    """The sha256 of every loaded plug-in file, by file name (by its last path parts where two
    share a name): part of a run's spec, so that a resume refuses a plug-in whose code changed
    (its results would mix two versions)."""
    return {label: _sha256(p) for p, label in _labels(_PLUGIN_FILES).items()}


def plugin_import_digests() -> dict[str, str]:
    """The sha256 of every module the plug-ins imported from outside the installed packages, by
    module name: an edited helper module is a changed spec too."""
    return {name: _sha256(file) for name, file in sorted(_PLUGIN_IMPORTS.items())}


class PluginDigests(TypedDict, total=False):
    """What a stage's spec holds of the loaded plug-ins: their digests, and those of the modules
    they imported (a spec without plug-ins holds neither)."""

    plugins_sha256: dict[str, str]
    plugin_imports_sha256: dict[str, str]


def add_plugin_digests(spec: PluginDigests) -> None:
    """Add the loaded plug-ins' digests to ``spec``, after its other keys (nothing when no
    plug-in is loaded)."""
    digests = plugin_digests()
    if not digests:
        return
    spec["plugins_sha256"] = digests
    imports = plugin_import_digests()
    if imports:
        spec["plugin_imports_sha256"] = imports


def is_plugin(name: str) -> bool:
    """Whether controller ``name`` came from a ``--plugin`` file."""
    return name in _PLUGIN_ENTRIES


def check_plugin_build(name: str, world: World, params: Any) -> None:
    """Before any work: a plug-in controller builds on ``world`` with ``params`` and its first
    step, at the start pose with the stick at rest, returns a finite input of the right shape;
    else one line naming the controller and its file. (Built-in controllers are not tried.)"""
    if not is_plugin(name):
        return
    where = f"controller '{name}' (--plugin {Path(_PLUGIN_ENTRIES[name]).name})"
    nj = world.robot.n_joints
    try:
        ctrl = entry(name).build(world, params)
        if not isinstance(ctrl, Controller):
            raise TypeError(f"build returned a {type(ctrl).__name__}, not a Controller")
        ctrl.reset()
        zero = np.zeros(nj)
        u = np.asarray(ctrl.step(world.scenario.start_q.astype(float), zero, zero, zero).u, dtype=float)
        ctrl.reset()
    except Exception as exc:  # noqa: BLE001 (a plug-in may raise anything)
        raise ConfigError(f"{where}: the trial build and step failed ({_one_line(exc)})") from None
    if u.shape != (nj,) or not np.isfinite(u).all():
        raise ConfigError(f"{where}: its first step returned u = {u.tolist()}, not {nj} finite numbers")


def names() -> tuple[str, ...]:
    """Every registered controller: the paper's two first, then the others in registration order."""
    return CONTROLLERS.names()


def entry(name: str) -> ControllerEntry:
    """The entry of ``name``; an unknown name is a one-line :class:`ConfigError` listing the known."""
    return CONTROLLERS.get(name)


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
