"""A corpus of bad inputs across every config kind and command.

Each case must end before any work with exit status 2 and one line on stderr ("error: ..."),
without a traceback, and must write nothing. The commands run in this process (``main()`` with
patched argv), so the corpus takes seconds.
"""

from __future__ import annotations

import copy
import json
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from igtbench.cli import main
from igtbench.defaults import CONFIG_DIR, EXPERIMENTS_DIR
from igtbench.experiments.metrics import EXTRA
from igtbench.experiments.metrics import METRICS as METRIC_NAMES
from igtbench.model.specs import DEFAULT_ROBOT, DEFAULT_SCENARIO

ROBOT = yaml.safe_load(DEFAULT_ROBOT.read_text(encoding="utf-8"))
SCENARIO = yaml.safe_load(DEFAULT_SCENARIO.read_text(encoding="utf-8"))
TUNING = yaml.safe_load((CONFIG_DIR / "tuning.yaml").read_text(encoding="utf-8"))
METRICS = yaml.safe_load((CONFIG_DIR / "metrics.yaml").read_text(encoding="utf-8"))
STUDY = yaml.safe_load((CONFIG_DIR / "study.yaml").read_text(encoding="utf-8"))
PIPELINE = yaml.safe_load((EXPERIMENTS_DIR / "paper.yaml").read_text(encoding="utf-8"))
ABLATION = yaml.safe_load((EXPERIMENTS_DIR / "ablation.yaml").read_text(encoding="utf-8"))
PAPER_SCENE = yaml.safe_load((CONFIG_DIR / "scenario" / "paper.yaml").read_text(encoding="utf-8"))
MOVEMENTS = {"seed": 2, "settings": {"segments": 1, "segment_duration_s": 1.0, "speed_max_rad_s": 0.25},
             "movements": [{"index": 0, "segments_rad_s": [[0.1, 0.0, 0.0]]}]}


def edited(base: dict, change: Callable[[dict], None]) -> dict:
    data = copy.deepcopy(base)
    change(data)
    return data


def set_in(path: str, value):
    """A change that sets a dotted key path (list indices as numbers)."""
    def change(d):
        keys = path.split(".")
        for k in keys[:-1]:
            d = d[int(k)] if isinstance(d, list) else d[k]
        last = keys[-1]
        if isinstance(d, list):
            d[int(last)] = value
        else:
            d[last] = value
    return change


# A case: (id, files to write {name: data or bytes}, argv (with {tmp}), fragments of the message)
# Data files: dict -> YAML, str -> text as is, bytes -> raw bytes.
def robot_case(name, change, *fragments):
    return (f"robot-{name}", {"r.yaml": edited(ROBOT, change)}, ["robot", "check", "--robot", "{tmp}/r.yaml"], fragments)


def scenario_case(name, change, *fragments):
    return (f"scenario-{name}", {"s.yaml": edited(SCENARIO, change)}, ["robot", "check", "--scenario", "{tmp}/s.yaml"],
            fragments)


def params_case(name, params, *fragments):
    return (f"params-{name}", {"p.yaml": params, "m.yaml": MOVEMENTS},
            ["simulate", "--controller", "predictive", "--movements", "{tmp}/m.yaml", "--params", "{tmp}/p.yaml",
             "--out", "{tmp}/out"], fragments)


def movements_case(name, data, *fragments):
    return (f"movements-{name}", {"m.yaml": data},
            ["evaluate", "--movements", "{tmp}/m.yaml", "--out", "{tmp}/out"], fragments)


def tuning_case(name, change, *fragments):
    return (f"tuning-{name}", {"t.yaml": edited(TUNING, change)},
            ["tune", "--controller", "baseline", "--config", "{tmp}/t.yaml", "--count", "1", "--out", "{tmp}/out"], fragments)


def metrics_case(name, change, *fragments):
    return (f"metrics-{name}", {"mc.yaml": edited(METRICS, change)},
            ["evaluate", "--count", "1", "--metrics-config", "{tmp}/mc.yaml", "--out", "{tmp}/out"], fragments)


