"""The paper's user study with people: the protocol of ``igtbench study``, driven by a person.

A participant does every trial of ``configs/study.yaml`` (the same targets, from
:func:`igtbench.sim.operators.choose_targets`) with both controllers, one block per controller, in
the counterbalanced order of :func:`igtbench.experiments.study.first_controller` applied to the participant's
number in the folder (the first participant of a folder is number 0, the next 1, ...). The page
only ever names the controllers "A" (the participant's first block) and "B". A trial ends like a
simulated one (:class:`igtbench.sim.operators.OperatorTrial`): within ``tolerance_rad`` of the target
for ``hold_s``, or at ``max_duration_s``; a collision is counted, not a reason to stop.

The folder (``human_study.json`` marks it) accumulates participants:

- ``runs/<controller>_<index>.json``: one record per finished trial, the same record as a
  simulated trial (metrics, outcome, prediction-error sums), plus the participant's ID and the
  A/B label; index = participant number * trials + trial, as in the simulated study;
- ``trials/<controller>_<index>/``: the trial as ``igtbench simulate`` writes a run
  (trajectory.csv/npz, summary.json, plots, manifest.json) plus ``stick.csv`` (the stick trace);
- ``trials.csv``: rewritten atomically (whole file to a temporary one, then renamed) after every
  finished trial, in the columns of ``igtbench study``; ``targets.csv``; ``participants.csv``,
  where a participant is written at their first finished trial (so a server started, or a trial
  cut short, never takes a number and shifts the counterbalancing);
- ``incomplete.csv`` and ``incomplete/``: trials cut short (tab closed, Ctrl-C): recorded, but
  excluded from trials.csv and every metric; the participant redoes that trial on resume.

Rerunning the same participant ID in the same folder resumes at their first unfinished trial;
a participant who has finished every trial is refused in one line.
"""

from __future__ import annotations

import re
import time
import weakref
from collections.abc import Callable, Mapping
from concurrent.futures import Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypedDict

import numpy as np
import pandas as pd

from igtbench.config import ConfigError, config_digest
from igtbench.control.controllers import ControllerParams
from igtbench.control.margins import margins_of
from igtbench.control.points import PointModel
from igtbench.control.registry import BUILT_IN, entry, make_controller
from igtbench.experiments.metrics import trajectory_metrics
from igtbench.experiments.prediction import point_model_params, run_error_sums
from igtbench.experiments.study import (
    STUDY,
    first_controller,
    joint_columns,
    load_results,
    presentation_order,
    trials_frame,
    write_study_report,
)
from igtbench.experiments.task import RunRecord
from igtbench.folder import RunFolder, Stage, controller_run_name
from igtbench.io import write_atomic, write_json
from igtbench.model.robot import Robot
from igtbench.model.specs import DEFAULT_ROBOT, DEFAULT_SCENARIO
from igtbench.model.world import World, build_world
from igtbench.sim.operators import (
    OperatorTrial,
    StudyConfig,
    TaskGoal,
    choose_targets,
    task_error,
    within,
)
from igtbench.sim.simulator import Trajectory
from igtbench.teleop.record import write_live_run
from igtbench.teleop.session import Session

MARKER = "human_study.json"
HUMAN_STUDY = Stage("human-study", MARKER, (MARKER,), precedence=40, noun="human study",
                    rerun_hint="use the same files, or choose another --out",
                    spec_hint=f"delete the folder's {MARKER} only if you mean to start it afresh",
                    run_hint="delete it to redo that trial", run_name=controller_run_name, numbers=STUDY.numbers,
                    flags=STUDY.flags, objects=STUDY.objects)
LABELS = ("A", "B")
ID_PATTERN = re.compile(r"[A-Za-z0-9_-]{1,32}")
REFERENCE: dict[str, float] | None = None  # no paper column in a human study's collision table
TITLE = "Table III (study with people)"  # never the simulated, virtual-operator study's title


