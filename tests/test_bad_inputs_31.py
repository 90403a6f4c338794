"""The corpus of the reliability issue on plug-ins, factorial keys, locks, YAML 1.2, resumes,
``report``, ``view`` and live driving: each case failed (a wrong result, a traceback or a crash)
before its fix.

Cases of ``CASES`` run like those of ``tests/test_bad_inputs.py`` (in this process, through
``main()``): exit status 2, one line on stderr holding the fragments, no traceback, nothing
written. The other tests check what a case cannot (a file outside ``--out`` left alone, a
digest in a spec, a known answer).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from test_bad_inputs import (
    HEADER,
    MOVEMENTS,
    ablation_case,
    assert_refused_in_one_line,
    run_main,
    set_in,
    write_inputs,
)

from igtbench.config import ConfigError, read_yaml
from igtbench.control import registry

REPO = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200"}


@pytest.fixture(autouse=True)
def clean_registry(monkeypatch):
    """Each case loads its plug-ins into a registry left as it was found (and writes no bytecode
    next to them, which the nothing-written check would see)."""
    monkeypatch.setattr(sys, "dont_write_bytecode", True)
    saved = (registry.CONTROLLERS.state(), list(registry._PLUGIN_FILES), dict(registry._PLUGIN_IMPORTS),
             dict(registry._PLUGIN_ENTRIES), list(sys.path), set(sys.modules))
    yield
    registry.CONTROLLERS.restore(saved[0])
    registry._PLUGIN_FILES[:] = saved[1]
    registry._PLUGIN_IMPORTS.clear()
    registry._PLUGIN_IMPORTS.update(saved[2])
    registry._PLUGIN_ENTRIES.clear()
    registry._PLUGIN_ENTRIES.update(saved[3])
    sys.path[:] = saved[4]
    for name in set(sys.modules) - saved[5]:
        del sys.modules[name]


# --------------------------------------------------------------------------- plug-ins

def plugin(name: str = "still", label: str = "Still", params: str = "Params", build: str = "Still",
           u: str = "np.zeros(len(q))", top: str = "") -> str:
    """A plug-in file registering a controller that holds still (or returns ``u``)."""
    return textwrap.dedent(f"""
        import numpy as np
        from igtbench.control.controllers import ControlStep
        from igtbench.control.problem import PointSet
        from igtbench.control.registry import ControllerEntry, register
        from igtbench.config import StrictModel
        {top}

        class Params(StrictModel):
            ts_s: float = 0.1

        class NotPydantic:
            ts_s = 0.1

        class Still:
            name = {name!r}

            def __init__(self, world, params):
                self.world, self.params = world, params
                self.point_links = np.zeros(0, dtype=int)
                self.n_current_points = 0
                self.qp_failures = 0

            @property
            def ts_s(self):
                return self.params.ts_s

            def reset(self):
                pass

            def step(self, q, xd, u_last, u_last2):
                u = {u}
                return ControlStep(u, u[None].copy(), PointSet(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3))),
                                   None, True, "ok")

        def broken_build(world, params):
            raise RuntimeError("no hardware")

        register(ControllerEntry({name!r}, {label!r}, {build}, params_model={params}))
    """)


def evaluate_with(files: dict, name: str = "still", *fragments: str) -> tuple:
    return (files, ["evaluate", "--count", "1", "--jobs", "1", "--plugin", "{tmp}/p.py", "--controller", "baseline",
                    "--controller", name, "--out", "{tmp}/out"], fragments)


PLUGIN_CASES = [
    ("plugin-system-exit-0", *evaluate_with({"p.py": "raise SystemExit(0)\n"}, "still", "p.py", "SystemExit", "nothing ran")),
    ("plugin-system-exit-3", *evaluate_with({"p.py": "raise SystemExit(3)\n"}, "still", "p.py", "SystemExit(3)")),
    ("plugin-keyboard-interrupt", *evaluate_with({"p.py": "raise KeyboardInterrupt\n"}, "still", "p.py",
                                                 "KeyboardInterrupt", "nothing ran")),
    ("plugin-unicode-name", *evaluate_with({"p.py": plugin(name="stíll")}, "stíll", "controller name 'stíll'", "ASCII")),
    ("plugin-65-character-name", *evaluate_with({"p.py": plugin(name="s" * 65)}, "s" * 65, "1-64 ASCII")),
    ("plugin-leading-dash-name", *evaluate_with({"p.py": plugin(name="-still")}, "-still", "controller name '-still'")),
    ("plugin-label-with-newline", *evaluate_with({"p.py": plugin(label="St\nill")}, "still", "label", "one line")),
    ("plugin-params-not-pydantic", *evaluate_with({"p.py": plugin(params="NotPydantic")}, "still",
                                                  "params_model must be a pydantic model")),
    ("plugin-build-raises", *evaluate_with({"p.py": plugin(build="broken_build")}, "still", "controller 'still'",
                                           "trial build", "RuntimeError: no hardware")),
    ("plugin-step-returns-nan", *evaluate_with({"p.py": plugin(u="np.full(len(q), np.nan)")}, "still",
                                               "controller 'still'", "first step", "nan")),
    ("plugin-step-wrong-shape", *evaluate_with({"p.py": plugin(u="np.zeros(2)")}, "still", "not 3 finite numbers")),
    ("plugin-simulate-build-raises", {"p.py": plugin(build="broken_build"), "m.yaml": MOVEMENTS},
     ["simulate", "--plugin", "{tmp}/p.py", "--controller", "still", "--movements", "{tmp}/m.yaml", "--out", "{tmp}/out"],
     ("trial build",)),
]


def test_a_nan_step_after_the_first_is_one_line_not_a_crash(tmp_path, monkeypatch, capsys):
    """A plug-in whose step turns NaN later in the run: fcl never sees the NaN pose (it crashed
    with SIGSEGV) and the run ends in one line naming the controller and the movement."""
    u = "np.full(len(q), np.nan) if abs(q[0]) > 0.05 else np.array([1.0, 0.0, 0.0])"
    write_inputs(tmp_path, {"p.py": plugin(u=u), "m.yaml": MOVEMENTS})
    code, _, err = run_main(["simulate", "--plugin", str(tmp_path / "p.py"), "--controller", "still", "--movements",
                             str(tmp_path / "m.yaml"), "--out", str(tmp_path / "out")], monkeypatch, capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1, err
    assert "controller 'still' (a plug-in), movement 0" in lines[0] and "non-finite" in lines[0], lines[0]


def test_no_nan_reaches_fcl():
    from igtbench.model.distance import NonFiniteInput
    from igtbench.model.world import load_world

    world = load_world()
    for q in ([np.nan, 0.0, 0.0], [0.0, np.inf, 0.0], [0.0, 0.0, -np.inf]):
        for query in (world.distances.min_distance, world.distances.hull_distances, world.distances.link_distances,
                      world.distances.nearest_pair):
            with pytest.raises(NonFiniteInput, match="non-finite configuration"):
                query(np.array(q))
    for query in (world.distances.point_distances, world.distances.point_distance):
        with pytest.raises(NonFiniteInput, match="non-finite point"):
            query(np.array([0.0, np.nan, 0.0]))


def test_two_plugins_of_one_file_name_are_both_in_the_digest(tmp_path):
    for folder, name in (("a", "one"), ("b", "two")):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "p.py").write_text(plugin(name=name, label=name.title()))
    registry.load_plugins([tmp_path / "a" / "p.py", tmp_path / "b" / "p.py"])
    digests = registry.plugin_digests()
    assert set(digests) == {"a/p.py", "b/p.py"}
    assert digests["a/p.py"] != digests["b/p.py"]


def test_a_module_the_plugin_imports_is_in_the_digest(tmp_path):
    """A helper module edited between an interruption and --resume changes the spec (the table
    would mix two code versions)."""
    (tmp_path / "still_helper_31.py").write_text("SPEED = 0.0\n")
    top = f"import sys; sys.path.insert(0, {str(tmp_path)!r}); import still_helper_31"
    (tmp_path / "p.py").write_text(plugin(top=top))
    registry.load_plugins([tmp_path / "p.py"])
    spec, edited = {"a": 1}, {"a": 1}
    registry.add_plugin_digests(spec)
    assert set(spec["plugin_imports_sha256"]) == {"still_helper_31"}
    (tmp_path / "still_helper_31.py").write_text("SPEED = 1.0\n")
    from igtbench.folder import spec_changes

    registry.add_plugin_digests(edited)
    changes = spec_changes(spec, edited)
    assert len(changes) == 1 and changes[0].startswith("plugin_imports_sha256.still_helper_31: "), changes


def test_a_failed_plugin_leaves_no_controller_behind(tmp_path):
    (tmp_path / "p.py").write_text(plugin() + "\nraise SystemExit(0)\n")
    with pytest.raises(ConfigError, match="SystemExit"):
        registry.load_plugins([tmp_path / "p.py"])
    assert "still" not in registry.names()


# --------------------------------------------------------------------------- factorial keys and margins

def with_text(case: tuple, key: str, text: str) -> tuple:
    """An ablation case whose file has ``key`` replaced by raw YAML ``text`` (for key forms a
    dump cannot write)."""
    name, files, argv, fragments = case
    data = dict(files["a.yaml"])
    data.pop(key)
    return name, {"a.yaml": yaml.safe_dump(data, sort_keys=False) + text}, argv, fragments


def quick(case: tuple) -> tuple:
    name, files, argv, fragments = case
    return name, files, [*argv, "--quick"], fragments


VARIANTS_1 = "variants:\n  1: {controller: baseline}\n  '1': {controller: predictive}\n"
SCENES_TRUE = ("scenes:\n  true: {robot: %s, scenario: %s}\n  'true': {robot: %s, scenario: %s}\n"
               % ((str(REPO / "configs/robot/carm.yaml"), str(REPO / "configs/scenario/clinical.yaml")) * 2))

FACTORIAL_CASES = [
    with_text(ablation_case("factorial-keys-1-and-quoted-1", lambda a: None, "duplicate key '1'"), "variants", VARIANTS_1),
    with_text(ablation_case("factorial-keys-true-and-quoted-true", lambda a: None, "duplicate key 'true'"), "scenes",
              SCENES_TRUE),
    ablation_case("factorial-versus-on-the-reference", set_in("variants.baseline.versus", "predictive"),
                  "variants.baseline.versus", "the reference is tested against no variant"),
    quick(ablation_case("factorial-slice-outside-the-quick-horizons", lambda a: a.update(
        N=[8, 16], quick={"count": 1, "N": [8], "eps_ub": [0.05]},
        variants={"baseline": {"controller": "baseline"}, "predictive": {"controller": "predictive", "N": [16]}}),
        "variants.predictive.N: [16]", "with --quick", "would not run")),
]


def test_an_ablation_record_of_an_older_version_is_refused(tmp_path):
    """A record without qp_failure_episodes (written before it existed) is refused when read,
    before any output is written (it raised ZeroDivisionError after runs.csv)."""
    from igtbench.experiments.ablation import ABLATION as STAGE
    from igtbench.folder import RunFolder

    key = {"scene": "s", "variant": "v", "controller": "baseline", "N": 16, "eps_ub": 0.05, "movement": 0}
    record = key | {name: 0.0 for name in STAGE.numbers} | {"collided": False, "pe": {}}
    folder = RunFolder(STAGE, tmp_path)
    folder.check_record(tmp_path / "r.json", key, record)
    del record["qp_failure_episodes"]
    with pytest.raises(ConfigError, match="qp_failure_episodes is missing, not a finite number"):
        folder.check_record(tmp_path / "r.json", key, record)


def test_margins_print_with_the_digits_that_tell_them_apart():
    from igtbench.experiments.ablation import ablation_markdown
    from igtbench.report.tables import distinct

    assert distinct([0.01, 0.0100000001, 0.05]) == {0.01: "0.01", 0.0100000001: "0.0100000001", 0.05: "0.05"}
    assert distinct([0.0052, 0.12]) == {0.0052: "0.0052", 0.12: "0.12"}
    import pandas as pd

    table = pd.DataFrame({"scene": ["s", "s"], "variant": ["v", "v"], "N": [16, 16], "eps_ub_m": [0.01, 0.0100000001],
                          "collisions": [0, 0], "movements": [1, 1]})
    text = ablation_markdown(table)
    assert "| 0.01 |" in text and "| 0.0100000001 |" in text


# --------------------------------------------------------------------------- locks and links

def test_a_lock_that_is_a_link_is_refused_and_its_target_kept(tmp_path, monkeypatch, capsys):
    outside = tmp_path / "precious.txt"
    outside.write_text("keep me\n")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / ".igtbench.lock").symlink_to(outside)
    code, _, err = run_main(["evaluate", "--count", "1", "--out", str(tmp_path / "out")], monkeypatch, capsys)
    assert code == 2 and "symbolic link" in err and ".igtbench.lock" in err, err
    assert outside.read_text() == "keep me\n"
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [".igtbench.lock"]


def test_a_dangling_lock_link_creates_nothing(tmp_path, monkeypatch, capsys):
    target = tmp_path / "elsewhere" / "created.txt"
    target.parent.mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / ".igtbench.lock").symlink_to(target)
    code, _, err = run_main(["evaluate", "--count", "1", "--out", str(tmp_path / "out")], monkeypatch, capsys)
    assert code == 2 and "symbolic link" in err, err
    assert not target.exists()


LOCK_CASES = [
    ("lock-is-a-fifo", {"out/evaluation.json": "{}", "out/runs/.keep": ""},
     ["evaluate", "--count", "1", "--out", "{tmp}/out"], (".igtbench.lock", "not a regular file")),
    ("lock-manifest-is-a-folder", {"out/evaluation.json": "{}", "out/manifest.json/x": ""},
     ["evaluate", "--count", "1", "--out", "{tmp}/out"], ("manifest.json", "not a regular file")),
]


def test_the_call_log_is_not_appended_through_a_link(tmp_path):
    from igtbench.experiments.tuning import _append_call

    outside = tmp_path / "outside.jsonl"
    outside.write_text("")
    (tmp_path / "calls.jsonl").symlink_to(outside)
    with pytest.raises(OSError) as info:
        _append_call(tmp_path / "calls.jsonl", {"call": 0})
    assert info.value.filename == str(tmp_path / "calls.jsonl") and outside.read_text() == ""


def test_figures_and_arrays_are_not_written_through_a_left_link(tmp_path):
    from igtbench.report.plots import plt, save

    outside = tmp_path / "outside.png"
    outside.write_text("mine")
    (tmp_path / ".fig.tmp.png").symlink_to(outside)
    save(plt.figure(), tmp_path / "fig.png")
    assert outside.read_text() == "mine" and (tmp_path / "fig.png").stat().st_size > 0


HOLDER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from igtbench.experiments.evaluation import EVALUATION
    from igtbench.folder import RunFolder
    RunFolder(EVALUATION, Path(sys.argv[1])).lock()
    print("locked", flush=True)
    time.sleep(120)
""")