def shipped_paths(data: dict) -> dict:
    """The pipeline's scene and factorial paths, relative to the shipped file, made absolute (the
    case's copy lives elsewhere)."""
    scene = data.get("scene")
    if isinstance(scene, dict):
        for k in ("robot", "scenario"):
            if isinstance(scene.get(k), str) and scene[k].startswith("../"):
                scene[k] = str((EXPERIMENTS_DIR / scene[k]).resolve())
    factorial = data.get("factorial")
    if isinstance(factorial, dict) and isinstance(factorial.get("config"), str):
        factorial["config"] = str(EXPERIMENTS_DIR / factorial["config"])
    return data


def pipeline_case(name, change, *fragments, quick=False, files=None):
    return (f"pipeline-{name}", {"pipe.yaml": shipped_paths(edited(PIPELINE, change)), **(files or {})},
            ["reproduce", "--pipeline", "{tmp}/pipe.yaml", "--out", "{tmp}/out", *(["--quick"] if quick else [])], fragments)


def study_case(name, change, *fragments):
    return (f"study-{name}", {"st.yaml": edited(STUDY, change)}, ["study", "--config", "{tmp}/st.yaml", "--out", "{tmp}/out"],
            fragments)


def ablation_case(name, change, *fragments):
    data = edited(ABLATION, change)
    for scene in data.get("scenes", {}).values():  # scene paths are relative to the config file
        for k in ("robot", "scenario"):
            if isinstance(scene, dict) and isinstance(scene.get(k), str) and scene[k].startswith("../"):
                scene[k] = str((EXPERIMENTS_DIR / scene[k]).resolve())
    return (f"ablation-{name}", {"a.yaml": data}, ["ablate", "--config", "{tmp}/a.yaml", "--out", "{tmp}/out"], fragments)


def duplicate_key_text(base: dict, key: str, first, second) -> str:
    text = yaml.safe_dump({k: v for k, v in base.items() if k != key}, sort_keys=False)
    return f"{key}: {json.dumps(first)}\n{key}: {json.dumps(second)}\n" + text


HEADER = ",".join(["controller", "movement", *METRIC_NAMES, *EXTRA])


def metrics_row(controller: str, d_ob: str = "0.1") -> str:
    """A row of metrics.csv: ``d_ob``, t_c 1 ms, the other metrics 0; no collision, d 0.1 m."""
    values = {m: "0" for m in METRIC_NAMES} | {"d_ob_m": d_ob, "t_c_ms": "1"}
    return ",".join([controller, "0", *values.values(), "False", "0", "0", "0.1", "0"])


CALL = json.dumps({"call": 0, "N": 16, "S": 1.1e5, "eps_ub": 0.12, **dict.fromkeys(METRIC_NAMES, 0.0), "collisions": 0,
                   "qp_failures": 0, "qp_fallbacks": 0, "min_distance_m": 0.1, "cost": 1.0, "wall_time_s": 1.0})

