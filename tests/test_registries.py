"""One registry pattern for controllers, metrics, QP solvers and stages: registration, one-line
errors, entry points, plug-in files, and the lists and tables derived from the registries (a
seventh metric reaches every table without another edit)."""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np
import pandas as pd
import pytest
from test_metrics import make_traj

import igtbench
import igtbench.registry as generic
from igtbench.config import ConfigError
from igtbench.control import registry as controllers
from igtbench.control.problem import MPCParams
from igtbench.control.solvers import QP_SOLVER_REGISTRY, QPSolverEntry, register_solver, step_solvers
from igtbench.experiments.metrics import (
    METRICS,
    REGISTRY,
    Metric,
    load_metrics_config,
    metric_names,
    register_metric,
    trajectory_metrics,
    weighted_cost,
)
from igtbench.folder import STAGES, stages
from igtbench.registry import Registry

PACKAGE = Path(igtbench.__file__).parent


@dataclass(frozen=True)
class Widget:
    name: str
    size: int = 1


@pytest.fixture
def widgets():
    reg: Registry[Widget] = Registry("widget", Widget, lambda w: w.name, group="igtbench.widgets")
    yield reg
    generic.REGISTRIES.remove(reg)


# --------------------------------------------------------------------------- the pattern


def test_register_iterate_and_look_up(widgets: Registry[Widget]):
    a, b = widgets.register(Widget("a")), widgets.register(Widget("b"))
    assert widgets.names() == ("a", "b") and list(widgets) == [a, b] and widgets.values() == (a, b)
    assert "a" in widgets and "c" not in widgets and widgets["b"] is b and widgets.find("c") is None
    assert widgets.items() == (("a", a), ("b", b)) and len(widgets) == 2
    widgets.register(Widget("a"))  # the same entry again: no error
    with pytest.raises(ConfigError, match=r"^widget 'a' is registered twice$"):
        widgets.register(Widget("a", size=2))
    widgets.register(Widget("a", size=2), replace=True)
    assert widgets["a"].size == 2
    with pytest.raises(ConfigError, match=r"^expected a Widget, got str$"):
        widgets.register("a")  # type: ignore[arg-type]


def test_unknown_name_is_one_line_naming_the_known(widgets: Registry[Widget]):
    widgets.register(Widget("a"))
    widgets.register(Widget("b"))
    with pytest.raises(ConfigError) as err:
        widgets.get("c")
    assert str(err.value) == "unknown widget 'c' (choose a, b; a plug-in: --plugin FILE.py)"


def test_entry_points_and_loaders_run_once_before_the_first_read(widgets: Registry[Widget], monkeypatch):
    calls: list[str] = []

    class EntryPoint:
        def __init__(self, name: str, obj: object) -> None:
            self.name, self.value, self.obj = name, f"pkg:{name}", obj

        def load(self) -> object:
            return self.obj

    module = ModuleType("pkg.widgets")  # a module whose import registered its entries
    found = [EntryPoint("one", Widget("one")), EntryPoint("many", [Widget("two"), Widget("three")]),
             EntryPoint("made", lambda: Widget("four")), EntryPoint("module", module)]
    monkeypatch.setattr(generic, "entry_points", lambda group: found if group == "igtbench.widgets" else [])
    widgets.add_loader(lambda: calls.append("loader") or widgets.register(Widget("zero")))
    assert calls == []
    assert widgets.names() == ("zero", "one", "two", "three", "four")
    widgets.names()
    assert calls == ["loader"]


def test_a_broken_entry_point_is_one_line(widgets: Registry[Widget], monkeypatch):
    class Broken:
        name, value = "bad", "pkg:BAD"

        def load(self) -> object:
            raise ImportError("no module named pkg")

    monkeypatch.setattr(generic, "entry_points", lambda group: [Broken()])
    with pytest.raises(ConfigError, match=r"^entry point bad \(pkg:BAD\) of igtbench.widgets: no module named pkg$"):
        widgets.names()


def test_the_four_kinds_share_the_pattern():
    from igtbench.control.registry import CONTROLLERS

    for reg in (CONTROLLERS, REGISTRY, QP_SOLVER_REGISTRY, STAGES):
        assert isinstance(reg, Registry)
    assert {r.group for r in generic.REGISTRIES} >= {"igtbench.controllers", "igtbench.metrics", "igtbench.solvers",
                                                     "igtbench.stages"}
    with pytest.raises(ConfigError, match=r"^unknown metric 'nope' \(choose d_ob_m, t_ob_pct, .*--plugin"):
        REGISTRY.get("nope")


# --------------------------------------------------------------------------- metrics


def _peak_speed(traj, limit_rad_s: float) -> float:
    return float(np.mean(np.abs(traj.u).max(axis=1) > limit_rad_s) * 100.0)


