"""The package's import structure: no import circle and no module importing another module's private
names (``from pathopt.x import _name``), every import counted, also those inside functions.

Read from the source (ast), not by importing: fast, and a circle that only a lazy import closes counts.
The allow-lists below name what is still pending from another engineer's work; each entry goes when
that work lands (the lead empties them)."""
import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "python" / "pathopt"

#: Import circles still pending, each with whose work removes it: a circle found must lie inside one.
#: Import circles still pending, each with whose work removes it: a circle found must lie inside one.
PENDING_CIRCLES = {}
#: Cross-module private-name imports still pending: (importing module, imported module, name) -> whose.
PENDING_PRIVATE = {}


def _modules():
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _package_of(module: str, path: Path) -> str:
    return module if path.name == "__init__.py" else module.rpartition(".")[0]


def _graph():
    """(module -> the modules it imports, [(module, imported module, private name)])."""
    mods = _modules()
    graph = {m: set() for m in mods}
    private = []
    for m, path in mods.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                for a in node.names:  # ``import pathopt`` (the package's public API, in a function) is not counted
                    if a.name in mods and a.name not in (m, "pathopt"):
                        graph[m].add(a.name)
            elif isinstance(node, ast.ImportFrom):
                if node.level:  # relative: from .x import y
                    base = _package_of(m, path).split(".")
                    base = base[:len(base) - node.level + 1]
                    source = ".".join(base + ([node.module] if node.module else []))
                else:
                    source = node.module or ""
                if not source.startswith("pathopt"):
                    continue
                for a in node.names:
                    full = f"{source}.{a.name}"
                    if full in mods or full == "pathopt._core":  # a module imported from its package
                        if full in mods and full != m:
                            graph[m].add(full)
                        continue
                    if source in mods and source != m:
                        graph[m].add(source)
                    if a.name.startswith("_") and not a.name.startswith("__") and source != m:
                        private.append((m, source, a.name))
    return graph, private


def _circles(graph):
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = set()
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.add(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(comp)
    return out


def test_the_checker_sees_a_circle_and_a_private_import():
    # the checker itself: a two-module circle and a private import are found
    circles = _circles({"a": {"b"}, "b": {"a", "c"}, "c": set()})
    assert circles == [{"a", "b"}]
    graph, private = _graph()
    assert "pathopt.commands.optimize" in graph and "pathopt.options" in graph["pathopt.commands.optimize"]
    assert "pathopt.usecases" in graph["pathopt.options"]


def test_no_import_circle_in_the_package():
    graph, _ = _graph()
    unexplained = [sorted(c) for c in _circles(graph)
                   if not any(c <= allowed for allowed in PENDING_CIRCLES.values())]
    assert unexplained == [], f"import circles: {unexplained}"


def test_no_module_imports_another_modules_private_names():
    _, private = _graph()
    unexplained = [p for p in private if p not in PENDING_PRIVATE]
    assert unexplained == [], "private names imported across modules (make them public in a lower module): " + \
        ", ".join(f"{m} imports {src}.{name}" for m, src, name in unexplained)


def test_the_commands_sit_above_the_use_cases_and_nothing_imports_the_command_line():
    # the command line is the top: no library module imports cli, a command module or the shared options
    graph, _ = _graph()
    top = {m for m in graph if m == "pathopt.cli" or m.startswith("pathopt.commands") or m == "pathopt.options"}
    for m, deps in graph.items():
        if m in top or m == "pathopt.__main__":
            continue
        assert not deps & top, f"{m} imports the command line: {sorted(deps & top)}"
    # and the use cases do not import any entry point above them
    assert not graph["pathopt.usecases"] & (top | {"pathopt.runner", "pathopt.pareto", "pathopt.tasks"})