def report_folder(root: Path, metrics: str, pe: str = "controller\n") -> Path:
    write_inputs(root, {"ev/metrics.csv": metrics, "ev/prediction_error.csv": pe})
    return root / "ev"


ROWS = HEADER + "\nbaseline,0,0.1,0,0,0,0,1,False,0,0,0.1,0\npredictive,0,0.1,0,0,0,0,1,False,0,0,0.1,0\n"


def test_report_takes_the_folder_lock(tmp_path, monkeypatch, capsys):
    ev = report_folder(tmp_path, ROWS)
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(ev)], stdout=subprocess.PIPE, text=True, env=ENV)
    try:
        assert holder.stdout.readline().strip() == "locked"
        before = sorted(p.name for p in ev.iterdir())
        code, _, err = run_main(["report", str(ev)], monkeypatch, capsys)
        assert code == 2 and f"PID {holder.pid}" in err and "report:" in err, err
        assert sorted(p.name for p in ev.iterdir()) == before
    finally:
        holder.kill()
        holder.wait()


# --------------------------------------------------------------------------- YAML 1.2's core schema

@pytest.mark.parametrize("text, value", [("020", 20), ("010", 10), ("0o20", 16), ("0x10", 16), ("-007", -7),
                                         ("1_6", "1_6"), ("0b10000", "0b10000"), ("1:30", "1:30"), ("yes", "yes"),
                                         ("off", "off"), ("2024-01-01", "2024-01-01"), ("~", None), ("null", None),
                                         ("TRUE", True), (".inf", float("inf"))])
