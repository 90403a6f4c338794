"""Sphinx configuration of the HTML documentation: the Markdown pages of docs/ (MyST) and the API
reference, generated from the docstrings by autodoc (`make docs` -> build/docs/html/).

Sphinx autodoc rather than mkdocstrings: the docstrings are reST with Sphinx roles (:class:,
:func:, :mod:), which autodoc resolves into links and mkdocstrings would print as they are.

API_MODULES below is the one list of the reference's pages. Each module is imported and each
object named beside it looked up before the build starts: a module that moved or an object that
left it stops the build with one message naming them (update the list here).
"""

from __future__ import annotations

import importlib
import inspect
import os
import re
import sys
from pathlib import Path
from typing import Any

from docutils import nodes
from sphinx.errors import ConfigError
from sphinx.transforms.post_transforms import SphinxPostTransform

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS.parent))  # the package of this checkout, also without an install

# module -> (what a plug-in or a reader finds there, the objects the page must show)
API_MODULES: dict[str, tuple[str, tuple[str, ...]]] = {
    "igtbench.control.registry": (
        "the controller registry: entries, registration, plug-in files and entry points",
        ("ControllerEntry", "register", "load_plugins", "names", "entry")),
    "igtbench.control.controllers": (
        "the Controller protocol every controller implements, its step result, the MPC controllers",
        ("Controller", "ControlStep", "MPCController")),
    "igtbench.control.params": (
        "an MPC's parameters (ControllerParams) and its point selection (PointSelection)",
        ("ControllerParams", "PointSelection", "POINT_SELECTIONS", "StepTimings")),
    "igtbench.control.points": (
        "finding a point selection's closest points step by step, and the point model Fig. 5 replays",
        ("PointSelector", "PointModel")),
    "igtbench.control.solvers": (
        "the QP solver registry",
        ("QPSolverEntry", "QP_SOLVER_REGISTRY", "solver_entry")),
    "igtbench.experiments.metrics": (
        "the metric registry, the metrics of Table I, the safety endpoints and the tuning cost",
        ("Metric", "REGISTRY", "MetricsConfig", "trajectory_metrics", "weighted_cost")),
    "igtbench.experiments.task": (
        "one closed-loop run as a task for any worker, and its record",
        ("RunTask", "RunRecord", "run_task")),
    "igtbench.folder": (
        "the run-folder protocol of every stage: Stage, RunFolder, locks, checkpoints",
        ("Stage", "RunFolder", "check_out_dir")),
    "igtbench.config": (
        "the strict config reader: ConfigError, StrictModel, the YAML loader",
        ("ConfigError", "StrictModel", "load_model", "read_yaml")),
    "igtbench.model.specs": (
        "the robot and scenario file schemas",
        ("RobotSpec", "ScenarioSpec", "load_robot_spec", "load_scenario_spec")),
    "igtbench.model.robot": (
        "the robot: kinematics, hulls, limits, the task Jacobian",
        ("Robot",)),
    "igtbench.model.world": (
        "a robot in its scenario with its distance model (what a controller is built on)",
        ("World", "load_world")),
    "igtbench.sim.simulator": (
        "the closed loop and the recorded Trajectory a metric is computed from",
        ("Trajectory",)),
}


def _check_api_modules() -> None:
    missing = []
    for module, (_, objects) in API_MODULES.items():
        try:
            mod = importlib.import_module(module)
        except ImportError as exc:
            missing.append(f"module {module} ({exc})")
            continue
        missing += [f"{module}.{name}" for name in objects if not hasattr(mod, name)]
    if missing:
        message = ("docs/conf.py API_MODULES names what the package does not hold: " + "; ".join(missing)
                   + ". Update the list to where the code moved.")
        print(f"error: {message}", file=sys.stderr)  # first, above Sphinx's report
        raise ConfigError(message)


def _write_api_pages() -> None:
    """docs/api/: one page per module and their index, generated (git-ignored); a file is
    rewritten only when its text changes, so an unchanged page is not read again."""
    out = DOCS / "api"
    out.mkdir(exist_ok=True)
    pages = {"index": "\n".join([
        "API reference", "=============", "",
        "Generated from the docstrings of the modules that plug-ins and readers of the results use",
        "(the list is ``API_MODULES`` in ``docs/conf.py``). How to add a controller, a robot, a metric,",
        "a QP solver or a stage: :doc:`../extending`.", "",
        ".. toctree::", "   :maxdepth: 1", "",
        *[f"   {module}" for module in API_MODULES], "",
        *[f"- :mod:`{module}`: {summary}" for module, (summary, _) in API_MODULES.items()], ""])}
    for module, (summary, objects) in API_MODULES.items():
        title = f"``{module}``"
        mod = importlib.import_module(module)
        # Module-level data (a registry dict, a Literal) has no docstring that autodoc would find:
        # shown by name, without its value.
        data = [n for n in objects if not (inspect.isclass(getattr(mod, n)) or inspect.isroutine(getattr(mod, n)))]
        lines = [title, "=" * len(title), "", f"{summary[0].upper()}{summary[1:]}.", "", f".. automodule:: {module}"]
        if data:
            lines.append(f"   :exclude-members: {', '.join(data)}")
        for name in data:
            lines += ["", f".. autodata:: {module}.{name}", "   :no-value:"]
        pages[module] = "\n".join([*lines, ""])
    for name, text in pages.items():
        path = out / f"{name}.rst"
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
    for stale in out.glob("*.rst"):
        if stale.stem not in pages:
            stale.unlink()


