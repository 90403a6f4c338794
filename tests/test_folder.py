"""The run-folder protocol (igtbench/folder.py): one writer per folder, keys that
cannot collide, checked checkpoints, safe names, and a spec change named."""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pandas as pd
import pytest
import yaml
from test_bad_inputs import run_main as run_cli

from igtbench.config import ConfigError
from igtbench.defaults import CONFIG_DIR
from igtbench.experiments.ablation import ABLATION, _run_name
from igtbench.experiments.evaluation import EVALUATION
from igtbench.folder import (
    LOCK_FILE,
    RunFolder,
    Stage,
    check_name,
    check_unique,
    folder_kind,
    key_digest,
    spec_changes,
)

REPO = CONFIG_DIR.parent
ENV = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "200"}
TOY = Stage("toy-run", "toy.json", ("toy.json",), precedence=99, numbers=("x",), flags=("ok",))


def run_main(argv: list[str], monkeypatch, capsys) -> tuple[int, list[str]]:
    """The command in this process: its exit status and the non-empty lines of its stderr."""
    code, _, err = run_cli(argv, monkeypatch, capsys)
    return code, [ln for ln in err.splitlines() if ln.strip()]


def snapshot(root: Path) -> dict[str, int]:
    return {str(p.relative_to(root)): p.stat().st_mtime_ns for p in root.rglob("*")}


def dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


# --------------------------------------------------------------------------- the lock

HOLDER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from igtbench.experiments.evaluation import EVALUATION
    from igtbench.folder import RunFolder
    RunFolder(EVALUATION, Path(sys.argv[1])).lock()
    print("locked", flush=True)
    time.sleep(120)