def test_scalars_follow_the_yaml_1_2_core_schema(tmp_path, text, value):
    (tmp_path / "x.yaml").write_text(f"x: {text}\n")
    got = read_yaml(tmp_path / "x.yaml")["x"]
    assert got == value and type(got) is type(value)


def test_what_is_written_quotes_core_schema_numbers():
    from igtbench.config import dump_yaml

    for text in ("0o20", "0x10", "020", "1e5", ".5"):
        assert read_yaml_text(dump_yaml({"x": text})) == {"x": text}


def read_yaml_text(text: str):
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "x.yaml").write_text(text)
        return read_yaml(Path(tmp) / "x.yaml")


def params_case(name: str, text: str, *fragments: str) -> tuple:
    return (f"yaml-{name}", {"p.yaml": text, "m.yaml": MOVEMENTS},
            ["simulate", "--controller", "predictive", "--movements", "{tmp}/m.yaml", "--params", "{tmp}/p.yaml",
             "--out", "{tmp}/out"], fragments)


YAML_CASES = [
    params_case("underscore-number", "N: 1_6\n", "p.yaml", "N"),
    params_case("binary-number", "N: 0b10000\n", "p.yaml", "N"),
    params_case("sexagesimal-number", "N: 1:30\n", "p.yaml", "N"),
    params_case("list-as-key", "[1, 2]: 3\n", "a list used as a key"),
    params_case("mapping-as-key", "? {a: 1}\n: 3\n", "a mapping used as a key"),
    params_case("int-and-string-key", "1: 2\n'1': 3\n", "duplicate key '1'"),
]


