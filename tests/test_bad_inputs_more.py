"""More bad inputs: bounded parsing, every check before any work, YAML 1.2 numbers, OS errors
that name the file, and options or keys that would be silently ignored.

Each case of ``CASES`` runs like those of ``tests/test_bad_inputs.py`` (in this process, through
``main()``): it must end with exit status 2 and one line on stderr naming the limit, the key or
the option, and must write nothing (a folder given as ``--out`` stays absent).
"""

from __future__ import annotations

import errno
import json
import logging
from pathlib import Path

import pytest
import yaml
from test_bad_inputs import (
    ABLATION,
    METRICS,
    MOVEMENTS,
    ROBOT,
    SCENARIO,
    STUDY,
    TUNING,
    ablation_case,
    assert_refused_in_one_line,
    edited,
    metrics_case,
    movements_case,
    params_case,
    pipeline_case,
    robot_case,
    run_main,
    set_in,
    study_case,
    tuning_case,
)

from igtbench import limits
from igtbench.config import ConfigError, read_yaml


def compact(data) -> str:
    """``data`` as compact JSON, which is YAML too: many values in few bytes."""
    return json.dumps(data, separators=(",", ":"))


def alias_bomb(levels: int = 9, width: int = 9) -> str:
    """``levels`` anchors, each a list of ``width`` aliases of the one before: width**levels values."""
    lines = [f"l0: &l0 [{', '.join(['1'] * width)}]"]
    for i in range(1, levels):
        lines.append(f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * width)}]")
    return "\n".join(lines) + "\n"


def nested(depth: int) -> str:
    return "[" * depth + "1" + "]" * depth


def box(name: str, x: float) -> dict:
    return {"name": name, "box": {"size": [0.01, 0.01, 0.01]}, "position": [x, 5.0, 5.0]}


MOVEMENT_SETTINGS = {"segments": 1, "segment_duration_s": 1.0, "speed_max_rad_s": 0.25}
UNREACHABLE = "tcp://127.0.0.1:9"  # the discard port: nothing listens there
EVALUATE = ["evaluate", "--count", "1", "--out", "{tmp}/out"]
TUNE = ["tune", "--controller", "baseline", "--count", "1", "--out", "{tmp}/out"]
TELEOP_STUDY = ["teleop", "--study", "{tmp}/st.yaml", "--participant", "p1", "--port", "0", "--out", "{tmp}/out"]