""")


def test_second_command_on_a_locked_folder_is_refused_naming_the_holder(tmp_path, monkeypatch, capsys):
    out = tmp_path / "ev"
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdout=subprocess.PIPE, text=True, env=ENV)
    try:
        assert holder.stdout.readline().strip() == "locked"
        before = snapshot(tmp_path)
        code, lines = run_main(["evaluate", "--count", "1", "--jobs", "1", "--out", str(out)], monkeypatch, capsys)
        assert code == 2 and len(lines) == 1, lines
        assert f"PID {holder.pid}" in lines[0] and "in use by another igtbench command" in lines[0], lines[0]
        assert snapshot(tmp_path) == before, "a refused command wrote files"
        with pytest.raises(ConfigError, match=f"PID {holder.pid}"):
            RunFolder(TOY, out).lock()
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    # The holder died (kill -9): its PID stays in the file, but the lock went with it.
    assert (out / LOCK_FILE).read_text().split()[0] == str(holder.pid)
    with RunFolder(TOY, out).lock():
        assert (out / LOCK_FILE).read_text().split()[0] == str(os.getpid())
    assert (out / LOCK_FILE).read_text() == ""  # released: no holder


def test_stale_lock_of_a_dead_pid_is_taken_over(tmp_path):
    out = tmp_path / "f"
    out.mkdir()
    (out / LOCK_FILE).write_text(f"{dead_pid()} igtbench evaluate --out f\n")
    with RunFolder(TOY, out).open({"a": 1}) as folder:
        assert (out / LOCK_FILE).read_text().split()[0] == str(os.getpid())
        folder.write({"i": 0}, {"i": 0, "x": 1.5, "ok": True})
    assert RunFolder(TOY, out).read({"i": 0})["x"] == 1.5


# --------------------------------------------------------------------------- keys and names


def test_ablation_keys_that_used_to_collide_do_not():
    base = {"scene": "clinical", "variant": "baseline", "controller": "baseline", "movement": 0}
    near = [dict(base, eps_ub=0.001), dict(base, eps_ub=0.0010000001)]  # equal to 6 significant digits
    assert len({_run_name(k) for k in near}) == 2
    assert len({key_digest(k) for k in near}) == 2
    folder = RunFolder(ABLATION, Path("out"))
    assert folder.run_path(near[0]) != folder.run_path(near[1])
    # "a__b" + "c" and "a" + "b__c" joined with "__" were the same name: such names are refused.
    for name in ("a__b", "../x", "x/y", "", "-x", "a" * 65, "a b"):
        with pytest.raises(ConfigError, match="no '__'"):
            check_name(name, "scenes")
    assert check_name("clinical_2-b", "scenes") == "clinical_2-b"
    with pytest.raises(ConfigError, match="listed twice"):
        check_unique([0.05, 0.01, 0.05], "eps_ub")


def test_nothing_is_written_outside_the_folder(tmp_path):
    folder = RunFolder(TOY, tmp_path / "out")
    for parts in (("..", "x.json"), ("runs", "..", "..", "x")):
        with pytest.raises(ConfigError, match="outside"):
            folder.path(*parts)
    with pytest.raises(ConfigError, match="outside"):
        folder.keep(CONFIG_DIR / "robot" / "carm.yaml", CONFIG_DIR / "scenario" / "clinical.yaml", under="../x")
    odd = Stage("toy-odd", None, (), precedence=99, run_name=lambda k: f"../{k['i']}")
    with pytest.raises(ConfigError, match="cannot name a checkpoint"):
        RunFolder(odd, tmp_path / "out").run_path({"i": 1})
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_record_must_match_its_key_and_hold_finite_numbers(tmp_path):
    with RunFolder(TOY, tmp_path).open({"a": 1}) as folder:
        with pytest.raises(ConfigError, match='holds the run of i 1, not of i 0'):
            folder.write({"i": 0}, {"i": 1, "x": 0.0, "ok": True})
        with pytest.raises(ConfigError, match="x is NaN, not a finite number; the run was not checkpointed"):
            folder.write({"i": 0}, {"i": 0, "x": math.nan, "ok": True})
        assert list((tmp_path / "runs").glob("*.json")) == []
        folder.write({"i": 0}, {"i": 0, "x": 0.0, "ok": True})
    path = tmp_path / "runs" / f"{key_digest({'i': 0})[:24]}.json"
    for content, fragment in (('{"i": 0, "x": NaN, "ok": true}', "x is NaN, not a finite number"),
                              ('{"i": 0, "x": Infinity, "ok": true}', "x is Infinity"),
                              ('{"i": 0, "x": "1", "ok": true}', 'x is "1"'),
                              ('{"i": 0, "x": 1, "ok": 1}', "ok is 1, not true or false"),
                              ("{}", "holds the run of i (none)"), ("null", "a JSON null"), ("[]", "a JSON array"),
                              ("7", "a JSON number"), ('{"i": 0', "damaged checkpoint (not JSON)")):
        path.write_text(content)
        with pytest.raises(ConfigError) as err:
            RunFolder(TOY, tmp_path).read({"i": 0})
        assert fragment in str(err.value) and str(path) in str(err.value) and "\n" not in str(err.value), err.value


def test_spec_change_is_named(tmp_path):
    spec = {"params": {"baseline": {"N": 16, "S": 1.8e5}}, "movements": [{"index": 0}], "robot_sha256": "a" * 64}
    assert spec_changes(spec, spec) == []
    other = json.loads(json.dumps(spec))
    other["params"]["baseline"]["N"] = 12
    other["movements"].append({"index": 1})
    other["d_min_m"] = 0.03
    assert spec_changes(spec, other) == ["params.baseline.N: 16 -> 12", "movements: 1 -> 2 entries", "d_min_m: added"]
    RunFolder(TOY, tmp_path).open(spec).close()
    with pytest.raises(ConfigError) as err:
        RunFolder(TOY, tmp_path).open(other)
    message = str(err.value)
    assert "holds a toy run with other settings (params.baseline.N: 16 -> 12; movements: 1 -> 2 entries; d_min_m: added)" \
        in message and "--force" in message, message


def test_stages_declare_the_markers():
    from igtbench.folder import stages

    kinds = {s.kind for s in stages()}
    assert kinds >= {"reproduce", "tune", "ablation", "human-study", "teleop", "study", "evaluation", "simulate", "bench"}


# --------------------------------------------------------------------------- a real evaluation, tampered


@pytest.fixture(scope="module")
def evaluated(tmp_path_factory) -> Path:
    """A finished one-movement evaluation, started over a stale lock (a dead PID) in its folder."""
    out = tmp_path_factory.mktemp("folder") / "ev"
    out.mkdir()
    (out / LOCK_FILE).write_text(f"{dead_pid()} igtbench evaluate\n")
    proc = subprocess.run([sys.executable, "-m", "igtbench.cli", "evaluate", "--count", "1", "--jobs", "1", "--out", str(out)],
                          env=ENV, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert (out / LOCK_FILE).read_text() == ""
    return out


def _tampered(evaluated: Path, tmp_path: Path, content: str) -> Path:
    out = tmp_path / "ev"
    shutil.copytree(evaluated, out)
    (out / "manifest.json").unlink()  # an interrupted evaluation, to be resumed
    (out / "runs" / "baseline_0000.json").write_text(content)
    return out


def _record(evaluated: Path, name: str = "baseline_0000.json") -> dict:
    return json.loads((evaluated / "runs" / name).read_text())


@pytest.mark.slow
@pytest.mark.parametrize("case", ["wrong-controller", "wrong-movement", "nan", "inf", "no-pe", "flag", "{}", "null", "[]"])
def test_tampered_checkpoint_is_refused_in_one_line(evaluated, tmp_path, monkeypatch, capsys, case):
    rec = _record(evaluated)
    content = {
        "wrong-controller": (evaluated / "runs" / "predictive_0000.json").read_text(),
        "wrong-movement": json.dumps(rec | {"movement": 7}),
        "nan": json.dumps(rec | {"d_ob_m": math.nan}),
        "inf": json.dumps(rec | {"t_ob_pct": math.inf}),
        "no-pe": json.dumps({k: v for k, v in rec.items() if k != "pe"}),
        "flag": json.dumps(rec | {"collided": "no"}),
    }.get(case, case)
    fragment = {"wrong-controller": 'holds the run of controller "predictive", not of controller "baseline"',
                "wrong-movement": "holds the run of movement 7, not of movement 0", "nan": "d_ob_m is NaN",
                "inf": "t_ob_pct is Infinity", "no-pe": "pe is not a JSON object", "flag": 'collided is "no"',
                "{}": "holds the run of controller (none), movement (none)", "null": "a JSON null",
                "[]": "a JSON array"}[case]
    out = _tampered(evaluated, tmp_path, content)
    before = snapshot(tmp_path)
    code, lines = run_main(["evaluate", "--count", "1", "--jobs", "1", "--out", str(out)], monkeypatch, capsys)
    assert code == 2 and len(lines) == 1, lines
    assert "baseline_0000.json" in lines[0] and fragment in lines[0] and "delete it to redo that run" in lines[0], lines[0]
    assert snapshot(tmp_path) == before, "a refused command wrote files"


@pytest.mark.slow
def test_changed_metrics_config_is_named(evaluated, tmp_path, monkeypatch, capsys):
    mc = yaml.safe_load((CONFIG_DIR / "metrics.yaml").read_text())
    mc["d_min_m"] = 0.03
    (tmp_path / "mc.yaml").write_text(yaml.safe_dump(mc))
    out = tmp_path / "ev"
    shutil.copytree(evaluated, out)
    code, lines = run_main(["evaluate", "--count", "1", "--jobs", "1", "--metrics-config", str(tmp_path / "mc.yaml"),
                            "--out", str(out)], monkeypatch, capsys)
    assert code == 2 and len(lines) == 1, lines
    assert "other settings (d_min_m: 0.025 -> 0.03)" in lines[0] and "--force" in lines[0], lines[0]
    assert folder_kind(out) == ("evaluation", "evaluation.json")
    assert RunFolder(EVALUATION, out).finished(json.loads((out / "evaluation.json").read_text()),
                                               [{"controller": "baseline", "movement": 0}])


# --------------------------------------------------------------------------- an ablation with near margins


@pytest.mark.slow
def test_ablation_margins_equal_to_six_digits_are_two_runs_inside_out(tmp_path):
    cfg = {"movements": {"count": 1, "seed": 2}, "N": 8, "S": 1.8e5, "eps_ub": [0.05, 0.0500000001],
           "scenes": {"clinical": {"robot": str(CONFIG_DIR / "robot" / "carm.yaml"),
                                   "scenario": str(CONFIG_DIR / "scenario" / "clinical.yaml")}},
           "variants": {"base": {"controller": "baseline"}}}
    work = tmp_path / "work"
    work.mkdir()
    (work / "a.yaml").write_text(yaml.safe_dump(cfg))
    before = snapshot(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "igtbench.cli", "ablate", "--config", "a.yaml", "--jobs", "1", "--out", "out"],
                          cwd=work, env=ENV, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    after = snapshot(tmp_path)
    new = [p for p in after if p not in before]
    assert new and all(p.startswith("work/out") for p in new), new
    assert [p for p in before if p != "work" and after.get(p) != before[p]] == []  # only the folder "work" gained out/
    runs = pd.read_csv(work / "out" / "runs.csv")
    assert sorted(runs.eps_ub_m) == [0.05, 0.0500000001] and len(runs) == 2
    assert len(list((work / "out" / "runs").glob("*.json"))) == 2
    assert len(pd.read_csv(work / "out" / "ablation.csv")) == 2