def test_n_020_is_twenty_and_seed_010_is_ten(tmp_path):
    from igtbench.control.registry import load_params
    from igtbench.sim.movements import load_movements

    (tmp_path / "p.yaml").write_text("N: 020\n")
    assert load_params(tmp_path / "p.yaml", "predictive").N == 20
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(MOVEMENTS).replace("seed: 2", "seed: 010"))
    assert load_movements(tmp_path / "m.yaml").seed == 10


# --------------------------------------------------------------------------- report on broken inputs

REPORT_CASES = [
    ("report-no-movement-in-common",
     {"ev/metrics.csv": HEADER + "\nbaseline,0,0.1,0,0,0,0,1,False,0,0,0.1,0\npredictive,1,0.1,0,0,0,0,1,False,0,0,0.1,0\n",
      "ev/prediction_error.csv": "controller\n"},
     ["report", "{tmp}/ev"], ("predictive has no movement in common with the baseline",)),
    ("report-fractional-movement",
     {"ev/metrics.csv": HEADER + "\nbaseline,0.5,0.1,0,0,0,0,1,False,0,0,0.1,0\npredictive,0.5,0.1,0,0,0,0,1,False,0,0,0.1,0\n",
      "ev/prediction_error.csv": "controller\n"},
     ["report", "{tmp}/ev"], ("column movement, row 2", "'0.5' is not a whole movement index")),
    ("report-nan-in-prediction-error",
     {"ev/metrics.csv": ROWS, "ev/prediction_error.csv": "controller,points,movement,i,n,sum_error_m,sum_sq_error_m2\n"
                                                         "baseline,baseline,0,1,10,nan,0.1\n"},
     ["report", "{tmp}/ev"], ("prediction_error.csv: column sum_error_m, row 2", "not a finite number")),
    ("report-prediction-error-missing-column",
     {"ev/metrics.csv": ROWS, "ev/prediction_error.csv": "controller,points,movement,n,sum_error_m,sum_sq_error_m2\n"
                                                         "baseline,baseline,0,10,0.0,0.1\n"},
     ["report", "{tmp}/ev"], ("prediction_error.csv: missing columns i",)),
    ("report-not-a-folder", {}, ["report", "{tmp}/none"], ("none: not a folder",)),
]