# Item 3 of the reliability issue: bounded parsing and sizes.
BOUNDED = [
    ("parse-robot-alias-bomb", {"r.yaml": alias_bomb()}, ["robot", "check", "--robot", "{tmp}/r.yaml"],
     ("MAX_YAML_NODES",)),
    ("parse-scenario-alias-bomb", {"s.yaml": alias_bomb()}, ["robot", "check", "--scenario", "{tmp}/s.yaml"],
     ("MAX_YAML_NODES",)),
    ("parse-movements-alias-bomb", {"m.yaml": alias_bomb()}, ["evaluate", "--movements", "{tmp}/m.yaml", "--out", "{tmp}/out"],
     ("MAX_YAML_NODES",)),
    ("parse-teleop-study-alias-bomb", {"st.yaml": alias_bomb()}, TELEOP_STUDY, ("MAX_YAML_NODES",)),
    ("parse-wide-alias-bomb", {"t.yaml": alias_bomb(levels=2, width=500)},
     ["tune", "--controller", "baseline", "--config", "{tmp}/t.yaml", "--out", "{tmp}/out"], ("MAX_YAML_NODES",)),
    ("parse-recursive-alias", {"r.yaml": "name: &a [*a]\n"}, ["robot", "check", "--robot", "{tmp}/r.yaml"],
     ("recursive alias",)),
    ("parse-robot-deep-nesting", {"r.yaml": "name: " + nested(5000) + "\n"}, ["robot", "check", "--robot", "{tmp}/r.yaml"],
     ("MAX_YAML_DEPTH",)),
    ("parse-movements-deep-nesting", {"m.yaml": "seed: " + nested(40) + "\n"},
     ["evaluate", "--movements", "{tmp}/m.yaml", "--out", "{tmp}/out"], ("MAX_YAML_DEPTH",)),
    ("parse-deep-mappings", {"mc.yaml": "a:\n" + "".join("  " * i + f"k{i}:\n" for i in range(1, 40)) + "  " * 40 + "v: 1\n"},
     ["evaluate", "--count", "1", "--metrics-config", "{tmp}/mc.yaml", "--out", "{tmp}/out"], ("MAX_YAML_DEPTH",)),
    ("parse-robot-oversized", {"r.yaml": "# " + "x" * limits.MAX_CONFIG_BYTES + "\nname: a\n"},
     ["robot", "check", "--robot", "{tmp}/r.yaml"], ("MAX_CONFIG_BYTES",)),
    ("parse-movements-million-numbers", {"m.yaml": "seed: [" + ",".join(["1"] * 500_000) + "]\n"},
     ["evaluate", "--movements", "{tmp}/m.yaml", "--out", "{tmp}/out"], ("MAX_CONFIG_BYTES",)),
    ("parse-extends-oversized", {"base.yaml": "# " + "x" * limits.MAX_CONFIG_BYTES + "\n", "r.yaml": {"extends": "base.yaml"}},
     ["robot", "check", "--robot", "{tmp}/r.yaml"], ("base.yaml", "MAX_CONFIG_BYTES")),
    robot_case("hulls-per-link", set_in("links.0.hulls", [box(f"h{i}", 0.02 * i) for i in range(65)]),
               "MAX_HULLS_PER_LINK"),
    ("robot-hulls-in-all", {"r.yaml": compact(edited(ROBOT, lambda r: [
        link.update(hulls=[box(f"h{i}", 0.02 * i) for i in range(64)]) for link in r["links"]]))},
     ["robot", "check", "--robot", "{tmp}/r.yaml"], ("MAX_HULLS ",)),
    ("scenario-obstacles",
     {"s.yaml": compact(edited(SCENARIO, set_in("obstacles", [box(f"o{i}", 0.02 * i) for i in range(257)])))},
     ["robot", "check", "--scenario", "{tmp}/s.yaml"], ("MAX_OBSTACLES",)),
    robot_case("joints", lambda r: r.update(joints=[dict(r["joints"][0], name=f"j{i}") for i in range(33)]), "MAX_JOINTS"),
    robot_case("arc-angle-huge", set_in("links.2.hulls.0", {"name": "arc", "arc_segment": {
        "radius_inner": 0.5, "radius_outer": 0.6, "width": 0.1, "angle_start_deg": 1e300, "angle_end_deg": 1e300}}),
               "angle_start_deg"),
    params_case("point-smoothing-huge", {"point_smoothing_m": 1e308}, "point_smoothing_m"),
    ablation_case("runs-limit", lambda a: a.update(eps_ub=[0.01 * (i + 1) for i in range(40)], movements={"count": 1000}),
                  "MAX_ABLATION_RUNS"),
    ablation_case("quick-runs-limit", set_in("quick.count", 40_000), "quick:", "MAX_ABLATION_RUNS"),
    movements_case("long-movement", edited(MOVEMENTS, set_in("movements.0.segments_rad_s", [[0.1, 0.0, 0.0]] * 601)),
                   "MAX_MOVEMENT_DURATION_S"),
    movements_case("long-settings", edited(MOVEMENTS, set_in("settings", {"segments": 2, "segment_duration_s": 600.0,
                                                                          "speed_max_rad_s": 0.25})),
                   "MAX_MOVEMENT_DURATION_S"),
    movements_case("too-many-segments", edited(MOVEMENTS, set_in("movements.0.segments_rad_s", [[0.1, 0.0, 0.0]] * 1001)),
                   "segments_rad_s"),
    ("movements-set-duration", {"m.yaml": compact({"seed": 1, "settings": {"segments": 1, "segment_duration_s": 600.0,
                                                                          "speed_max_rad_s": 0.25},
                                                   "movements": [{"index": i, "segments_rad_s": [[0, 0, 0]]}
                                                                 for i in range(170)]})},
     ["evaluate", "--movements", "{tmp}/m.yaml", "--out", "{tmp}/out"], ("MAX_SET_DURATION_S",)),
    ("cli-movements-segments", {}, ["movements", "--segments", "1001", "--out", "{tmp}/m.yaml"], ("--segments",)),
    ("cli-movements-duration", {}, ["movements", "--segments", "300", "--segment-s", "2.5", "--out", "{tmp}/m.yaml"],
     ("MAX_MOVEMENT_DURATION_S",)),
    ("cli-movements-file-too-large", {}, ["movements", "--count", "1000", "--out", "{tmp}/m.yaml"], ("MAX_CONFIG_BYTES",)),
    ("cli-evaluate-count", {}, ["evaluate", "--count", "100001", "--out", "{tmp}/out"], ("MAX_MOVEMENTS",)),
    ("cli-evaluate-set-duration", {}, ["evaluate", "--count", "20000", "--out", "{tmp}/out"], ("MAX_SET_DURATION_S",)),
    ("cli-tune-calls", {}, [*TUNE, "--calls", "1000000000"], ("--calls", "MAX_TUNING_CALLS")),
    ("cli-tune-initial-points-limit", {}, [*TUNE, "--calls", "1000", "--initial-points", "5000"],
     ("--initial-points", "MAX_TUNING_CALLS")),
    ("cli-study-participants", {}, ["study", "--participants", "1000000000", "--out", "{tmp}/out"],
     ("--participants", "MAX_PARTICIPANTS")),
    ("cli-study-trials", {}, ["study", "--trials", "1000", "--out", "{tmp}/out"], ("--trials", "MAX_TRIALS")),
    study_case("targets-count", set_in("targets.count", 1_000_000), "targets.count", "MAX_TARGETS"),
    study_case("targets-draws", set_in("targets.max_draws", 10_000_000), "targets.max_draws", "MAX_TARGET_DRAWS"),
    study_case("clearance-reversed", set_in("targets", STUDY["targets"] | {"clearance_low_m": 0.09, "clearance_high_m": 0.04}),
               "clearance_low_m", "below clearance_high_m"),
    study_case("clearance-equal", set_in("targets", STUDY["targets"] | {"clearance_low_m": 0.05, "clearance_high_m": 0.05}),
               "clearance_low_m"),
    study_case("clearance-beyond-limit", set_in("targets.clearance_high_m", 5.0), "MAX_TARGET_CLEARANCE_M"),
    study_case("clearance-unachievable", set_in("targets", STUDY["targets"] | {"clearance_low_m": 0.9, "clearance_high_m": 1.0}),
               "TARGET_PROBE_DRAWS", "0.9 to 1 m from an obstacle"),
    study_case("clearance-too-few-draws", set_in("targets", STUDY["targets"] | {"clearance_low_m": 0.9, "clearance_high_m": 1.0,
                                                                              "max_draws": 300}),
               "found only 0 of 6 target poses", "m from obstacles"),
    pipeline_case("tuning-calls-limit", set_in("tuning.calls", 10**9), "tuning.calls", "MAX_TUNING_CALLS"),
    pipeline_case("evaluation-count-limit", set_in("evaluation.count", 10**9), "evaluation.count", "MAX_MOVEMENTS"),
    pipeline_case("study-participants-limit", set_in("study.participants", 10**9), "study.participants", "MAX_PARTICIPANTS"),
    pipeline_case("quick-calls-limit", set_in("quick.tuning", {"calls": 10**9}), "MAX_TUNING_CALLS", quick=True),
    ablation_case("movements-count-limit", set_in("movements.count", 10**9), "movements.count", "MAX_MOVEMENTS"),
]