CASES = [
    # ---- robot files
    robot_case("unknown-key", set_in("colour", "blue"), "colour"),
    robot_case("string-number", set_in("joints.0.velocity_limit_rad_s", "0.3"), "joints.0.velocity_limit_rad_s"),
    robot_case("bool-number", set_in("joints.1.jerk_limit_rad_s3", True), "joints.1.jerk_limit_rad_s3"),
    robot_case("huge-coordinate", set_in("links.1.hulls.0.position", [1e300, 0.0, 0.0]), "links.1.hulls.0.position"),
    robot_case("absurd-speed-limit", set_in("joints.0.velocity_limit_rad_s", 1e300), "velocity_limit_rad_s"),
    robot_case("duplicate-hull-names", set_in("links.0.hulls.1.name", "beam_horizontal"), "hull names must be unique"),
    robot_case("duplicate-joint-names", set_in("joints.1.name", "q1_larm"), "joint names must be unique"),
    robot_case("sid-out-of-range", set_in("source_image_distance.value_m", 2.0), "outside range_m"),
    # As compact JSON (also YAML): in block YAML, 10,001 vertices exceed the file-size limit first.
    ("robot-too-many-vertices", {"r.yaml": json.dumps(edited(ROBOT, set_in("links.1.hulls.0", {
        "name": "big", "hull": {"vertices": [[0, 0, 0]] * 10001}})), separators=(",", ":"))},
     ["robot", "check", "--robot", "{tmp}/r.yaml"], ("at most 10000",)),
    robot_case("collinear-hull",
               set_in("links.1.hulls.0", {"name": "line", "hull": {"vertices": [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]]}}),
               "coplanar"),
    ("robot-duplicate-key", {"r.yaml": duplicate_key_text(ROBOT, "name", "a", "b")},
     ["robot", "check", "--robot", "{tmp}/r.yaml"], ("duplicate key 'name'",)),
    ("robot-not-utf8", {"r.yaml": b"name: \xff\xfe\n"}, ["robot", "check", "--robot", "{tmp}/r.yaml"], ("not UTF-8",)),
    ("robot-empty-file", {"r.yaml": ""}, ["robot", "check", "--robot", "{tmp}/r.yaml"], ("expected a mapping",)),
    ("robot-bad-yaml", {"r.yaml": "name: [unclosed\n"}, ["robot", "check", "--robot", "{tmp}/r.yaml"], ("not valid YAML",)),
    ("robot-extends-missing", {"r.yaml": {"extends": "nowhere.yaml"}}, ["robot", "check", "--robot", "{tmp}/r.yaml"],
     ("nowhere.yaml: file not found",)),
    ("robot-missing-file", {}, ["robot", "check", "--robot", "{tmp}/none.yaml"], ("file not found",)),
    # ---- scenario files
    scenario_case("duplicate-obstacle-names", set_in("obstacles.1.name", "table_top"), "obstacle names must be unique"),
    scenario_case("bool-start-q", set_in("start_q", [True, False, False]), "start_q.0"),
    scenario_case("string-start-q", set_in("start_q", ["0", 0.0, 0.0]), "start_q.0"),
    scenario_case("start-in-collision", set_in("start_q", [0.0, 0.0, 0.6]), "collides with obstacle"),
    scenario_case("huge-vertex",
                  set_in("obstacles.0", {"name": "x", "hull": {"vertices": [[1e300, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]]}}),
                  "obstacles.0.hull.vertices"),
    scenario_case("no-obstacles", set_in("obstacles", []), "obstacles"),
    scenario_case("start-q-length", set_in("start_q", [0.0]), "start_q"),
    ("scenario-not-utf8", {"s.yaml": b"\xc3\x28: 1\n"}, ["robot", "check", "--scenario", "{tmp}/s.yaml"], ("not UTF-8",)),
    # ---- controller parameter files
    params_case("string-N", {"N": "16"}, "p.yaml", "N"),
    params_case("fractional-N", {"N": 16.5}, "N"),
    params_case("future-step-beyond-horizon", {"N": 16, "future_steps": [40]}, "future_steps [40] exceed the horizon N = 16"),
    params_case("eps-ub-absurd", {"eps_ub": 5.0}, "eps_ub"),
    params_case("sample-time-absurd", {"ts_s": 100.0}, "ts_s"),
    params_case("unknown-key", {"horizon": 16}, "horizon"),
    params_case("d-lb-below-eps-ub", {"eps_ub": 0.05, "d_lb": 0.01}, "d_lb"),
    params_case("unknown-solver", {"solver": "gurobi"}, "solver"),
    # ---- movement files
    movements_case("duplicate-index", edited(MOVEMENTS, lambda m: m["movements"].append(copy.deepcopy(m["movements"][0]))),
                   "index 0 given twice"),
    movements_case("absurd-speed", edited(MOVEMENTS, set_in("movements.0.segments_rad_s", [[1e300, 0.0, 0.0]])),
                   "movements.0.segments_rad_s"),
    movements_case("segment-too-short", edited(MOVEMENTS, set_in("settings.segment_duration_s", 0.001)), "segment_duration_s"),
    movements_case("negative-seed", edited(MOVEMENTS, set_in("seed", -1)), "seed"),
    movements_case("string-speed", edited(MOVEMENTS, set_in("movements.0.segments_rad_s", [["fast", 0.0, 0.0]])),
                   "segments_rad_s"),
    movements_case("no-settings", {k: v for k, v in MOVEMENTS.items() if k != "settings"}, "settings"),
    ("movements-not-utf8", {"m.yaml": b"seed: 2\n\xff"}, ["evaluate", "--movements", "{tmp}/m.yaml", "--out", "{tmp}/out"],
     ("not UTF-8",)),
    # ---- tuning configs
    tuning_case("N-bounds-beyond-domain", set_in("search.N", {"low": 201, "high": 210}), "search", "N"),
    tuning_case("N-bounds-fractional", set_in("search.N", {"low": 4.5, "high": 30}), "whole numbers"),
    tuning_case("fixed-unknown", set_in("fixed", {"bogus": 1}), "fixed: unknown parameter(s) bogus"),
    tuning_case("fixed-tuned", set_in("fixed", {"N": 10}), "are tuned"),
    tuning_case("initial-point-outside", set_in("initial_points", {"baseline": [[16, 1.1e5, 0.5]]}), "outside"),
    tuning_case("calls-zero", set_in("calls", 0), "calls"),
    ("tuning-duplicate-key", {"t.yaml": duplicate_key_text(TUNING, "calls", 40, 50)},
     ["tune", "--controller", "baseline", "--config", "{tmp}/t.yaml", "--out", "{tmp}/out"], ("duplicate key 'calls'",)),
    # ---- metrics configs
    metrics_case("unknown-weight", set_in("weights.t_x_ms", 0.1), "weights", "unknown metric"),
    metrics_case("zero-scale", set_in("scales.f_vt_rad_s", 0.0), "scales"),
    metrics_case("string-weight", set_in("weights.d_ob_m", "0.2"), "weights.d_ob_m"),
    # ---- pipeline configs
    pipeline_case("string-calls", set_in("tuning.calls", "many"), "pipe.yaml", "calls"),
    pipeline_case("initial-points-above-calls", set_in("tuning.n_initial_points", 50), "pipe.yaml",
                  "n_initial_points (50) exceeds calls (20)"),
    pipeline_case("quick-count-zero", set_in("quick", {"evaluation": {"count": 0}}), "pipe.yaml", "quick", "count", quick=True),
    pipeline_case("unknown-stage", set_in("analysis", {}), "analysis"),
    pipeline_case("same-seeds", set_in("evaluation.seed", 1), "seeds must differ"),
    pipeline_case("no-tune-left", lambda d: d["tuning"].update(fixed_N=None, free_N=False), "no tune left to run"),
    pipeline_case("bo-seed-twice", set_in("tuning.bo_seeds", [0, 1, 0]), "bo_seeds", "lists a seed twice"),
    pipeline_case("factorial-run-key", set_in("factorial.run", False), "factorial.run", "stages list"),
    pipeline_case("evaluation-untuned", set_in("stages", ["evaluation", "factorial"]), "stages", "add tuning"),
    pipeline_case("stages-out-of-order", set_in("stages", ["tuning", "study", "evaluation"]), "stages", "in the order"),
    pipeline_case("unknown-pipeline-stage", set_in("stages", ["tuning", "analysis"]), "stages.1", "tuning", "factorial"),
    pipeline_case("missing-reference", set_in("reference", "nowhere.yaml"), "nowhere.yaml"),
    # a scene whose start lies 0.10 m from the raised table, inside the search's upper margin 0.15 m
    pipeline_case("scene-starts-inside-the-search-margin",
                  lambda d: d.update(scene={"robot": str(DEFAULT_ROBOT), "scenario": "close.yaml"}),
                  "tuning (tune_baseline_N16_bo0)", "search bound eps_ub = 0.15", "starts 0.1 m",
                  "inside its margin", files={"close.yaml": edited(PAPER_SCENE, set_in("obstacles", [
                      {"name": "table_top", "box": {"size": [2.8, 0.5, 0.06]}, "position": [-0.7, 0.0, 0.045]}]))}),
    # ---- no run starts inside its margin (the scenes start 0.150 m from an obstacle)
    ("margin-evaluate", {"p.yaml": {"eps_ub": 0.2}},
     ["evaluate", "--count", "1", "--baseline-params", "{tmp}/p.yaml", "--out", "{tmp}/out"],
     ("evaluate: baseline has the margin d_lb = 0.2 m", "starts 0.1501 m ('carc/arc_03' to 'table_top')",
      "--allow-start-inside-margin")),
    ("margin-study", {"p.yaml": {"eps_ub": 0.2}},
     ["study", "--participants", "2", "--trials", "1", "--predictive-params", "{tmp}/p.yaml", "--out", "{tmp}/out"],
     ("study: predictive has the margin d_lb = 0.2 m",)),
    ("margin-simulate", {"p.yaml": {"eps_ub": 0.05, "d_lb": 0.3}, "m.yaml": MOVEMENTS},
     ["simulate", "--controller", "baseline", "--movements", "{tmp}/m.yaml", "--params", "{tmp}/p.yaml", "--out", "{tmp}/out"],
     ("simulate: baseline has the margin d_lb = 0.3 m",)),
    tuning_case("search-bound-inside-the-start-clearance", set_in("search.eps_ub", {"low": 1e-3, "high": 0.2}),
                "tune: baseline at the search bound eps_ub = 0.2", "inside its margin"),
    # ---- study configs
    study_case("one-participant", set_in("participants", 1), "participants"),
    study_case("unknown-key", set_in("colour", "blue"), "colour"),
    study_case("range-reversed", set_in("population.delay_s", {"low": 0.5, "high": 0.1}), "population.delay_s"),
    # ---- ablation configs
    ablation_case("unknown-controller", set_in("variants.baseline.controller", "magic"), "variants.baseline.controller"),
    ablation_case("negative-eps", set_in("eps_ub", [-0.01, 0.05]), "eps_ub"),
    ablation_case("eps-inside-the-start-clearance", set_in("eps_ub", [0.05, 0.2]), "ablate: scene clinical",
                  "variant baseline at eps_ub = 0.2", "inside its margin"),
    ablation_case("slice-not-a-horizon", set_in("variants.predictive.N", [12]), "variants.predictive.N: [12]"),
    ablation_case("slice-the-reference", set_in("variants.baseline.N", [16]), "the reference runs in every cell"),
    ablation_case("versus-unknown", set_in("variants.predictive.versus", "nobody"), "variants.predictive.versus"),
    ablation_case("scene-outside-out", lambda d: d["scenes"].update({"../evil": d["scenes"]["clinical"]}),
                  "scenes: '../evil' must be"),
    ablation_case("variant-double-underscore", lambda d: d["variants"].update({"a__b": {"controller": "baseline"}}),
                  "variants: 'a__b'", "no '__'"),
    ablation_case("duplicate-eps", set_in("eps_ub", [0.05, 0.01, 0.05]), "eps_ub: 0.05 is listed twice"),
    ablation_case("quick-duplicate-eps", set_in("quick.eps_ub", [0.05, 0.05]), "quick.eps_ub: 0.05 is listed twice"),
    ablation_case("bad-variant-param", set_in("variants.baseline.params", {"bogus": 1}), "variants.baseline.params"),
    ablation_case("missing-scene-file", set_in("scenes.table", {"robot": "nowhere.yaml", "scenario": "nowhere.yaml"}),
                  "nowhere.yaml: file not found"),
    # ---- command-line options
    ("cli-negative-seed", {}, ["movements", "--seed", "-1", "--out", "{tmp}/m.yaml"], ("--seed",)),
    ("cli-count-zero", {}, ["evaluate", "--count", "0", "--out", "{tmp}/out"], ("--count",)),
    ("cli-negative-jobs", {}, ["evaluate", "--jobs", "-1", "--out", "{tmp}/out"], ("--jobs",)),
    ("cli-bad-executor", {}, ["tune", "--controller", "baseline", "--executor", "slurm", "--out", "{tmp}/out"], ("--executor",)),
    ("cli-bad-controller", {"m.yaml": MOVEMENTS}, ["simulate", "--controller", "magic", "--movements", "{tmp}/m.yaml",
                                                   "--out", "{tmp}/out"], ("--controller",)),
    ("cli-bad-speed-option", {}, ["movements", "--speed-max", "1e300", "--out", "{tmp}/m.yaml"], ("--speed-max",)),
    ("cli-bad-initial-points", {}, ["tune", "--controller", "baseline", "--initial-points", "0", "--out", "{tmp}/out"],
     ("--initial-points",)),
    ("cli-index-missing", {"m.yaml": MOVEMENTS}, ["simulate", "--controller", "baseline", "--movements", "{tmp}/m.yaml",
                                                  "--index", "9", "--out", "{tmp}/out"], ("--index",)),
    ("cli-bad-q", {}, ["robot", "show", "--q", "0,zero,0", "--out", "{tmp}/r.png"], ("--q",)),
    ("cli-image-extension", {}, ["robot", "show", "--out", "{tmp}/r.bmpx"], ("--out", ".png")),
    ("cli-view-extension", {}, ["view", "{tmp}", "--out", "{tmp}/replay.txt"], ("--out", ".html")),
    ("cli-out-is-a-file", {"afile.yaml": "x: 1\n"}, ["evaluate", "--count", "1", "--out", "{tmp}/afile.yaml"], ("is a file",)),
    ("cli-bench-out-is-a-file", {"afile.yaml": "x: 1\n"}, ["bench", "--out", "{tmp}/afile.yaml"], ("is a file",)),
    ("cli-bench-unknown-scene", {}, ["bench", "--quick", "--out", "{tmp}/b", "--scene", "ward"],
     ("--scene", "unknown bench scene 'ward'", "paper, table")),
    ("cli-out-too-long", {}, ["evaluate", "--count", "1", "--out", "{tmp}/" + "a" * 300], ("--out",)),
    ("cli-unknown-option", {}, ["evaluate", "--out", "{tmp}/out", "--bogus", "1"], ("--bogus",)),
    ("cli-missing-option", {}, ["evaluate"], ("--out",)),
    ("cli-unknown-command", {}, ["evaluat"], ("evaluat",)),
    # ---- results folders of another kind, and overwrites
    ("out-holds-a-tune", {"out/tune.json": "{}", "out/calls.jsonl": ""}, ["evaluate", "--count", "1", "--out", "{tmp}/out"],
     ("holds a tune run",)),
    ("out-holds-an-evaluation", {"out/metrics.csv": "x\n", "out/evaluation.json": "{}", "m.yaml": MOVEMENTS},
     ["simulate", "--controller", "baseline", "--movements", "{tmp}/m.yaml", "--out", "{tmp}/out"], ("holds an evaluation run",)),
    ("out-holds-other-files", {"out/thesis.tex": "mine\n"}, ["evaluate", "--count", "1", "--out", "{tmp}/out"],
     ("not empty", "--force")),
    ("simulate-non-empty-folder", {"out/notes.txt": "mine\n", "m.yaml": MOVEMENTS},
     ["simulate", "--controller", "baseline", "--movements", "{tmp}/m.yaml", "--out", "{tmp}/out"], ("not empty", "--force")),
    # ---- damaged checkpoints
    ("checkpoint-run-truncated", {"out/evaluation.json": "{}", "out/runs/baseline_0000.json": '{"controller": "base'},
     ["evaluate", "--count", "1", "--out", "{tmp}/out"], ("baseline_0000.json: damaged checkpoint", "delete it")),
    ("checkpoint-spec-truncated", {"out/evaluation.json": "{", "out/runs/.keep": ""},
     ["evaluate", "--count", "1", "--out", "{tmp}/out"], ("evaluation.json: damaged", "--force")),
    ("checkpoint-tune-empty", {"out/tune.json": "", "out/calls.jsonl": ""},
     ["tune", "--controller", "baseline", "--resume", "--out", "{tmp}/out"], ("tune.json: damaged checkpoint",)),
    ("checkpoint-calls-middle-line", {"out/tune.json": "{}", "out/calls.jsonl": CALL + "\n{garbage\n" + CALL + "\n"},
     ["tune", "--controller", "baseline", "--resume", "--out", "{tmp}/out"], ("calls.jsonl: line 2 is damaged",)),
    ("checkpoint-calls-nan-cost", {"out/tune.json": "{}", "out/calls.jsonl": CALL.replace('"cost": 1.0', '"cost": NaN') + "\n"
                                   + CALL.replace('"call": 0', '"call": 1') + "\n"},
     ["tune", "--controller", "baseline", "--resume", "--out", "{tmp}/out"], ("calls.jsonl: line 1", "cost is NaN")),
    ("checkpoint-calls-incomplete",
     {"out/tune.json": "{}", "out/calls.jsonl": json.dumps({"call": 0, "N": 16, "S": 1.1e5, "eps_ub": 0.12, "cost": 1.0}) + "\n"},
     ["tune", "--controller", "baseline", "--resume", "--out", "{tmp}/out"], ("calls.jsonl: line 1", "not a complete call")),
    ("checkpoint-calls-out-of-order", {"out/tune.json": "{}", "out/calls.jsonl": CALL.replace('"call": 0', '"call": 1') + "\n"},
     ["tune", "--controller", "baseline", "--resume", "--out", "{tmp}/out"], ("calls.jsonl: line 1", "expected 0")),
    # ---- report inputs
    ("report-not-a-number", {"ev/metrics.csv": "\n".join([HEADER, metrics_row("baseline", "abc"),
                                                          metrics_row("predictive"), ""]),
                             "ev/prediction_error.csv": "controller\n"},
     ["report", "{tmp}/ev"], ("column d_ob_m", "'abc' is not a finite number")),
    ("report-duplicate-row", {"ev/metrics.csv": "\n".join([HEADER, metrics_row("baseline"), metrics_row("predictive"),
                                                           metrics_row("baseline"), ""]),
                              "ev/prediction_error.csv": "controller\n"},
     ["report", "{tmp}/ev"], ("row 4: baseline movement 0 is listed twice",)),
    ("report-misspelt-controller", {"ev/metrics.csv": "\n".join([HEADER, metrics_row("basline"), ""]),
                                    "ev/prediction_error.csv": "controller\n"},
     ["report", "{tmp}/ev"], ("unknown controller(s) basline",)),
    ("report-header-only", {"ev/metrics.csv": "controller,movement\n", "ev/prediction_error.csv": "controller\n"},
     ["report", "{tmp}/ev"], ("metrics.csv",)),
]