# --------------------------------------------------------------------------- view on a damaged folder

@pytest.fixture(scope="module")
def simulated(tmp_path_factory) -> Path:
    """A folder of ``igtbench simulate`` (the example plug-in: no CasADi set-up, so it is quick)."""
    root = tmp_path_factory.mktemp("sim31")
    (root / "m.yaml").write_text(yaml.safe_dump(MOVEMENTS))
    res = subprocess.run([sys.executable, "-m", "igtbench.cli", "simulate", "--plugin", str(REPO / "examples" /
                          "velocity_scaling.py"), "--controller", "velocity_scaling", "--movements", str(root / "m.yaml"),
                          "--out", str(root / "run")], capture_output=True, text=True, env=ENV, timeout=300)
    assert res.returncode == 0, res.stderr
    return root / "run"


def _npz(path: Path, **arrays) -> None:
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def damage(kind: str, run: Path) -> None:
    npz, manifest = run / "trajectory.npz", run / "manifest.json"
    with np.load(npz) as data:
        arrays = {k: data[k] for k in data.files}
    if kind == "npz-text":
        npz.write_text("q: not an array\n")
    elif kind == "npz-truncated":
        npz.write_bytes(npz.read_bytes()[:100])
    elif kind == "npz-without-q":
        _npz(npz, **{k: v for k, v in arrays.items() if k != "q"})
    elif kind == "npz-q-wrong-shape":
        _npz(npz, **(arrays | {"q": arrays["q"][:, :2]}))
    elif kind == "npz-nan-in-q":
        q = arrays["q"].copy()
        q[3, 1] = np.nan
        _npz(npz, **(arrays | {"q": q}))
    elif kind == "manifest-not-json":
        manifest.write_text("{not json")
    elif kind == "manifest-empty-object":
        manifest.write_text("{}")


def evaluation_folder(run: Path, text: str) -> None:
    for p in list(run.iterdir()):
        p.unlink()
    (run / "evaluation.json").write_text(text)


VIEW_DAMAGE = {"npz-text": "trajectory.npz: damaged", "npz-truncated": "trajectory.npz: damaged",
               "npz-without-q": "no array q", "npz-q-wrong-shape": "q has shape", "npz-nan-in-q": "q holds NaN",
               "manifest-not-json": "manifest.json: damaged (not JSON)",
               "manifest-empty-object": "manifest.json: damaged (no config)",
               "evaluation-not-json": "evaluation.json: damaged (not JSON)",
               "evaluation-a-list": "evaluation.json: damaged (a JSON list",
               "evaluation-without-movements": "evaluation.json: damaged (no movements)"}