# Item 4: every check before any work (the out folder stays absent).
EARLY = [
    tuning_case("random-state-negative", set_in("random_state", -1), "random_state"),
    tuning_case("random-state-huge", set_in("random_state", 2**40), "random_state", "MAX_RANDOM_STATE"),
    tuning_case("calls-limit", set_in("calls", 10**6), "calls", "MAX_TUNING_CALLS"),
    study_case("max-duration-huge", set_in("max_duration_s", 1e308), "max_duration_s", "MAX_TRIAL_DURATION_S"),
    study_case("delay-huge", set_in("population.delay_s", {"low": 0.1, "high": 1e6}), "delay_s", "MAX_REACTION_DELAY_S"),
    study_case("delay-beyond-trial", lambda s: s.update(max_duration_s=0.35, hold_s=0.1), "population.delay_s", "max_duration_s"),
    study_case("hold-beyond-trial", set_in("hold_s", 30.0), "hold_s", "max_duration_s"),
    study_case("seed-negative", set_in("seed", -1), "seed"),
    ablation_case("quick-eps-too-large", set_in("quick.eps_ub", [5.0]), "quick.eps_ub", "eps_ub"),
    ablation_case("quick-eps-negative", set_in("quick.eps_ub", [-0.01]), "quick.eps_ub", "positive"),
    ablation_case("quick-eps-repeated", set_in("quick.eps_ub", [0.01, 0.01]), "quick.eps_ub", "listed twice"),
    ablation_case("quick-eps-empty", set_in("quick.eps_ub", []), "quick.eps_ub"),
    ablation_case("quick-count-limit", set_in("quick.count", 10**9), "quick.count", "MAX_MOVEMENTS"),
    ablation_case("seed-negative", set_in("movements.seed", -1), "movements.seed"),
    ("cli-evaluate-scheduler-unreachable", {}, [*EVALUATE, "--executor", "dask", "--scheduler", UNREACHABLE],
     ("--scheduler", "cannot connect")),
    ("cli-tune-scheduler-unreachable", {}, [*TUNE, "--executor", "dask", "--scheduler", UNREACHABLE],
     ("--scheduler", "cannot connect")),
    ("cli-study-scheduler-unreachable", {}, ["study", "--out", "{tmp}/out", "--executor", "dask", "--scheduler", UNREACHABLE],
     ("--scheduler", "cannot connect")),
    ("cli-ablate-scheduler-unreachable", {}, ["ablate", "--out", "{tmp}/out", "--executor", "dask", "--scheduler", UNREACHABLE],
     ("--scheduler", "cannot connect")),
    ("cli-reproduce-scheduler-unreachable", {},
     ["reproduce", "--out", "{tmp}/out", "--executor", "dask", "--scheduler", UNREACHABLE], ("--scheduler", "cannot connect")),
    ("cli-scheduler-without-port", {}, [*EVALUATE, "--executor", "dask", "--scheduler", "tcp://127.0.0.1"],
     ("--scheduler", "tcp://HOST:PORT")),
]