class HumanTrial(OperatorTrial):
    """A person on the stick toward one target: the simulated trial's end and outcome rules
    (:meth:`finished`, :meth:`outcome`), fed with the pose of every sample by :meth:`observe`."""

    def __init__(self, index: int, target_q: np.ndarray, robot: Robot, cfg: StudyConfig, ts_s: float) -> None:
        self.index = index
        self.target_q = np.asarray(target_q, dtype=float)
        self.target = TaskGoal.at(robot, self.target_q)
        self.robot, self.cfg, self.ts_s = robot, cfg, ts_s
        self.hold_steps = int(round(cfg.hold_s / ts_s))
        self.errors_rad: list[float] = []
        self._inside: list[bool] = []
        # A person sees one target (the page shows no via pose): the target is the only goal.
        self._goals, self._goal = [self.target], 0

    def error_rad(self, q: np.ndarray) -> float:
        return float(np.linalg.norm(task_error(self.robot, q, self.target)))

    def observe(self, q: np.ndarray) -> None:
        """The pose at the start of a sample (as :meth:`OperatorTrial.desired_at` records it)."""
        e = task_error(self.robot, q, self.target)
        self.errors_rad.append(float(np.linalg.norm(e)))
        self._inside.append(within(self.robot, e, self.cfg))


@dataclass(frozen=True)
class PlannedTrial:
    """One trial of a participant: its place in their sequence and what it drives to."""

    number: int  # 0 .. 2 * trials - 1, in the order the participant does them
    controller: str
    label: str  # "A" or "B", all the page shows of the controller
    trial: int  # the study's trial (target) number
    index: int  # participant number * trials + trial
    target_q: np.ndarray

    @property
    def key(self) -> str:
        return f"{self.controller}_{self.index:04d}"


class HumanStudySpec(TypedDict):
    """What must not change between the participants of one folder (its human_study.json)."""

    kind: str  # "human"
    study: dict[str, Any]  # the StudyConfig's dump
    params: dict[str, dict[str, Any]]  # controller -> its parameters' dump
    d_min_m: float
    speed_max_rad_s: float
    robot: str | None
    scenario: str | None
    robot_sha256: str
    scenario_sha256: str


def study_spec(cfg: StudyConfig, params: Mapping[str, ControllerParams], d_min_m: float, speed_max_rad_s: float,
               robot: Path | None, scenario: Path | None) -> HumanStudySpec:
    """What must not change between the participants of one folder."""
    return {"kind": "human", "study": cfg.model_dump(), "params": {c: p.model_dump() for c, p in params.items()},
            "d_min_m": d_min_m, "speed_max_rad_s": speed_max_rad_s, "robot": str(robot) if robot else None,
            "scenario": str(scenario) if scenario else None,
            "robot_sha256": config_digest(robot or DEFAULT_ROBOT),
            "scenario_sha256": config_digest(scenario or DEFAULT_SCENARIO)}


class TrialResult(TypedDict):
    """What the page shows of the trial that just ended."""

    reached: bool
    time_to_target_s: float | None  # None: not reached
    duration_s: float
    collided: bool
    min_distance_m: float
    final_error_deg: float


class StudyFacts(TypedDict):
    """The study's fixed facts for the page."""

    participant_id: str
    trials: int
    tolerance_deg: float
    hold_s: float
    max_duration_s: float
    resumed_at: int


class StudyStatus(TypedDict):
    """Where the participant's session is, for the page (no controller names)."""

    phase: str
    number: int
    label: str
    trial: int
    error_deg: float
    within: bool
    elapsed_s: float
    result: TrialResult | None


def check_participant_id(pid: str) -> str:
    if not ID_PATTERN.fullmatch(pid):
        raise ConfigError(f"--participant: {pid!r} must be 1-32 letters, digits, '-' or '_'")  # repr: on one line
    return pid