@pytest.mark.parametrize("kind", list(VIEW_DAMAGE), ids=[f"view-{k}" for k in VIEW_DAMAGE])
def test_view_of_a_damaged_folder_is_one_line(simulated, tmp_path, monkeypatch, capsys, kind):
    run = tmp_path / "run"
    shutil.copytree(simulated, run)
    if kind.startswith("evaluation"):
        evaluation_folder(run, {"evaluation-not-json": "{", "evaluation-a-list": "[]",
                                "evaluation-without-movements": json.dumps({"params": {"baseline": {}}})}[kind])
    else:
        damage(kind, run)
    code, _, err = run_main(["view", str(run), "--out", str(tmp_path / "replay.html")], monkeypatch, capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    assert VIEW_DAMAGE[kind] in lines[0], lines[0]
    assert not (tmp_path / "replay.html").exists()


def test_view_of_the_undamaged_folder_works(simulated, tmp_path, monkeypatch, capsys):
    code, _, err = run_main(["view", str(simulated), "--out", str(tmp_path / "replay.html")], monkeypatch, capsys)
    assert code == 0 and (tmp_path / "replay.html").stat().st_size > 0, err


# --------------------------------------------------------------------------- the command line

def test_the_ipopt_solver_solves_a_qp():
    """``simulate --solver ipopt`` raised casadi's RuntimeError (qpsol wants symbolic input)."""
    import casadi as ca

    from igtbench.control.qp import make_qp

    qp = make_qp("t", "ipopt", ca.Sparsity.dense(2, 2), ca.Sparsity.dense(1, 2))
    sol = qp(h=ca.DM([[2, 0], [0, 2]]), g=ca.DM([-2, -4]), a=ca.DM([[1, 1]]), lba=-ca.inf, uba=1.0)
    assert np.allclose(np.asarray(sol["x"]).ravel(), [0.0, 1.0], atol=1e-6)


# --------------------------------------------------------------------------- the corpus

CASES = PLUGIN_CASES + FACTORIAL_CASES + LOCK_CASES + YAML_CASES + REPORT_CASES


@pytest.mark.parametrize("files, argv, fragments", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys, files, argv, fragments, request):
    if request.node.callspec.id == "lock-is-a-fifo":
        write_inputs(tmp_path, files)
        os.mkfifo(tmp_path / "out" / ".igtbench.lock")
        files = {}
    assert_refused_in_one_line(tmp_path, monkeypatch, capsys, files, argv, fragments)


def test_the_corpus_ids_are_unique():
    ids = [c[0] for c in CASES]
    assert len(ids) == len(set(ids))


# --------------------------------------------------------------------------- resume by content

def _evaluation_spec(seed: int):
    from igtbench.experiments.evaluation import EvaluationSpec, movement_records
    from igtbench.sim.movements import generate_movements

    return EvaluationSpec(None, None, movement_records(generate_movements(1, seed).movements),
                          {"baseline": {"N": 16}, "predictive": {"N": 16}}, 0.025)


def _record(key: dict) -> dict:
    from igtbench.experiments.evaluation import EVALUATION

    return key | {name: 0.0 for name in EVALUATION.numbers} | {"collided": False, "pe": {}}


def test_a_checkpoint_of_another_movement_set_is_refused_on_resume(tmp_path):
    """Movement 0 of another set has the same key (controller, index): the digest of its content
    tells them apart."""
    from igtbench.experiments.evaluation import EVALUATION, run_keys
    from igtbench.folder import RunFolder

    a, b = _evaluation_spec(2), _evaluation_spec(3)
    with RunFolder(EVALUATION, tmp_path / "a").open(a.to_json(), run_keys(a)) as folder:
        key = run_keys(a)[0]
        folder.write(key, _record({k: v for k, v in key.items() if k != "run_sha256"}))
    with RunFolder(EVALUATION, tmp_path / "b").open(b.to_json(), run_keys(b)):
        pass
    name = "baseline_0000.json"
    shutil.copy(tmp_path / "a" / "runs" / name, tmp_path / "b" / "runs" / name)
    with pytest.raises(ConfigError, match=f"{name}: holds a run of controller \"baseline\", movement 0 on other content"):
        RunFolder(EVALUATION, tmp_path / "b").open(b.to_json(), run_keys(b))
    # its own folder resumes it
    with RunFolder(EVALUATION, tmp_path / "a").open(a.to_json(), run_keys(a)) as folder:
        assert folder.read(run_keys(a)[0])["movement"] == 0


def test_a_checkpoint_without_its_content_digest_is_refused(tmp_path):
    from igtbench.experiments.evaluation import EVALUATION, run_keys
    from igtbench.folder import RunFolder

    a = _evaluation_spec(2)
    with RunFolder(EVALUATION, tmp_path / "a").open(a.to_json(), run_keys(a)):
        pass
    key = {k: v for k, v in run_keys(a)[0].items() if k != "run_sha256"}
    (tmp_path / "a" / "runs" / "baseline_0000.json").write_text(json.dumps(_record(key)))
    with pytest.raises(ConfigError, match="other content"):
        RunFolder(EVALUATION, tmp_path / "a").open(a.to_json(), run_keys(a))


# --------------------------------------------------------------------------- teleop: checks before serving

TELEOP_STUDY = ["teleop", "--study", "{tmp}/st.yaml", "--participant", "p1", "--port", "0", "--out", "{tmp}/out"]


def _teleop_cases() -> list[tuple]:
    from test_bad_inputs import STUDY

    return [
        ("teleop-study-ignores-controller", {"st.yaml": STUDY}, [*TELEOP_STUDY, "--controller", "baseline"],
         ("--controller: not used with --study",)),
        ("teleop-participant-with-a-newline", {"st.yaml": STUDY},
         ["teleop", "--study", "{tmp}/st.yaml", "--participant", "a\nb", "--port", "0", "--out", "{tmp}/out"],
         ("--participant: 'a\\nb' must be",)),
        ("teleop-free-drive-start-inside-margin", {"p.yaml": {"eps_ub": 0.2}},
         ["teleop", "--port", "0", "--controller", "baseline", "--params", "{tmp}/p.yaml"],
         ("teleop: baseline has the margin d_lb = 0.2 m", "inside its margin")),
        ("teleop-study-start-inside-margin", {"st.yaml": STUDY, "p.yaml": {"eps_ub": 0.2}},
         [*TELEOP_STUDY, "--predictive-params", "{tmp}/p.yaml"], ("teleop: predictive has the margin d_lb = 0.2 m",)),
        ("teleop-speed-max-one-range", {}, ["teleop", "--port", "0", "--speed-max", "50"],
         ("--speed-max: must be in (0, 0.3",)),
    ]


TELEOP_CASES = _teleop_cases()


@pytest.mark.parametrize("files, argv, fragments", [c[1:] for c in TELEOP_CASES], ids=[c[0] for c in TELEOP_CASES])
def test_teleop_refuses_before_serving(tmp_path, monkeypatch, capsys, files, argv, fragments):
    assert_refused_in_one_line(tmp_path, monkeypatch, capsys, files, argv, fragments)
    assert not (tmp_path / "out").exists()


def test_the_speed_range_is_quoted_once(tmp_path, monkeypatch, capsys):
    code, _, err = run_main(["teleop", "--port", "0", "--speed-max", "50"], monkeypatch, capsys)
    assert code == 2 and err.count("must be in") == 1 and "10]" not in err, err


def refused_while_held(out: Path, argv: list[str], monkeypatch, capsys) -> None:
    """``argv`` on ``out`` while another process holds its lock: one line naming that process's
    PID, exit 2, nothing written."""
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdout=subprocess.PIPE, text=True, env=ENV)
    try:
        assert holder.stdout.readline().strip() == "locked"
        before = sorted(p.name for p in out.iterdir())
        code, _, err = run_main([*argv, "--out", str(out)], monkeypatch, capsys)
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert code == 2 and len(lines) == 1 and f"PID {holder.pid}" in lines[0], err
        assert sorted(p.name for p in out.iterdir()) == before
    finally:
        holder.kill()
        holder.wait()