@pytest.fixture
def seventh():
    """A seventh metric with a parameter of its own, registered for one test."""
    state = REGISTRY.state()
    metric = register_metric(Metric("fast_pct", "f_ast", "%", False, 0.1, 50.0, _peak_speed,
                                    "share of samples with a joint faster than a limit", r"\%",
                                    parameters={"limit_rad_s": 0.2}))
    yield metric
    REGISTRY.restore(state)


def test_table_i_keeps_its_six_metrics_in_order():
    table_i = REGISTRY.values()[:6]
    assert tuple(m.name for m in table_i) == ("d_ob_m", "t_ob_pct", "f_ps_rad", "f_vs_rad_s2", "f_vt_rad_s", "t_c_ms")
    assert [(m.weight, m.scale) for m in table_i] == [(0.2, 0.1), (0.1, None), (0.2, 0.05), (0.25, 0.01), (0.2, 0.5),
                                                      (0.05, 10.0)]
    assert [m.name for m in table_i if m.parameters] == ["t_ob_pct"]  # only t_ob needs d_min
    assert [m.name for m in table_i if not m.repeatable] == ["t_c_ms"]


def test_each_metric_gets_the_parameters_it_declares(seventh: Metric):
    u = np.zeros((7, 3))
    u[:3, 0] = 0.3  # 3 of 7 samples at 0.3 rad/s
    traj = make_traj(u=u)
    assert metric_names() == (*METRICS, "fast_pct")
    assert trajectory_metrics(traj)["fast_pct"] == pytest.approx(300 / 7)  # its default limit, 0.2
    assert trajectory_metrics(traj, limit_rad_s=0.5)["fast_pct"] == 0.0
    assert trajectory_metrics(traj, 0.6)["t_ob_pct"] == 100.0  # d_min_m reaches t_ob only


def test_a_seventh_metric_reaches_the_cost_and_every_table(seventh: Metric):
    from igtbench.experiments.ablation import ablation_table
    from igtbench.experiments.factorial import factorial_tests, main_table
    from igtbench.experiments.stats import paired_tests, table_iii

    cfg = load_metrics_config()
    assert cfg.weights["fast_pct"] == 0.1 and cfg.scales["fast_pct"] == 50.0
    run = dict.fromkeys(metric_names(), 0.0) | {"t_ob_pct": 100.0, "collided": False}
    assert weighted_cost(run | {"fast_pct": 50.0}, cfg) == pytest.approx(0.1)
    rng = np.random.default_rng(0)
    rows = [{"controller": c, "movement": m, **{k: float(rng.random()) for k in metric_names()},
             "collided": False, "qp_failures": 0, "qp_fallbacks": 0, "min_distance_m": 0.1, "point_switches": 0}
            for c in ("baseline", "predictive") for m in range(6)]
    frame = pd.DataFrame(rows)
    assert "fast_pct" in table_iii(frame).columns
    assert "fast_pct" in set(paired_tests(frame).metric)
    runs = frame.assign(scene="s", variant=frame.controller, N=16, eps_ub_m=0.01, d_lb_m=0.01, qp_failure_episodes=0,
                        pe_half_cm=0.0)
    tests = factorial_tests(runs, "baseline")
    assert "fast_pct" in set(tests.endpoint)
    assert any("fast_pct" in c for c in main_table(tests, runs).header)
    assert "fast_pct" in ablation_table(runs).columns


def test_a_bad_metric_is_refused_in_one_line():
    with pytest.raises(ConfigError, match=r"^metric name 'collided': use .*letter"):
        register_metric(Metric("collided", "c", "", False, 1.0, 1.0, lambda t: 0.0, "a run column's name"))
    with pytest.raises(ConfigError, match=r"^metric 'neg': weight must be a finite number >= 0"):
        register_metric(Metric("neg", "n", "", False, -1.0, 1.0, lambda t: 0.0, ""))
    assert "collided" not in REGISTRY and "neg" not in REGISTRY


@pytest.fixture
def plugin_state(monkeypatch):
    """Plug-in files loaded in a test leave every registry as it was found."""
    monkeypatch.setattr(sys, "dont_write_bytecode", True)
    saved = ([r.state() for r in generic.REGISTRIES], list(controllers._PLUGIN_FILES), dict(controllers._PLUGIN_IMPORTS),
             set(sys.modules))
    yield
    for reg, state in zip(generic.REGISTRIES, saved[0], strict=False):
        reg.restore(state)
    controllers._PLUGIN_FILES[:] = saved[1]
    controllers._PLUGIN_IMPORTS.clear()
    controllers._PLUGIN_IMPORTS.update(saved[2])
    for name in set(sys.modules) - saved[3]:
        del sys.modules[name]