# Item 6: YAML 1.2 numbers; strings and booleans where a number belongs stay refused.
NUMBERS = [
    # As text: yaml.safe_dump writes the string "1e5" unquoted (a string in YAML 1.1).
    params_case("quoted-exponent", 'S: "1e5"\n', "S"),
    params_case("bool-slack", {"S": True}, "S"),
    params_case("quoted-eps", "eps_ub: '1e-3'\n", "eps_ub"),
    params_case("quoted-dot-five", "eps_ub: '.5'\n", "eps_ub"),
    ("params-quoted-16", {"p.yaml": 'N: "16"\n', "m.yaml": MOVEMENTS},
     ["simulate", "--controller", "predictive", "--movements", "{tmp}/m.yaml", "--params", "{tmp}/p.yaml", "--out", "{tmp}/out"],
     ("N",)),
    ("params-yaml-true", {"p.yaml": "S: true\n", "m.yaml": MOVEMENTS},
     ["simulate", "--controller", "predictive", "--movements", "{tmp}/m.yaml", "--params", "{tmp}/p.yaml", "--out", "{tmp}/out"],
     ("S",)),
    ("params-exponent-for-int", {"p.yaml": "N: 1.6e1\n", "m.yaml": MOVEMENTS},
     ["simulate", "--controller", "predictive", "--movements", "{tmp}/m.yaml", "--params", "{tmp}/p.yaml", "--out", "{tmp}/out"],
     ("N",)),
    ("params-exponent-out-of-range", {"p.yaml": "S: 1e13\n", "m.yaml": MOVEMENTS},
     ["simulate", "--controller", "predictive", "--movements", "{tmp}/m.yaml", "--params", "{tmp}/p.yaml", "--out", "{tmp}/out"],
     ("S",)),
]