def test_a_free_drive_folder_held_by_another_command_is_refused(tmp_path, monkeypatch, capsys):
    refused_while_held(tmp_path / "drive", ["teleop", "--port", "0", "--controller", "baseline"], monkeypatch, capsys)


def test_the_host_warning_follows_a_successful_listen_only(tmp_path, monkeypatch, capsys):
    import socket

    with socket.socket() as busy:
        busy.bind(("0.0.0.0", 0))
        busy.listen()
        port = busy.getsockname()[1]
        code, _, err = run_main(["teleop", "--controller", "baseline", "--host", "0.0.0.0", "--port", str(port)],
                                monkeypatch, capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: --port: {port} is already in use"), err


def test_ctrl_c_on_free_driving_prints_no_resume_hint(tmp_path):
    import signal

    from helpers import default_sigint, signal_until_it_ends

    proc = subprocess.Popen([sys.executable, "-m", "igtbench.cli", "teleop", "--port", "0", "--controller", "baseline",
                             "--out", str(tmp_path / "drive")], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=ENV, preexec_fn=default_sigint)
    try:
        for line in proc.stdout:
            if "open http" in line:
                break
        signal_until_it_ends(proc, signal.SIGINT)
    finally:
        if proc.poll() is None:
            proc.kill()
    err = proc.stderr.read()
    assert proc.returncode == 0 and "rerun the same command" not in err and "Traceback" not in err, err


# --------------------------------------------------------------------------- the target search

def _targets_one_at_a_time(world, cfg) -> list[np.ndarray]:
    """The search pose by pose, as it was before the batched one (the reference)."""
    from scipy.spatial.transform import Rotation

    from igtbench.sim.operators import detector_rotation

    t, robot, dm = cfg.targets, world.robot, world.distances
    centre, half = (robot.limits.q_max + robot.limits.q_min) / 2, (robot.limits.q_max - robot.limits.q_min) / 2 * t.limit_fraction
    start = world.scenario.start_q.astype(float)
    start_rot = detector_rotation(robot, start)
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, 1]))
    found = []
    for _ in range(t.max_draws):
        q = rng.uniform(centre - half, centre + half)
        if np.linalg.norm(Rotation.from_matrix(detector_rotation(robot, q) @ start_rot.T).as_rotvec()) < t.min_angle_rad:
            continue
        if t.clearance_low_m <= dm.min_distance(q) <= t.clearance_high_m and min(
                dm.min_distance(p) for p in start + np.linspace(0.0, 1.0, 41)[:, None] * (q - start)) > 0.0:
            found.append(q)
            if len(found) == t.count:
                break
    return found


@pytest.mark.parametrize("band", [(0.03, 0.07), (0.1, 0.101), (0.001, 0.002)])
def test_the_batched_target_search_draws_the_same_targets(band):
    """A 1 mm band searched for 18 s pose by pose; batched, the same targets in a fraction."""
    from igtbench.model.world import load_world
    from igtbench.sim.operators import choose_targets, load_study_config

    cfg = load_study_config()
    cfg = cfg.model_copy(update={"targets": cfg.targets.model_copy(update={"clearance_low_m": band[0],
                                                                           "clearance_high_m": band[1]})})
    world = load_world()
    got, want = choose_targets(world, cfg), _targets_one_at_a_time(world, cfg)
    assert len(got) == len(want) == cfg.targets.count
    assert all(np.array_equal(a, b) for a, b in zip(got, want, strict=True))


# --------------------------------------------------------------------------- teleop: hand-over, frames, hello

class _Page:
    """A connection stand-in: the server only sends to it."""

    async def send(self, data) -> None:
        pass


def _drive_server(world):
    from igtbench.control.registry import load_params, make_controller
    from igtbench.teleop.drive import FreeDrive
    from igtbench.teleop.server import TeleopServer
    from igtbench.teleop.session import Session

    registry.load_plugins([REPO / "examples" / "velocity_scaling.py"])
    ctrl = make_controller("velocity_scaling", world, load_params(None, "velocity_scaling"))
    return TeleopServer(world, FreeDrive(Session(world, ctrl, 0.25), ctrl.params))


