"""The import layers run one way: no module of the solver or the study imports, directly or
through others, a module that imports it back, and the solver never imports the study."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"solver": ROOT / "solver", "study": ROOT / "workflow" / "study"}


def _modules():
    modules = {}
    for package, folder in PACKAGES.items():
        for path in folder.rglob("*.py"):
            parts = [package, *path.relative_to(folder).with_suffix("").parts]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join(parts)] = path
    return modules


def _imports(name, path, modules):
    """The project modules that ``name`` imports anywhere in its file (lazy imports too)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            names = {f"{base}.{alias.name}" for alias in node.names}
            submodules = names & set(modules)
            found.update(submodules)
            if submodules != names:  # names defined in the module itself, not submodules
                found.add(base)
    return {module for module in found if module in modules and module != name}


def _graph():
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def test_no_import_cycles():
    graph = _graph()
    state, cycles = {}, []

    def visit(node, stack):
        state[node] = "open"
        stack.append(node)
        for target in sorted(graph[node]):
            if state.get(target) == "open":
                cycles.append(stack[stack.index(target) :] + [target])
            elif target not in state:
                visit(target, stack)
        stack.pop()
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [])
    assert cycles == []


def test_the_solver_never_imports_the_study():
    graph = _graph()
    offenders = {m: sorted(d) for m, d in graph.items() if m.startswith("solver")}
    offenders = {m: [d for d in deps if d.startswith("study")] for m, deps in offenders.items()}
    assert {m: deps for m, deps in offenders.items() if deps} == {}


def test_the_graph_sees_the_layers():
    # the check reads real edges: the loop imports the method registry, the scene the schema
    graph = _graph()
    assert "solver.methods" in graph["solver.simulation"]
    assert "solver.schema" in graph["solver.scene"]
    assert "solver.cost" in graph["solver.scene"]