# Item 8: nothing silently ignored, every magnitude bounded.
IGNORED = [
    ("cli-evaluate-count-with-movements", {"m.yaml": MOVEMENTS},
     ["evaluate", "--movements", "{tmp}/m.yaml", "--count", "5", "--out", "{tmp}/out"], ("--count", "--movements")),
    ("cli-evaluate-seed-with-movements", {"m.yaml": MOVEMENTS},
     ["evaluate", "--movements", "{tmp}/m.yaml", "--seed", "5", "--out", "{tmp}/out"], ("--seed", "--movements")),
    ("cli-tune-count-with-movements", {"m.yaml": MOVEMENTS},
     ["tune", "--controller", "baseline", "--movements", "{tmp}/m.yaml", "--count", "5", "--out", "{tmp}/out"],
     ("--count", "--movements")),
    ("cli-evaluate-scheduler-local", {}, [*EVALUATE, "--scheduler", UNREACHABLE], ("--scheduler", "--executor dask")),
    ("cli-tune-scheduler-local", {}, [*TUNE, "--executor", "local", "--scheduler", UNREACHABLE],
     ("--scheduler", "--executor dask")),
    ("cli-study-scheduler-local", {}, ["study", "--out", "{tmp}/out", "--scheduler", UNREACHABLE], ("--scheduler",)),
    ("cli-ablate-scheduler-local", {}, ["ablate", "--out", "{tmp}/out", "--scheduler", UNREACHABLE], ("--scheduler",)),
    ("cli-reproduce-scheduler-local", {}, ["reproduce", "--out", "{tmp}/out", "--scheduler", UNREACHABLE], ("--scheduler",)),
    ("cli-initial-points-above-calls", {}, [*TUNE, "--calls", "3", "--initial-points", "5"], ("--initial-points", "3 calls")),
    ("cli-initial-points-above-config-calls", {}, [*TUNE, "--initial-points", "41"], ("--initial-points", "40 calls")),
    ("cli-teleop-study-params", {"st.yaml": STUDY, "p.yaml": {"N": 16}}, [*TELEOP_STUDY, "--params", "{tmp}/p.yaml"],
     ("--params", "--study")),
    ("cli-teleop-free-drive-baseline-params", {"p.yaml": {"N": 16}},
     ["teleop", "--port", "0", "--baseline-params", "{tmp}/p.yaml"], ("--baseline-params", "only with --study")),
    ablation_case("variant-sets-N", set_in("variants.baseline.params", {"N": 8}), "variants.baseline.params", "sets N"),
    ablation_case("variant-sets-S", set_in("variants.predictive.params", {"S": 1.0}), "variants.predictive.params", "sets S"),
    ablation_case("variant-sets-eps", set_in("variants.baseline.params", {"eps_ub": 0.05}), "sets eps_ub"),
    metrics_case("d-min-huge", set_in("d_min_m", 1e308), "d_min_m", "MAX_D_MIN_M"),
    metrics_case("penalty-huge", set_in("collision_penalty", 1e308), "collision_penalty", "MAX_COST_FACTOR"),
    metrics_case("weight-huge", set_in("weights.d_ob_m", 1e308), "weights.d_ob_m", "MAX_COST_FACTOR"),
    metrics_case("scale-huge", set_in("scales.t_c_ms", 1e308), "scales.t_c_ms", "MAX_COST_FACTOR"),
    study_case("tolerance-huge", set_in("tolerance_rad", 1e308), "tolerance_rad", "MAX_TOLERANCE_RAD"),
    study_case("tolerance-above-target-angle", set_in("tolerance_rad", 0.5), "tolerance_rad", "min_angle_rad"),
    study_case("gain-huge", set_in("population.gain_per_s", {"low": 0.5, "high": 1e308}), "MAX_GAIN_PER_S"),
    study_case("noise-huge", set_in("population.noise_rad_s", {"low": 0.0, "high": 1e3}), "MAX_STICK_RAD_S"),
    study_case("saturation-huge", set_in("population.saturation_rad_s", {"low": 0.1, "high": 1e3}), "MAX_STICK_RAD_S"),
    study_case("target-angle-huge", set_in("targets.min_angle_rad", 1e308), "targets.min_angle_rad"),
    pipeline_case("t-c-weight-huge", set_in("tuning.t_c_weight", 1e308), "t_c_weight", "MAX_COST_FACTOR"),
    pipeline_case("seed-negative", set_in("evaluation.seed", -1), "evaluation.seed"),
    movements_case("seed-huge", edited(MOVEMENTS, set_in("seed", 2**64)), "seed"),
]

CASES = BOUNDED + EARLY + NUMBERS + IGNORED

@pytest.mark.parametrize("files, argv, fragments", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys, files, argv, fragments):
    assert_refused_in_one_line(tmp_path, monkeypatch, capsys, files, argv, fragments)
    assert not (tmp_path / "out").exists()


def test_the_corpus_is_large_and_unique():
    ids = [c[0] for c in CASES]
    assert len(ids) == len(set(ids))
    assert len(CASES) >= 60
    assert all(len(part) >= 5 for part in (BOUNDED, EARLY, NUMBERS, IGNORED))


# ---------------------------------------------------------------------------- parse time


