"""The package's layers, read off its imports: no import cycle between modules, and every
subpackage imports only the layers below it (function-level imports included)."""

from __future__ import annotations

import ast
from pathlib import Path

import igtbench

PACKAGE = Path(igtbench.__file__).parent
# Bottom to top. Top-level modules other than the CLI (defaults, limits, config, io, folder, registry,
# threads, _exports) are shared by all; builtin_stages, which the package loads on the first look-up
# of a folder's kind, imports the stage modules from above.
LAYERS = ["model", "control", "sim", "report", "experiments", "teleop", "cli"]
SHARED = {"igtbench", "igtbench.defaults", "igtbench.limits", "igtbench.config", "igtbench.io", "igtbench.folder",
          "igtbench.threads", "igtbench._exports", "igtbench.registry"}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """Module -> the igtbench modules it imports anywhere in its source."""
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("igtbench"):
                for alias in node.names:
                    sub = f"{node.module}.{alias.name}"
                    deps.add(sub if sub in modules else node.module)
            elif isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name.startswith("igtbench"))
        graph[name] = deps - {name}
    return graph


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else None


def test_no_import_cycle() -> None:
    graph = import_graph()
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for dep in graph.get(node, ()):
            if state.get(dep) == 1:
                raise AssertionError("import cycle: " + " -> ".join(path[path.index(dep):] + [node, dep]))
            if dep not in state:
                visit(dep, path + [node])
        state[node] = 2

    for module in graph:
        if module not in state and module != "igtbench":
            visit(module, [])


def test_layers_import_only_downward() -> None:
    wrong = []
    for module, deps in import_graph().items():
        own = _layer(module)
        if own is None:
            continue
        for dep in deps:
            other = _layer(dep)
            if other is not None and LAYERS.index(other) > LAYERS.index(own):
                wrong.append(f"{module} imports {dep}")
            if own != "cli" and other is None and dep not in SHARED:
                wrong.append(f"{module} imports {dep}")
    assert not wrong, "; ".join(sorted(wrong))


def test_shared_modules_import_no_layer() -> None:
    """The shared modules import only each other (the run-folder protocol writes through io, every
    reader validates through config): they sit below every layer."""
    graph = import_graph()
    for module in SHARED - {"igtbench"}:
        assert graph[module] <= SHARED - {"igtbench", "igtbench.folder"}, (module, graph[module])


def test_graph_sees_function_level_imports() -> None:
    # The task module imports the simulator inside run_task: the check must see it.
    assert "igtbench.sim.simulator" in import_graph()["igtbench.experiments.task"]