def write_inputs(tmp: Path, files: dict) -> None:
    for name, data in files.items():
        p = tmp / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(data, bytes):
            p.write_bytes(data)
        elif isinstance(data, str):
            p.write_text(data, encoding="utf-8")
        else:
            p.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")


def snapshot(tmp: Path) -> dict[str, int]:
    return {str(p.relative_to(tmp)): p.stat().st_mtime_ns for p in tmp.rglob("*")}


def run_main(argv: list[str], monkeypatch, capsys) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "argv", ["igtbench", *argv])
    code = 0
    try:
        main()
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def assert_refused_in_one_line(tmp_path, monkeypatch, capsys, files, argv, fragments) -> None:
    """Run a corpus case in ``tmp_path``: exit 2, one ``error:`` line holding every fragment, no
    traceback, and not a file written."""
    write_inputs(tmp_path, files)
    before = snapshot(tmp_path)
    monkeypatch.chdir(tmp_path)
    code, _, err = run_main([a.replace("{tmp}", str(tmp_path)) for a in argv], monkeypatch, capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    assert snapshot(tmp_path) == before, "a refused command wrote files"


@pytest.mark.parametrize("files, argv, fragments", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys, files, argv, fragments):
    assert_refused_in_one_line(tmp_path, monkeypatch, capsys, files, argv, fragments)


def test_the_corpus_is_large_and_covers_every_kind():
    kinds = {c[0].split("-")[0] for c in CASES}
    assert len(CASES) >= 60
    assert kinds >= {"robot", "scenario", "params", "movements", "tuning", "metrics", "pipeline", "study", "ablation",
                     "cli", "out", "report", "simulate", "checkpoint"}


def test_params_file_is_named_once(tmp_path, monkeypatch, capsys):
    write_inputs(tmp_path, {"p.yaml": {"N": "16"}, "m.yaml": MOVEMENTS})
    code, _, err = run_main(["simulate", "--controller", "baseline", "--movements", str(tmp_path / "m.yaml"),
                             "--params", str(tmp_path / "p.yaml"), "--out", str(tmp_path / "o")], monkeypatch, capsys)
    assert code == 2 and err.count("p.yaml") == 1, err


def test_folder_kinds_of_unfinished_runs(tmp_path):
    """A run stopped right after its spec was written is still recognised as its own kind: a
    study writes its own files (operators.csv) before its spec (evaluation.json, as an evaluation's)."""
    from igtbench.folder import check_out_dir, folder_kind

    study = tmp_path / "st"
    study.mkdir()
    (study / "operators.csv").write_text("participant\n0\n")
    (study / "evaluation.json").write_text(json.dumps({"movements": [{"kind": "operator", "index": 0}]}))
    assert folder_kind(study) == ("study", "operators.csv")
    check_out_dir(study, "study")  # resumable
    ev = tmp_path / "ev"
    ev.mkdir()
    (ev / "evaluation.json").write_text(json.dumps({"movements": [{"index": 0}]}))
    assert folder_kind(ev) == ("evaluation", "evaluation.json")
    check_out_dir(ev, "evaluation")
    assert folder_kind(tmp_path / "missing") is None