def densest_files(tmp: Path) -> dict[str, Path]:
    """Files just under MAX_CONFIG_BYTES in the forms that parse slowest (many tiny values)."""
    n = limits.MAX_CONFIG_BYTES - 16
    texts = {
        "flat-flow-list": "x: [" + ",".join(["1"] * (n // 2)) + "]\n",
        "nested-flow-lists": "x: [" + ",".join(["[1]"] * (n // 4)) + "]\n",
        "block-list": "x:\n" + "- 1\n" * (n // 4),
        "deepest-lists": "x: [" + ",".join([nested(limits.MAX_YAML_DEPTH - 3)] * (n // (2 * limits.MAX_YAML_DEPTH))) + "]\n",
        "aliases-to-the-budget": "a: &a [" + ",".join(["1"] * 440) + "]\nb: [" + ",".join(["*a"] * 450) + "]\n",
    }
    paths = {}
    for name, text in texts.items():
        assert len(text.encode()) <= limits.MAX_CONFIG_BYTES
        paths[name] = tmp / f"{name}.yaml"
        paths[name].write_text(text)
    return paths


def _expanded(node: yaml.Node, memo: dict[int, int]) -> int:
    """Values under ``node`` with every alias expanded (an oracle independent of the loader's)."""
    if id(node) not in memo:
        children = (node.value if isinstance(node, yaml.SequenceNode)
                    else [c for kv in node.value for c in kv] if isinstance(node, yaml.MappingNode) else [])
        memo[id(node)] = 1 + sum(_expanded(c, memo) for c in children)
    return memo[id(node)]


def test_the_largest_accepted_files_are_read_with_bounded_work(tmp_path):
    """The densest files under the limits are accepted, and the work of reading them is bounded
    by the limits: at most one parser event per byte, at most MAX_YAML_NODES values with the
    aliases expanded. (Bounded by work, not by seconds: a loaded machine stretches any clock;
    the parse's time is measured in docs/reliability.md.)"""
    for name, path in densest_files(tmp_path).items():
        read_yaml(path)
        text = path.read_text()
        events = sum(1 for _ in yaml.parse(text, Loader=yaml.SafeLoader))
        assert events <= limits.MAX_CONFIG_BYTES, name
        assert _expanded(yaml.compose(text, Loader=yaml.SafeLoader), {}) <= limits.MAX_YAML_NODES, name


def test_the_largest_movement_file_written_reads_back(tmp_path):
    """A set as large as ``igtbench movements`` writes is read back (the limit refuses larger sets)."""
    from igtbench.sim.movements import generate_movements, load_movements, save_movements

    save_movements(generate_movements(250, 2), tmp_path / "m.yaml")
    assert len(load_movements(tmp_path / "m.yaml")) == 250


# ---------------------------------------------------------------------------- YAML 1.2 numbers

FORMS = [("1e-3", 1e-3), ("1.8e5", 1.8e5), ("1E5", 1e5), (".5", 0.5), ("-2.5E-2", -0.025), ("+1e2", 100.0), ("3.", 3.0)]


@pytest.mark.parametrize("text, value", FORMS, ids=[f[0] for f in FORMS])
def test_yaml_1_2_number_forms_are_numbers(tmp_path, text, value):
    path = tmp_path / "x.yaml"
    path.write_text(f"x: {text}\n")
    got = read_yaml(path)["x"]
    assert isinstance(got, float) and got == pytest.approx(value)


@pytest.mark.parametrize("text, value", [("'1e-3'", "1e-3"), ('"16"', "16"), ("true", True), ("16", 16), ("1e", "1e"),
                                         ("e5", "e5"), ("1.2.3", "1.2.3")])
def test_other_scalars_keep_their_type(tmp_path, text, value):
    path = tmp_path / "x.yaml"
    path.write_text(f"x: {text}\n")
    assert read_yaml(path)["x"] == value and type(read_yaml(path)["x"]) is type(value)


def test_exponents_in_controller_params(tmp_path):
    from igtbench.control.registry import load_params

    path = tmp_path / "p.yaml"
    path.write_text("S: 1.8e5\neps_ub: 1e-2\nd_lb: 1E-1\n")
    prm = load_params(path, "predictive")
    assert (prm.S, prm.eps_ub, prm.d_lb) == (1.8e5, 0.01, 0.1)


def test_exponents_in_tuning_config(tmp_path):
    from igtbench.experiments.tuning import load_tuning_config

    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(TUNING).replace("100.0", "1e2").replace("10000000.0", "1E7"))
    assert "1e2" in path.read_text() and "1E7" in path.read_text()
    cfg = load_tuning_config(path)
    assert (cfg.search.S.low, cfg.search.S.high) == (1e2, 1e7)


def test_exponents_in_ablation_config(tmp_path):
    from igtbench.experiments.ablation import load_ablation_config

    data = edited(ABLATION, lambda a: a.pop("scenes"))
    text = yaml.safe_dump(data).replace("180000.0", "1.8e5")
    text += f"scenes: {{clinical: {{robot: {ROBOT_PATH}, scenario: {SCENARIO_PATH}}}}}\n"
    (tmp_path / "a.yaml").write_text(text.replace("eps_ub:\n- 0.0052", "eps_ub:\n- 5.2e-3"))
    cfg, _ = load_ablation_config(tmp_path / "a.yaml")
    assert cfg.S == 1.8e5 and cfg.eps_ub[0] == 5.2e-3


def test_exponents_in_study_and_metrics_configs(tmp_path):
    from igtbench.experiments.metrics import load_metrics_config
    from igtbench.sim.operators import load_study_config

    (tmp_path / "st.yaml").write_text(yaml.safe_dump(STUDY) + "")
    text = (tmp_path / "st.yaml").read_text().replace("tolerance_rad: 0.035", "tolerance_rad: 3.5e-2")
    (tmp_path / "st.yaml").write_text(text.replace("limit_fraction: 0.8", "limit_fraction: .8"))
    cfg = load_study_config(tmp_path / "st.yaml")
    assert cfg.tolerance_rad == 0.035 and cfg.targets.limit_fraction == 0.8
    (tmp_path / "mc.yaml").write_text(yaml.safe_dump(METRICS).replace("d_min_m: 0.025", "d_min_m: 2.5e-2"))
    assert load_metrics_config(tmp_path / "mc.yaml").d_min_m == 0.025


def test_exponents_in_movement_files(tmp_path):
    from igtbench.sim.movements import load_movements

    (tmp_path / "m.yaml").write_text("seed: 2\nsettings: {segments: 1, segment_duration_s: 1E0, speed_max_rad_s: .25}\n"
                                     "movements:\n- {index: 0, segments_rad_s: [[1e-1, -2.5e-2, 0]]}\n")
    mset = load_movements(tmp_path / "m.yaml")
    assert mset.settings.speed_max_rad_s == 0.25 and mset.movements[0].segments_rad_s.tolist() == [[0.1, -0.025, 0.0]]


def test_the_shipped_configs_read_as_before():
    """The extra float forms change nothing the shipped files hold."""
    from igtbench.defaults import CONFIG_DIR, EXPERIMENTS_DIR

    for path in [*CONFIG_DIR.rglob("*.yaml"), *EXPERIMENTS_DIR.rglob("*.yaml")]:
        assert read_yaml(path) == yaml.safe_load(path.read_text(encoding="utf-8")), path


ROBOT_PATH = str(Path(__file__).resolve().parent.parent / "configs" / "robot" / "carm.yaml")
SCENARIO_PATH = str(Path(__file__).resolve().parent.parent / "configs" / "scenario" / "clinical.yaml")


# ---------------------------------------------------------------------------- OS errors name the file


def _fail_with(code: int):
    def fail(*args, **kwargs):
        raise OSError(code, __import__("os").strerror(code))  # no file name, as a failed write() has none
    return fail


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EACCES, errno.EROFS, errno.EDQUOT],
                         ids=["ENOSPC", "EACCES", "EROFS", "EDQUOT"])
def test_an_os_error_on_write_names_the_file(tmp_path, monkeypatch, capsys, code):
    monkeypatch.setattr("igtbench.io.os.replace", _fail_with(code))
    out = tmp_path / "m.yaml"
    rc, _, err = run_main(["movements", "--count", "1", "--out", str(out)], monkeypatch, capsys)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2 and len(lines) == 1, err
    assert lines[0].startswith(f"error: {out}: ") and errno.errorcode[code] in lines[0], lines[0]
    assert list(tmp_path.iterdir()) == [], "the temporary file was left behind"


def test_an_os_error_in_the_call_log_names_it(tmp_path, monkeypatch):
    from igtbench.experiments.tuning import _append_call

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr("igtbench.experiments.tuning.os.fdopen", full)
    with pytest.raises(OSError) as info:
        _append_call(tmp_path / "calls.jsonl", {"call": 0})
    assert info.value.filename == str(tmp_path / "calls.jsonl")


def test_the_entry_point_line_of_an_os_error():
    from igtbench.cli import os_error_line

    assert os_error_line(OSError(errno.ENOSPC, "No space left on device", "out/metrics.csv")) == \
        "out/metrics.csv: No space left on device (ENOSPC)"
    assert os_error_line(OSError(errno.EXDEV, "Invalid cross-device link", "a", None, "b")) == \
        "a: b: Invalid cross-device link (EXDEV)"
    assert os_error_line(OSError("no errno")) == "no errno"


# ---------------------------------------------------------------------------- warnings: one line, then the work


class _Stop(Exception):
    """Stands in for the work, which these tests do not need."""


def _stop(*args, **kwargs):
    raise _Stop


def test_resume_of_an_empty_folder_warns(tmp_path, monkeypatch, capsys, caplog):
    monkeypatch.setattr("igtbench.experiments.tuning.tune", _stop)
    with caplog.at_level(logging.WARNING), pytest.raises(_Stop):
        run_main(["tune", "--controller", "baseline", "--count", "1", "--resume", "--out", str(tmp_path / "t")],
                 monkeypatch, capsys)
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and warnings[0].startswith("--resume:") and "no tune to resume" in warnings[0]


def test_calls_below_the_configs_initial_points_warns(tmp_path, monkeypatch, capsys, caplog):
    monkeypatch.setattr("igtbench.experiments.tuning.tune", _stop)
    with caplog.at_level(logging.WARNING), pytest.raises(_Stop):
        run_main(["tune", "--controller", "baseline", "--count", "1", "--calls", "3", "--out", str(tmp_path / "t")],
                 monkeypatch, capsys)
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "n_initial_points (10)" in warnings[0], warnings


def test_a_valid_tune_command_does_not_warn(tmp_path, monkeypatch, capsys, caplog):
    monkeypatch.setattr("igtbench.experiments.tuning.tune", _stop)
    with caplog.at_level(logging.WARNING), pytest.raises(_Stop):
        run_main(["tune", "--controller", "baseline", "--count", "1", "--calls", "4", "--initial-points", "2",
                  "--out", str(tmp_path / "t")], monkeypatch, capsys)
    assert not [r for r in caplog.records if r.levelno >= logging.WARNING]


def test_a_reachable_scheduler_passes_the_check():
    import socket

    from igtbench.cli.common import check_scheduler

    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        check_scheduler(f"tcp://127.0.0.1:{server.getsockname()[1]}")
        check_scheduler(f"127.0.0.1:{server.getsockname()[1]}")
    with pytest.raises(ConfigError, match="--scheduler: cannot connect"):
        check_scheduler(UNREACHABLE)


def test_the_limits_are_named_constants():
    """Every limit an error names is a constant of igtbench/limits.py."""
    named = {name for name in dir(limits) if name.isupper()}
    for case in CASES:
        for fragment in case[3]:
            if fragment.startswith(("MAX_", "TARGET_")):
                assert fragment.strip() in named, fragment


def test_what_is_written_reads_back(tmp_path):
    """A kept config copy quotes the strings that YAML 1.2 would read as numbers."""
    from igtbench.config import read_config
    from igtbench.io import keep_configs

    robot = edited(ROBOT, set_in("name", "1e5"))
    (tmp_path / "r.yaml").write_text('name: "1e5"\n' + yaml.safe_dump({k: v for k, v in robot.items() if k != "name"}))
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(SCENARIO))
    keep_configs(tmp_path / "run", tmp_path / "r.yaml", tmp_path / "s.yaml")
    assert read_config(tmp_path / "run" / "robot.yaml")["name"] == "1e5"
    assert read_config(tmp_path / "run" / "robot.yaml") == read_config(tmp_path / "r.yaml")


def test_an_os_error_saving_a_figure_names_it(tmp_path, monkeypatch):
    from igtbench.report.plots import plt, save

    fig = plt.figure()
    monkeypatch.setattr(type(fig), "savefig", _fail_with(errno.ENOSPC))
    with pytest.raises(OSError) as info:
        save(fig, tmp_path / "fig.png")
    assert info.value.filename == str(tmp_path / "fig.png") and info.value.errno == errno.ENOSPC
