"""The compiled CasADi functions (:mod:`igtbench.control.jit`) against the interpreted ones.

Every build (tcc's, gcc's) must give the interpreted path's numbers bit for bit, on a closed
loop; the default mode builds with tcc at once and takes up gcc's background build between
runs; and every way a compiler can be missing or fail must leave the previous build in place.
Small horizons keep compiling short. A missing tcc skips its tests, or fails them where
``IGTBENCH_REQUIRE_TCC=1`` (CI installs it).
"""

from __future__ import annotations

import logging
import os
import threading
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from igtbench.config import ConfigError
from igtbench.control import jit
from igtbench.control.controllers import MPCController
from igtbench.control.problem import PointSet
from igtbench.control.registry import load_params, make_controller
from igtbench.model.world import World
from igtbench.sim.movements import generate_movements
from igtbench.sim.simulator import Trajectory, simulate

N_SMALL = 4
WAIT_S = 120.0  # a background gcc build of the small functions takes about a second, niced


def _need(tier: str) -> None:
    found = jit.find_tcc() if tier == "tcc" else jit.find_compiler()
    if found is None:
        if tier == "tcc" and os.environ.get("IGTBENCH_REQUIRE_TCC") == "1":
            pytest.fail("tcc not found; IGTBENCH_REQUIRE_TCC=1 is set")
        pytest.skip(f"no {tier}")


def _controller(world: World, name: str, mode: jit.JitMode) -> MPCController:
    with jit.forced(mode):
        ctrl = make_controller(name, world, load_params(None, name, N=N_SMALL))
    assert isinstance(ctrl, MPCController)
    return ctrl


def _tiny() -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function("jit_test_tiny", [x], [ca.sin(x) * x[0] + ca.sqrt(ca.fabs(x[1])) / (1.0 + x[2] ** 2)])