class HumanStudy:
    """One participant's session in a study folder: plan, live trial state machine, recording.

    Phases: ``ready`` (a trial is shown, waiting for Start), ``running``, ``ended`` (the result is
    shown, waiting for Next), ``done`` (every trial finished).
    """

    def __init__(self, out_dir: Path, world: World, cfg: StudyConfig, params: Mapping[str, ControllerParams],
                 d_min_m: float, participant_id: str, speed_max_rad_s: float,
                 robot: Path | None = None, scenario: Path | None = None) -> None:
        self.out_dir, self.world, self.cfg, self.d_min_m = out_dir, world, cfg, d_min_m
        self.participant_id = check_participant_id(participant_id)
        self.params = params
        self._robot_file, self._scenario_file = robot or DEFAULT_ROBOT, scenario or DEFAULT_SCENARIO
        spec = study_spec(cfg, params, d_min_m, speed_max_rad_s, robot, scenario)
        self._prepare(spec)
        self.participant, self.registered = self._number()
        self.targets = choose_targets(world, cfg)
        order = presentation_order(self.participant, list(BUILT_IN))
        self.plan = [PlannedTrial(b * cfg.trials + j, c, LABELS[b], j, self.participant * cfg.trials + j,
                                  self.targets[j % len(self.targets)])
                     for b, c in enumerate(order) for j in range(cfg.trials)]
        todo = [p for p in self.plan if not (out_dir / "runs" / f"{p.key}.json").exists()]
        if not todo:
            raise ConfigError(f"--participant: '{participant_id}' has finished all {len(self.plan)} trials in "
                              f"{out_dir}; choose another participant ID")
        self.current = todo[0]
        self.resumed_at = self.current.number
        ctrls = {c: make_controller(c, world, params[c]) for c in BUILT_IN}
        self.sessions = {c: Session(world, ctrl, speed_max_rad_s, guard_m=d_min_m) for c, ctrl in ctrls.items()}
        # A finished trial is saved in a worker thread (its Fig. 5 replay included) while the loop
        # keeps serving the page, which queries the world's distances every tick: the saving gets
        # a distance model of its own (fcl's objects are moved in place by every query, so one
        # model shared by two threads mixed their poses up and once indexed past an array).
        self._replay_world = build_world(world.robot, world.scenario)
        self._point_models: dict[str, PointModel] = {}
        self.phase = "ready"
        self.result: TrialResult | None = None
        # Runs a trial folder's write (function, arguments): directly, or in the server's writing
        # process (its plots held the loop 234-280 ms when written in the saving thread).
        self.writer: Callable[..., Any] = lambda fn, *args: fn(*args)
        self._begin(self.current)

    # ------------------------------------------------------------------ folder

    def _prepare(self, spec: HumanStudySpec) -> None:
        """Create the folder or check that it holds this study, and hold its lock while this
        participant's session lasts."""
        folder = RunFolder(HUMAN_STUDY, self.out_dir)
        new = folder.stored_spec() is None
        folder.open(spec, refuse_finished=False, configs=(self._robot_file, self._scenario_file) if new else None)
        weakref.finalize(self, folder.close)
        write_atomic(self.out_dir / "targets.csv", pd.DataFrame(
            [{"trial": j, **joint_columns(t), "clearance_m": self.world.distances.min_distance(t)}
             for j, t in enumerate(choose_targets(self.world, self.cfg))]).to_csv(index=False, float_format="%.6g"))

    def _participants(self) -> pd.DataFrame:
        path = self.out_dir / "participants.csv"
        return pd.read_csv(path, dtype={"participant_id": str}) if path.exists() else pd.DataFrame(
            columns=["participant", "participant_id", "A", "B", "registered"])

    def _number(self) -> tuple[int, bool]:
        """The participant's number in this folder and whether they are registered. A new one
        gets the next free number, but is registered only at their first finished trial
        (:meth:`_register`): starting the server, or trials cut short, shift nobody's order."""
        table = self._participants()
        known = table[table.participant_id == self.participant_id]
        if len(known):
            return int(known.participant.iloc[0]), True
        return (int(table.participant.max()) + 1 if len(table) else 0), False

    def _register(self) -> None:
        """Write the participant into participants.csv (at their first finished trial)."""
        if self.registered:
            return
        table = self._participants()
        first = first_controller(self.participant)
        row = {"participant": self.participant, "participant_id": self.participant_id, "A": first,
               "B": next(c for c in BUILT_IN if c != first),
               "registered": time.strftime("%Y-%m-%dT%H:%M:%S")}
        table = pd.concat([table, pd.DataFrame([row])], ignore_index=True) if len(table) else pd.DataFrame([row])
        write_atomic(self.out_dir / "participants.csv", table.to_csv(index=False))
        self.registered = True

    # ------------------------------------------------------------------ live trial

    @property
    def session(self) -> Session:
        return self.sessions[self.current.controller]

    def _begin(self, planned: PlannedTrial) -> None:
        self.current = planned
        self.session.reset()
        self.trial = HumanTrial(planned.index, planned.target_q, self.world.robot, self.cfg, self.session.ts_s)
        self.n_steps = int(round(self.cfg.max_duration_s / self.session.ts_s))
        self.result = None
        self.phase = "ready"

    def start(self) -> None:
        if self.phase == "ready":
            self.phase = "running"

    def step(self, stick: np.ndarray) -> bool:
        """One sample of the running trial; True when it has just ended (then call :meth:`finish`)."""
        if self.phase != "running":
            return False
        k = self.session.steps
        self.trial.observe(self.session.q)
        self.session.step(stick)
        if self.trial.finished(k) or self.session.steps >= self.n_steps:
            self.phase = "ended"
            return True
        return False

    def finish(self) -> TrialResult:
        """Record the trial that just ended (runs/, trials/, trials.csv); returns what the page shows."""
        p, traj = self.current, self.session.trajectory(self.current.index)
        assert traj is not None  # a trial ends on a sample
        stick, brake = self.session.stick_trace(), self.session.brake_trace()
        outcome = self.trial.outcome()
        own = margins_of(self.session.controller.params)
        pe = run_error_sums(self._replay_world, traj, self._models_for(p.controller, traj),
                            np.nan if own is None else own.eps_ub_m, p.controller)
        record = RunRecord(p.controller, p.index, trajectory_metrics(traj, self.d_min_m), outcome, pe,
                           identity={"participant": self.participant, "trial": p.trial}).row().with_columns(
                               {"participant_id": self.participant_id, "label": p.label})
        self._save_trial(self.out_dir / "trials" / p.key, p, "finished", traj, stick, brake)
        self._register()
        write_json(self.out_dir / "runs" / f"{p.key}.json", record.to_json())
        results = load_results(self.out_dir)
        write_atomic(self.out_dir / "trials.csv", trials_frame(results).to_csv(index=False, float_format="%.9g"))
        self.result = {"reached": outcome["reached"],
                       "time_to_target_s": outcome["time_to_target_s"] if outcome["reached"] else None,
                       "duration_s": traj.steps * traj.ts_s, "collided": bool(record["collided"]),
                       "min_distance_m": traj.min_distance_m,
                       "final_error_deg": float(np.degrees(outcome["final_error_rad"]))}
        return self.result

    def next(self) -> None:
        """On to the participant's next unfinished trial (or ``done``)."""
        if self.phase != "ended":
            return
        todo = [q for q in self.plan if q.number > self.current.number
                and not (self.out_dir / "runs" / f"{q.key}.json").exists()]
        if todo:
            self._begin(todo[0])
        else:
            self.phase = "done"

    def abandon(self, reason: str, deferred: bool = False) -> Callable[[], None] | None:
        """A running trial cut short (page closed, Ctrl-C): record it as incomplete, show it again.
        ``deferred``: take the trial now and return its writing for the caller to run (in a
        saving thread; it touches nothing the live loop uses)."""
        if self.phase != "running":
            return None
        p = self.current
        traj = self.session.trajectory(p.index)
        stick, brake = self.session.stick_trace(), self.session.brake_trace()
        self._begin(p)
        write = lambda: self._write_incomplete(p, reason, traj, stick, brake)  # noqa: E731
        if deferred:
            return write
        write()
        return None

    def _write_incomplete(self, p: PlannedTrial, reason: str, traj: Trajectory | None, stick: np.ndarray,
                          brake: np.ndarray) -> None:
        folder = self.out_dir / "incomplete"
        n = len(list(folder.glob(f"{p.key}_*"))) if folder.is_dir() else 0
        name = f"{p.key}_{n}"
        if traj is not None:
            self._save_trial(folder / name, p, f"incomplete: {reason}", traj, stick, brake)
        path = self.out_dir / "incomplete.csv"
        rows = pd.read_csv(path).to_dict("records") if path.exists() else []
        rows.append({"participant": self.participant, "participant_id": self.participant_id, "trial": p.trial,
                     "controller": p.controller, "label": p.label, "order": 1 if p.label == "A" else 2,
                     "folder": f"incomplete/{name}" if traj is not None else "", "reason": reason,
                     "steps": 0 if traj is None else traj.steps, "recorded": time.strftime("%Y-%m-%dT%H:%M:%S")})
        write_atomic(path, pd.DataFrame(rows).to_csv(index=False))

    def _models_for(self, controller: str, traj: Trajectory) -> dict[str, PointModel]:
        """The other controller's point model on this run's plans (Fig. 5, as the simulated study)."""
        n = traj.plans.shape[1]
        models = {}
        for other in BUILT_IN:
            if other == controller:
                continue
            key = f"{other}|{n}"
            if key not in self._point_models:
                params = point_model_params(self.params[other], n)
                selection = entry(other).point_selection(params)
                if selection is None:
                    continue
                self._point_models[key] = PointModel.build(selection, self._replay_world, params)
            models[other] = self._point_models[key]
        return models

    def _save_trial(self, folder: Path, p: PlannedTrial, status: str, traj: Trajectory, stick: np.ndarray,
                    brake: np.ndarray) -> None:
        """The trial's folder, through :attr:`writer`; returns once it is written (the record that
        names it comes after it)."""
        done = self.writer(write_live_run, folder, traj, stick, self.params[p.controller],
                           self.sessions[p.controller].speed_max_rad_s, self._robot_file, self._scenario_file,
                           {"participant": self.participant, "participant_id": self.participant_id, "trial": p.trial,
                            "label": p.label, "status": status}, self.cfg.seed, brake)
        if isinstance(done, Future):
            done.result()  # waits in the saving thread, not on the loop (a failure is raised here)

    def write_report(self) -> None:
        """Table III (VR rows), the collision table and Fig. 5 once both controllers have trials."""
        report(self.out_dir, quiet=True)

    # ------------------------------------------------------------------ page

    def describe(self) -> StudyFacts:
        """The study's fixed facts for the page (no controller names)."""
        return {"participant_id": self.participant_id, "trials": len(self.plan),
                "tolerance_deg": float(np.degrees(self.cfg.tolerance_rad)), "hold_s": self.cfg.hold_s,
                "max_duration_s": self.cfg.max_duration_s, "resumed_at": self.resumed_at}

    def status(self) -> StudyStatus:
        p = self.current
        err = self.trial.error_rad(self.session.q)
        return {"phase": self.phase, "number": p.number, "label": p.label, "trial": p.trial,
                "error_deg": float(np.degrees(err)), "within": bool(err <= self.cfg.tolerance_rad),
                "elapsed_s": self.session.t_s, "result": self.result}

    def target_vertices(self) -> list[list[list[float]]]:
        """World vertices of the detector's hulls at the target pose (the page's ghost)."""
        robot = self.world.robot
        verts = robot.all_hull_world_vertices(self.current.target_q)
        return [v.round(5).tolist() for h, v in zip(robot.hulls, verts, strict=False) if h.link_index == robot.ee_link]


def report(out_dir: Path, quiet: bool = False) -> pd.DataFrame | None:
    """``igtbench report`` of a human study: the simulated study's outputs from the finished
    trials (incomplete ones excluded); None (or, unless ``quiet``, a one-line error) while a
    controller has no finished trial yet."""
    results = load_results(out_dir)
    missing = [c for c in BUILT_IN if not any(r.controller == c for r in results)]
    if missing:
        if quiet:
            return None
        raise ConfigError(f"{out_dir}: no finished trial of controller {', '.join(missing)} yet; "
                          "Table III compares both")
    return write_study_report(out_dir, results, REFERENCE, title=TITLE)
