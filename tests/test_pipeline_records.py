"""The pipeline's typed records and its file's schema: a tune summary reads back what its manifest
holds, Table II shows what was published and only that, the README leaves out the stages that
did not run, and a bad stages list is refused."""

from __future__ import annotations

import json
import math

import pytest

from igtbench.config import ConfigError, parse_model
from igtbench.experiments.paper_report import fill_template
from igtbench.experiments.pipeline_config import Pipeline, load_pipeline, load_reference
from igtbench.experiments.tune_summary import TunedParams, TuneRecord, TuneSummary, read_tune_summary, table_ii, table_ii_markdown

SAFE = {"feasible_calls": 3, "best_feasible": True, "best_events": 0, "best_runs": 20, "best_event_ucb": 0.139,
        "best_table_i_cost": 0.21}
PAPER = {"best_call": 2, "best_cost": 0.4379, "best": {"N": 16, "S": 119993.16, "eps_ub": 0.0337}, "at_bound": ["S"],
         "calls": 3, "best_initial_cost": 0.7593, "best_gp_cost": math.nan, "gp_improved_on_initial_points": False}


@pytest.mark.parametrize("data", [PAPER, SAFE | PAPER], ids=["paper", "safe"])
def test_a_tune_summary_reads_back_its_manifest_json(tmp_path, data) -> None:
    (tmp_path / "manifest.json").write_text(json.dumps({"summary": data}))
    summary = read_tune_summary(tmp_path)
    assert summary.best == TunedParams(N=16, S=119993.16, eps_ub=0.0337)
    assert (summary.safe is not None) == ("best_feasible" in data)
    assert json.dumps(summary.to_json()) == json.dumps(data)  # keys in the same order, NaN kept


def test_a_damaged_tune_summary_is_one_line(tmp_path) -> None:
    (tmp_path / "manifest.json").write_text(json.dumps({"summary": PAPER | {"best_cost": "low"}}))
    with pytest.raises(ConfigError, match="summary.*best_cost") as err:
        read_tune_summary(tmp_path)
    assert "\n" not in str(err.value)
    (tmp_path / "manifest.json").write_text("{")
    with pytest.raises(ConfigError, match="not the manifest of a finished tune"):
        read_tune_summary(tmp_path)


def test_table_ii_shows_published_values_only_where_there_are_some() -> None:
    summary = TuneSummary.from_json(PAPER)
    tunes = [TuneRecord("baseline", "N = 16", 0, summary), TuneRecord("predictive", "N = 16", 0, summary)]
    reference = {"baseline": TunedParams(N=16, S=1.1e5, eps_ub=0.12)}
    text = table_ii_markdown(table_ii(tunes, reference))
    baseline, predictive = (line for line in text.splitlines() if line.startswith(("| baseline", "| predictive")))
    assert "16 (16)" in baseline and "0.034 (0.12)" in baseline
    assert "(" not in predictive.split("|")[3] and "0.034 |" in predictive


def test_the_readme_leaves_out_the_sections_of_stages_that_did_not_run() -> None:
    template = "head $a\n<!-- section tuning -->\ntuned $b\n<!-- section study -->\nstudied $c\n<!-- section tuning -->\ntail\n"
    assert fill_template(template, {"tuning"}, {"a": "1", "b": "2"}) == "head 1\ntuned 2\ntail\n"
    assert fill_template(template, set(), {"a": "1"}) == "head 1\n"


def test_the_shipped_pipelines_run_every_stage_and_read_the_paper_reference() -> None:
    pipe = load_pipeline()
    assert pipe.stages == ["tuning", "evaluation", "study", "factorial"]
    reference = load_reference(pipe)
    assert reference.table_iii_vr.collisions_pct == {"baseline": 6.3, "predictive": 0.0}
    assert set(reference.table_iii_sim.controllers) == {"baseline", "predictive"}


@pytest.mark.parametrize(("stages", "message"), [
    (["study"], "add tuning"), (["factorial", "tuning"], "in the order"), (["tuning", "tuning"], "twice")])
def test_a_bad_stages_list_is_refused(stages, message) -> None:
    data = {"tuning": {}, "evaluation": {}, "stages": stages}
    with pytest.raises(ConfigError, match=message):
        parse_model(Pipeline, data, "pipe.yaml")


def test_a_pipeline_without_tuning_has_no_tunes() -> None:
    pipe = parse_model(Pipeline, {"tuning": {}, "evaluation": {}, "stages": ["factorial"]}, "pipe.yaml")
    assert pipe.tune_runs == [] and not pipe.runs("study")
