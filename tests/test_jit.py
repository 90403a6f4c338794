"""The compiled CasADi functions (:mod:`igtbench.control.jit`) against the interpreted ones.

Both paths are forced in one process: the compiled MPC step and point prediction must give the
interpreted path's numbers (to 1e-12; in practice bit for bit), and every way the compiler can be
missing or fail must leave the interpreted path in place. Small horizons keep compiling short.
"""

from __future__ import annotations

import logging
import threading
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from igtbench.config import ConfigError
from igtbench.control import jit
from igtbench.control.controllers import MPCController
from igtbench.control.registry import load_params, make_controller
from igtbench.model.world import World
from igtbench.sim.movements import generate_movements
from igtbench.sim.simulator import simulate

N_SMALL = 4


def _controller(world: World, name: str, enabled: bool) -> MPCController:
    with jit.forced(enabled):
        ctrl = make_controller(name, world, load_params(None, name, N=N_SMALL))
    assert isinstance(ctrl, MPCController)
    return ctrl


def _tiny() -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function("jit_test_tiny", [x], [ca.sin(x) * x[0] + ca.sqrt(ca.fabs(x[1]))])


@pytest.mark.parametrize("name", ["baseline", "predictive"])
def test_compiled_step_equals_interpreted(table_world: World, name: str) -> None:
    if jit.find_compiler() is None:
        pytest.skip("no C compiler")
    fast, plain = _controller(table_world, name, True), _controller(table_world, name, False)
    assert fast.core.compiled and fast.core.prediction.compiled
    assert not plain.core.compiled and not plain.core.prediction.compiled
    movement = generate_movements(1, 11).movements[0]
    a, b = simulate(table_world, fast, movement), simulate(table_world, plain, movement)
    assert a.steps == b.steps
    for field in ("q", "u", "point_distances_m", "distance_m"):
        np.testing.assert_allclose(getattr(a, field), getattr(b, field), rtol=0.0, atol=1e-12, err_msg=field)
    assert np.array_equal(a.success, b.success)


@pytest.mark.parametrize("setting", [None, "0"])
def test_interpreted_by_default_and_when_disabled(table_world: World, monkeypatch, caplog, setting) -> None:
    """Off unless IGTBENCH_JIT=1 (a compile costs more than most runs save), without a word."""
    if setting is None:
        monkeypatch.delenv(jit.ENV_JIT, raising=False)
    else:
        monkeypatch.setenv(jit.ENV_JIT, setting)
    monkeypatch.setattr(jit, "_noted", set())
    assert not jit.jit_requested()
    with caplog.at_level(logging.INFO, logger=jit.__name__):
        ctrl = make_controller("predictive", table_world, load_params(None, "predictive", N=N_SMALL))
        _, ok = jit.compiled(_tiny())
    assert isinstance(ctrl, MPCController)
    assert not ok and not ctrl.core.compiled and not ctrl.core.prediction.compiled
    assert not caplog.records


def test_bad_jit_setting_is_one_line(monkeypatch) -> None:
    monkeypatch.setenv(jit.ENV_JIT, "maybe")
    with pytest.raises(ConfigError, match=r"^IGTBENCH_JIT: must be 0 or 1, got 'maybe'$"):
        jit.compiled(_tiny())


def test_interpreted_without_a_compiler(monkeypatch, caplog) -> None:
    monkeypatch.setenv("CC", "no-such-compiler-anywhere")
    monkeypatch.setattr(jit, "_noted", set())
    f = _tiny()
    with jit.forced(True), caplog.at_level(logging.INFO, logger=jit.__name__):
        g, ok = jit.compiled(f)
        jit.compiled(f)  # noted once per process
    assert not ok and g is f
    assert [r.getMessage() for r in caplog.records] == ["CasADi functions run interpreted: no C compiler found"]


def test_interpreted_when_compiling_fails(monkeypatch, tmp_path: Path) -> None:
    if jit.find_compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv(jit.ENV_CACHE, str(tmp_path))
    monkeypatch.setattr(jit, "CFLAGS", ("-shared", "--no-such-flag"))
    f = _tiny()
    with jit.forced(True):
        g, ok = jit.compiled(f)
    assert not ok and g is f
    assert not list(tmp_path.glob("*.so"))


def test_cache_is_shared_and_concurrent_compiles_do_not_clash(monkeypatch, tmp_path: Path) -> None:
    if jit.find_compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv(jit.ENV_CACHE, str(tmp_path / "cache"))
    results: list[tuple[ca.Function, bool]] = []

    def build() -> None:
        results.append(jit.compiled(_tiny()))

    with jit.forced(True):
        threads = [threading.Thread(target=build) for _ in range(3)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        libraries = sorted((tmp_path / "cache").glob("*.so"))
        assert len(libraries) == 1 and not list((tmp_path / "cache").glob(".build-*"))
        stamp = libraries[0].stat().st_mtime_ns
        again, ok = jit.compiled(_tiny())  # loaded from the cache, not compiled again
        assert ok and libraries[0].stat().st_mtime_ns == stamp
    x = np.array([0.3, -0.7, 1.1])
    expected = np.asarray(_tiny()(x)).ravel()
    for g, ok in [*results, (again, True)]:
        assert ok
        assert np.array_equal(np.asarray(g(x)).ravel(), expected)


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path: Path) -> None:
    monkeypatch.setenv(jit.ENV_CACHE, str(tmp_path / "mine"))
    assert jit.cache_dir() == tmp_path / "mine"
    monkeypatch.delenv(jit.ENV_CACHE)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert jit.cache_dir() == tmp_path / "xdg" / "igtbench"