def test_a_watcher_holding_a_key_drives_only_after_releasing_it():
    """The hand-over: the watching tab's held key moved the robot 0.3 rad, 0.15 s after the
    driver left, with no new key press."""
    import asyncio

    from igtbench.model.world import load_world
    from igtbench.teleop import protocol

    server = _drive_server(load_world())
    session = server.mode.session
    driver, watcher = _Page(), _Page()

    async def scenario() -> None:
        server.connections[:] = [driver, watcher]
        for seq in range(5):
            await server._apply(protocol.Stick((0.0, 1.0, 0.0), seq))
            await server.tick()
        assert any(s.any() for s in session.sticks)  # the first driver drives at once
        server.connections.remove(driver)
        server._driver_left()
        for seq in range(10):  # the watcher, now the driver, still holds its key
            await server._apply(protocol.Stick((0.0, 1.0, 0.0), 100 + seq))
            await server.tick()
        assert session.sticks and not any(s.any() for s in session.sticks)
        await server._apply(protocol.Stick((0.0, 0.0, 0.0), 200))  # released ...
        await server.tick()
        await server._apply(protocol.Stick((0.0, 1.0, 0.0), 201))  # ... and pressed again: it drives
        await server.tick()
        assert session.sticks[-1].tolist() == [0.0, 1.0, 0.0]

    asyncio.run(scenario())


def test_the_frame_limit_counts_bytes_not_characters():
    from igtbench.teleop import protocol

    text = json.dumps({"type": "reset", "pad": "\u00e9" * 600}, ensure_ascii=False)  # 600 characters, 1200 bytes
    assert len(text) < protocol.MAX_MESSAGE_BYTES < len(text.encode())
    with pytest.raises(protocol.InvalidMessage, match=f"{len(text.encode())} bytes"):
        protocol.check(text)


def test_the_first_connection_imports_no_matplotlib():
    """The first page froze the server 1.2-3.2 s: matplotlib was imported on the event loop."""
    code = ("import sys, json; from igtbench.model.world import load_world; sys.path.insert(0, 'tests');"
            "import test_bad_inputs_31 as t; s = t._drive_server(load_world()); "
            "assert json.loads(s.hello_json('driver'))['hulls']; print('matplotlib' in sys.modules)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, env=ENV, timeout=120)
    assert res.returncode == 0 and res.stdout.strip() == "False", res.stderr


def test_pinned_at_its_margin_reads_at_rest():
    from igtbench.teleop.session import MOVING_RAD_S, Session

    class Creeping:
        """Holds the robot with inputs as small as the baseline's against its margin."""

        name, ts_s, point_links, n_current_points, qp_failures = "creep", 0.1, np.zeros(0, int), 0, 0
        params = None

        def reset(self) -> None:
            pass

        def step(self, q, xd, u_last, u_last2):
            from igtbench.control.controllers import ControlStep
            from igtbench.control.problem import PointSet

            u = np.array([0.0, 1.5e-3, 0.0])
            return ControlStep(u, u[None], PointSet(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3))), None, True, "")

    from igtbench.model.world import load_world

    s = Session(load_world(), Creeping(), 0.25, brake=False)
    s.step(np.array([0.0, 1.0, 0.0]))
    assert 1.5e-3 < MOVING_RAD_S and not s.state().moving


def test_a_flood_of_connections_is_refused_beyond_the_rate():
    """About 110 connections per second delayed the ticks by up to 0.29 s: beyond
    MAX_CONNECTIONS_PER_S handshakes in a second, the rest get 503 (a fraction of the cost)."""
    from igtbench.model.world import load_world
    from igtbench.teleop.gate import MAX_CONNECTIONS_PER_S

    class Handshake:
        def respond(self, status, text):
            return status

    server = _drive_server(load_world())
    verdicts = [server._admit(Handshake()) for _ in range(MAX_CONNECTIONS_PER_S + 5)]
    assert verdicts[:MAX_CONNECTIONS_PER_S] == [None] * MAX_CONNECTIONS_PER_S
    assert verdicts[MAX_CONNECTIONS_PER_S:] == [503] * 5 and server.counters.refused == 5


@pytest.mark.slow
def test_simulate_with_the_ipopt_solver_writes_its_run(tmp_path, monkeypatch, capsys):
    """``simulate --solver ipopt`` (listed by --help) raised casadi's RuntimeError."""
    write_inputs(tmp_path, {"m.yaml": MOVEMENTS})
    code, _, err = run_main(["simulate", "--controller", "predictive", "--solver", "ipopt", "--movements",
                             str(tmp_path / "m.yaml"), "--out", str(tmp_path / "out")], monkeypatch, capsys)
    assert code == 0, err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["qp_failures"] == 0 and (tmp_path / "out" / "trajectory.npz").is_file()


def test_teleop_tries_a_plugin_before_serving(tmp_path, monkeypatch, capsys):
    write_inputs(tmp_path, {"p.py": plugin(build="broken_build")})
    code, _, err = run_main(["teleop", "--port", "0", "--plugin", str(tmp_path / "p.py"), "--controller", "still",
                             "--out", str(tmp_path / "drive")], monkeypatch, capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and "trial build" in lines[0], err
    assert not (tmp_path / "drive").exists()


def test_a_study_folder_held_by_another_command_is_refused(tmp_path, monkeypatch, capsys):
    from test_bad_inputs import STUDY

    write_inputs(tmp_path, {"st.yaml": STUDY})
    refused_while_held(tmp_path / "study", ["teleop", "--study", str(tmp_path / "st.yaml"), "--participant", "p1",
                                            "--port", "0"], monkeypatch, capsys)