METRIC_PLUGIN = """
from igtbench.experiments.metrics import Metric, register_metric

register_metric(Metric("plug_pct", "p", "%", False, 0.0, 1.0, lambda t: 0.0, "a plug-in's metric"))
"""


def test_a_plugin_file_registers_a_metric(tmp_path: Path, plugin_state):
    path = tmp_path / "metric_plugin.py"
    path.write_text(METRIC_PLUGIN)
    controllers.load_plugins([path])
    assert "plug_pct" in metric_names() and "plug_pct" in trajectory_metrics(make_traj())


def test_a_plugin_that_fails_takes_back_its_metric(tmp_path: Path, plugin_state):
    path = tmp_path / "broken_plugin.py"
    path.write_text(METRIC_PLUGIN + "raise RuntimeError('half-way')\n")
    with pytest.raises(ConfigError, match=r"broken_plugin.py: RuntimeError: half-way$"):
        controllers.load_plugins([path])
    assert "plug_pct" not in metric_names()


# --------------------------------------------------------------------------- QP solvers


@pytest.fixture
def solver_state():
    state = QP_SOLVER_REGISTRY.state()
    yield
    QP_SOLVER_REGISTRY.restore(state)


def test_solver_lists_come_from_the_registry(solver_state):
    from igtbench.experiments.bench_qp import REFERENCE, available_solvers

    assert "hpipm" not in step_solvers() and "qpoases" in step_solvers()
    with pytest.raises(ValueError, match="solver must be one of qpoases, osqp"):
        MPCParams(solver="hpipm")
    shown = available_solvers()
    assert shown[0] == REFERENCE and set(shown) <= {e.name for e in QP_SOLVER_REGISTRY if e.compare}
    register_solver(QPSolverEntry("qpoases_again", "casadi", "qpoases", {"printLevel": "none"}, compare=True))
    assert available_solvers()[-1] == "qpoases_again" and "qpoases_again" in step_solvers()
    assert MPCParams(solver="qpoases_again").solver == "qpoases_again"


def test_an_ocp_solver_takes_the_qp_as_one_stage():
    entry = QP_SOLVER_REGISTRY["hpipm"]
    opts = entry.conic_options(40, 70)
    assert opts["nu"] == [40, 0] and opts["ng"] == [70, 0] and opts["hpipm"] == {"mode": "robust", "iter_max": 100}
    assert QP_SOLVER_REGISTRY["qpoases"].conic_options(40, 70) == QP_SOLVER_REGISTRY["qpoases"].options


def test_only_a_casadi_solver_may_be_a_fallback(solver_state):
    with pytest.raises(ConfigError, match="only a casadi solver may be a fallback"):
        register_solver(QPSolverEntry("dense_fb", "dense", "quadprog", fallback=True))


# --------------------------------------------------------------------------- stages


def _offered_kinds() -> set[str]:
    """The stage kinds the command line checks an --out folder for (check_out_dir(out, KIND))."""
    kinds: set[str] = set()
    for path in [*(PACKAGE / "cli").glob("*.py"), PACKAGE / "teleop" / "app.py"]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "check_out_dir" and len(node.args) > 1:
                kinds |= {c.value for c in ast.walk(node.args[1]) if isinstance(c, ast.Constant) and isinstance(c.value, str)}
    return kinds


def _declared_kinds() -> set[str]:
    """Every Stage("KIND", ...) declared in the package."""
    kinds: set[str] = set()
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and getattr(node.func, "id", None) == "Stage" and node.args
                    and isinstance(node.args[0], ast.Constant)):
                kinds.add(node.args[0].value)
    return kinds


def test_every_stage_the_cli_offers_is_registered():
    offered, declared = _offered_kinds(), _declared_kinds()
    assert offered >= {"evaluation", "family-evaluation", "study", "ablation", "tune", "reproduce", "simulate", "bench",
                       "human-study", "teleop"}, offered
    registered = {s.kind for s in stages()}
    assert offered <= registered, offered - registered
    assert declared <= registered, declared - registered


def test_a_program_without_the_cli_sees_every_stage():
    """A program that uses the library, not the command line, recognises every kind of folder."""
    import subprocess
    import sys

    script = ("import sys; from igtbench.folder import stages; kinds = sorted(s.kind for s in stages()); "
              "print('cli' if 'igtbench.cli' in sys.modules else 'no-cli', *kinds)")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True).stdout
    first, *kinds = out.split()
    assert first == "no-cli"
    assert set(kinds) >= _offered_kinds() | _declared_kinds()


def test_folder_imports_nothing_above_it():
    from test_layout import SHARED, import_graph

    source = (PACKAGE / "folder.py").read_text()
    assert "importlib" not in source
    assert import_graph()["igtbench.folder"] <= SHARED
    layers = ("model", "control", "sim", "report", "experiments", "teleop", "cli")
    assert not [s for s in layers if f"igtbench.{s}" in source]