def _same_run(a: Trajectory, b: Trajectory) -> None:
    assert a.steps == b.steps
    for field in ("q", "u", "point_distances_m", "distance_m"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    assert np.array_equal(a.success, b.success)


def _wait_for_background(f: jit.JitFunction) -> None:
    build = f._background
    if build is not None and build._process is not None:
        build._process.wait(timeout=WAIT_S)


@pytest.fixture
def cache(monkeypatch, tmp_path: Path) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv(jit.ENV_CACHE, str(folder))
    monkeypatch.setattr(jit, "POLL_INTERVAL_S", 0.0)
    monkeypatch.setattr(jit, "BACKGROUND_NICE", 0)  # a nice-19 compile may starve beside a busy suite
    monkeypatch.setattr(jit, "_noted", set())
    return folder


@pytest.mark.parametrize("tier", ["tcc", "gcc"])
@pytest.mark.parametrize("name", ["baseline", "predictive"])
def test_compiled_step_equals_interpreted_bit_for_bit(table_world: World, cache: Path, name: str, tier) -> None:
    _need(tier)
    fast, plain = _controller(table_world, name, tier), _controller(table_world, name, "off")
    assert fast.core.linearisation.jit.tier == tier and fast.core.prediction.compiled
    assert not plain.core.compiled and not plain.core.prediction.compiled
    movement = generate_movements(1, 11).movements[0]
    _same_run(simulate(table_world, fast, movement), simulate(table_world, plain, movement))


def test_auto_is_the_default_and_off_turns_it_off(monkeypatch) -> None:
    monkeypatch.delenv(jit.ENV_JIT, raising=False)
    assert jit.jit_mode() == "auto"
    for setting, mode in [("0", "off"), ("off", "off"), ("1", "gcc"), ("GCC", "gcc"), ("tcc", "tcc"), ("", "auto")]:
        monkeypatch.setenv(jit.ENV_JIT, setting)
        assert jit.jit_mode() == mode, setting


def test_off_is_interpreted_without_a_word(table_world: World, caplog, cache: Path) -> None:
    with jit.forced("off"), caplog.at_level(logging.INFO, logger=jit.__name__):
        ctrl = make_controller("predictive", table_world, load_params(None, "predictive", N=N_SMALL))
        f = jit.compiled(_tiny())
    assert isinstance(ctrl, MPCController)
    assert f.tier == "interpreted" and not ctrl.core.compiled and not ctrl.core.prediction.compiled
    assert not caplog.records and not cache.exists()


def test_bad_jit_setting_is_one_line(monkeypatch) -> None:
    monkeypatch.setenv(jit.ENV_JIT, "maybe")
    with pytest.raises(ConfigError, match=r"^IGTBENCH_JIT: must be auto, tcc, gcc or off \(1 = gcc, 0 = off\), "
                                          r"got 'maybe'$"):
        jit.compiled(_tiny())


def test_interpreted_without_any_compiler(monkeypatch, caplog, cache: Path) -> None:
    monkeypatch.setenv("CC", "no-such-compiler-anywhere")
    monkeypatch.setenv(jit.ENV_TCC, "no-such-tcc-anywhere")
    with jit.forced("auto"), caplog.at_level(logging.INFO, logger=jit.__name__):
        f = jit.compiled(_tiny())
        jit.compiled(_tiny())  # noted once per process
        assert not f.upgrade()
    assert f.tier == "interpreted" and f.function is f.interpreted
    assert [r.getMessage() for r in caplog.records] == [
        "CasADi functions: no tcc found: interpreted until gcc's build is ready",
        "CasADi functions: no C compiler found for the optimised build"]


def test_a_failed_compile_keeps_the_interpreted_function(monkeypatch, cache: Path) -> None:
    _need("gcc")
    monkeypatch.setattr(jit, "CFLAGS", ("-shared", "--no-such-flag"))
    with jit.forced("gcc"):
        f = jit.compiled(_tiny())
    assert f.tier == "interpreted" and f.function is f.interpreted
    assert not list(cache.glob("*.so"))


def test_cache_is_shared_and_concurrent_compiles_do_not_clash(cache: Path) -> None:
    _need("gcc")
    results: list[jit.JitFunction] = []

    def build() -> None:
        results.append(jit.compiled(_tiny()))

    with jit.forced("gcc"):
        threads = [threading.Thread(target=build) for _ in range(3)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        libraries = sorted(cache.glob("*.so"))
        assert len(libraries) == 1 and not list(cache.glob(".build-*"))
        stamp = libraries[0].stat().st_mtime_ns
        again = jit.compiled(_tiny())  # loaded from the cache, not compiled again
        assert again.tier == "gcc" and libraries[0].stat().st_mtime_ns == stamp
    x = np.array([0.3, -0.7, 1.1])
    expected = np.asarray(_tiny()(x)).ravel()
    for f in [*results, again]:
        assert f.tier == "gcc"
        assert np.array_equal(np.asarray(f.function(x)).ravel(), expected)


def test_auto_builds_tcc_now_and_takes_up_gcc_from_the_background(cache: Path) -> None:
    _need("tcc")
    _need("gcc")
    with jit.forced("auto"):
        f = jit.compiled(_tiny())
        assert f.tier == "tcc"  # gcc's build has started beside it
        assert (cache / jit.SLOT_NAME).is_file()
        _wait_for_background(f)
        assert f.upgrade() and f.tier == "gcc"
        assert not (cache / jit.SLOT_NAME).exists() and not list(cache.glob(".build-*"))
        assert not f.upgrade()  # nothing more to take up
        again = jit.compiled(_tiny())  # a later process loads gcc's build at once
    assert again.tier == "gcc" and again._background is None
    x = np.array([0.3, -0.7, 1.1])
    expected = np.asarray(f.interpreted(x)).ravel()
    assert np.array_equal(np.asarray(f.function(x)).ravel(), expected)
    assert np.array_equal(np.asarray(again.function(x)).ravel(), expected)


def test_a_failed_background_compile_is_not_tried_again(monkeypatch, caplog, cache: Path) -> None:
    _need("gcc")
    monkeypatch.setattr(jit, "CFLAGS", ("-shared", "--no-such-flag"))
    with jit.forced("auto"), caplog.at_level(logging.INFO, logger=jit.__name__):
        f = jit.compiled(_tiny())
        _wait_for_background(f)
        assert not f.upgrade() and f.tier in ("tcc", "interpreted") and f._background is None
        (failed,) = cache.glob("*.failed")
        assert "no-such-flag" in failed.read_text()
        again = jit.compiled(_tiny())
        assert again._background is None and not (cache / jit.SLOT_NAME).exists()
    assert any("failed earlier" in r.getMessage() for r in caplog.records)


def test_one_background_compile_at_a_time_and_a_dead_holder_is_cleared(cache: Path) -> None:
    _need("gcc")
    cache.mkdir(parents=True)
    slot = cache / jit.SLOT_NAME
    slot.write_text(str(os.getpid()))  # a live compile holds the slot, however long it has taken
    os.utime(slot, (time.time() - 10 * jit.COMPILE_TIMEOUT_S,) * 2)
    with jit.forced("auto"):
        f = jit.compiled(_tiny())
        assert f._background is not None and not f._background.running()
        assert slot.read_text() == str(os.getpid())
        slot.write_text("999999999")  # its holder is gone
        f.upgrade()
        assert f._background is not None and f._background.running()
        _wait_for_background(f)
        assert f.upgrade() and f.tier == "gcc" and not slot.exists()


def test_a_controller_takes_up_the_faster_build_between_runs(table_world: World, cache: Path) -> None:
    """The fused path is rebuilt on gcc's build at the next reset, and the run does not change."""
    _need("gcc")
    ctrl = _controller(table_world, "predictive", "auto")
    lin = ctrl.core.linearisation
    first_tier, first_path = lin.jit.tier, ctrl.core.fused
    assert first_tier in ("tcc", "interpreted")
    movement = generate_movements(1, 12).movements[0]
    before = simulate(table_world, ctrl, movement)
    _wait_for_background(lin.jit)
    after = simulate(table_world, ctrl, movement)
    assert lin.jit.tier == "gcc" and ctrl.core.fused is not first_path
    assert ctrl.core.fused.linearise is lin.function
    _same_run(before, after)


def test_the_point_prediction_takes_up_the_faster_build_when_called(table_world: World, cache: Path) -> None:
    _need("gcc")
    prediction = _controller(table_world, "predictive", "auto").core.prediction
    build = prediction._jit
    rng = np.random.default_rng(3)
    m = prediction.problem.n_points
    points = PointSet(rng.normal(size=(m, 3)), rng.uniform(0.05, 0.2, m), _unit(rng.normal(size=(m, 3))))
    q, plan = rng.normal(scale=0.2, size=3), rng.normal(scale=0.1, size=(N_SMALL, 3))
    expected = prediction(q, plan, points)
    deadline = time.monotonic() + WAIT_S
    while build.tier != "gcc" and time.monotonic() < deadline:  # the slot may be the linearisation's first
        _wait_for_background(build)
        assert all(np.array_equal(a, b) for a, b in zip(prediction(q, plan, points), expected, strict=True))
        time.sleep(0.05)
    assert build.tier == "gcc"
    got = prediction(q, plan, points)
    assert all(np.array_equal(a, b) for a, b in zip(got, expected, strict=True))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_auto_leaves_a_large_function_to_gcc(monkeypatch, cache: Path) -> None:
    """tcc's straight-line code of a large function runs slower than the virtual machine: in the
    default mode it stays interpreted until gcc's build lands; an explicit tcc builds it anyway."""
    _need("tcc")
    _need("gcc")
    monkeypatch.setattr(jit, "TCC_MAX_SOURCE_BYTES", 0)
    with jit.forced("auto"):
        f = jit.compiled(_tiny())
        assert f.tier == "interpreted" and f.function is f.interpreted
        _wait_for_background(f)
        assert f.upgrade() and f.tier == "gcc"
    with jit.forced("tcc"):
        assert jit.compiled(_tiny()).tier == "tcc"


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path: Path) -> None:
    monkeypatch.setenv(jit.ENV_CACHE, str(tmp_path / "mine"))
    assert jit.cache_dir() == tmp_path / "mine"
    monkeypatch.delenv(jit.ENV_CACHE)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert jit.cache_dir() == tmp_path / "xdg" / "igtbench"