_check_api_modules()
_write_api_pages()

project = "igtbench"
author = "the igtbench authors"
extensions = ["myst_parser", "sphinx.ext.autodoc"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]

# Markdown: GitHub's heading anchors (the pages link to #sections as GitHub renders them).
myst_heading_anchors = 3

# Each object on the page of the module that defines it (a module's __all__ may re-export others').
autodoc_default_options = {"members": True, "undoc-members": True, "show-inheritance": True, "ignore-module-all": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_preserve_defaults = True


# ------------------------------------------------------------------------------ docstrings
# The docstrings are read as reST, written for a reader of the source. Two plain-text habits are
# read as they are meant: a pipe is a norm or an absolute value (|x_d,k|), never a substitution;
# an indented block after a line ending in ':' is an aligned table, shown as written.

_INLINE_LITERAL = re.compile(r"(``.+?``)")


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _read_as_written(app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    if what == "data" and getattr(obj, "__doc__", None) == getattr(type(obj), "__doc__", None):
        lines.clear()  # a dict's or an alias's class docstring, not the module's word on it
        return
    literal: set[int] = set()  # the lines of the tables made literal blocks
    i = 0
    while i < len(lines) - 1:
        line, after = lines[i].rstrip(), lines[i + 1]
        if (line.endswith(":") and not line.endswith("::") and not line.lstrip().startswith(("- ", "* "))
                and after.strip() and _indent(after) > _indent(line)):
            lines[i] = line + ":"
            lines.insert(i + 1, "")
            end = i + 2
            while end < len(lines) and (not lines[end].strip() or _indent(lines[end]) > _indent(line)):
                end += 1
            literal.update(range(i + 2, end))
            if end < len(lines) and lines[end - 1].strip():
                lines.insert(end, "")
            i = end
        i += 1
    for i, line in enumerate(lines):
        if i not in literal:
            parts = _INLINE_LITERAL.split(line)
            lines[i] = "".join(p if p.startswith("``") else p.replace("|", r"\|") for p in parts)


# ------------------------------------------------------------------------------ links out of docs/
# A page's link to a file of the repository outside docs/ (results/*/README.md, examples/*.py)
# becomes a link to that file relative to the built page, so it opens from build/docs/html in
# place. A link to a file that does not exist stays a warning (and so fails the build).


class RepositoryLinks(SphinxPostTransform):
    default_priority = 8  # before MyST's resolver (9), which would warn

    def run(self, **kwargs: Any) -> None:
        from sphinx import addnodes

        page = Path(self.app.outdir) / self.env.docname
        for node in list(self.document.findall(addnodes.pending_xref)):
            if node.get("reftype") != "myst" or node.get("refdomain") != "doc":
                continue
            target = node["reftarget"]
            if target in self.env.all_docs:
                continue
            base = Path(target) if os.path.isabs(target) else Path(self.env.srcdir) / target
            found = next((p for p in (base.with_name(base.name + ".md"), base) if p.is_file()), None)
            if found is None:
                continue
            uri = os.path.relpath(found, page.parent) + (f"#{node['reftargetid']}" if node.get("reftargetid") else "")
            link = nodes.reference("", "", refuri=uri, internal=False)
            link += node[0].deepcopy()
            node.replace_self(link)


def _check_api_objects(app: Any, env: Any) -> None:
    """Every object named in API_MODULES was documented (an undocumented one would be left out)."""
    from sphinx.util import logging

    known = env.get_domain("py").objects
    missing = [f"{m}.{n}" for m, (_, objects) in API_MODULES.items() for n in objects if f"{m}.{n}" not in known]
    if missing:
        logging.getLogger(__name__).warning("docs/conf.py API_MODULES: not on the API pages: %s", ", ".join(missing))


_PYDANTIC_PLUMBING = {"model_config", "model_fields", "model_computed_fields"}


def _skip_plumbing(app: Any, what: str, name: str, obj: Any, skip: bool, options: Any) -> bool | None:
    """Pydantic's class-level configuration repeats on every model: left out."""
    return True if name in _PYDANTIC_PLUMBING else None


def setup(app: Any) -> None:
    app.connect("autodoc-skip-member", _skip_plumbing)
    app.connect("env-check-consistency", _check_api_objects)
    app.connect("autodoc-process-docstring", _read_as_written)
    app.add_post_transform(RepositoryLinks)


html_theme = "alabaster"
html_title = "igtbench"
html_static_path: list[str] = []
