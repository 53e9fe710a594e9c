"""The house's one direction of imports: rig, drivers -> robot -> retarget -> viewer / the command line.

Every import in every module is read (function-local ones too: a lazy import is still an arrow), and an arrow the
wrong way, or a loop of imports inside a package, fails with the file and line that made it.
"""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROOMS = ("rig", "drivers", "robot", "retarget", "viewer", "marionette")
#: what each room may import of the others
ALLOWED = {"rig": set(), "drivers": set(), "robot": {"rig", "drivers"}, "retarget": {"rig", "robot"},
           "viewer": {"rig"}, "marionette": {"rig", "drivers", "robot", "retarget", "viewer"}}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path):
    """(line, imported module) for every import in ``path``, relative ones resolved."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    here = _module_name(path).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            yield node.lineno, mod
            for a in node.names:   # `from . import x` may name a submodule
                yield node.lineno, f"{mod}.{a.name}"


def _sources():
    for room in ROOMS:
        for path in sorted((ROOT / room).rglob("*.py")):
            yield room, path


def test_every_import_points_the_right_way():
    wrong = []
    for room, path in _sources():
        for line, mod in _imports(path):
            top = mod.split(".")[0]
            if top in ROOMS and top != room and top not in ALLOWED[room]:
                wrong.append(f"{path.relative_to(ROOT)}:{line}: {room} imports {mod}")
    assert not wrong, "imports pointing the wrong way:\n" + "\n".join(sorted(set(wrong)))


def test_no_package_imports_itself_in_a_loop():
    modules = {_module_name(p): p for _, p in _sources()}
    graph = {m: set() for m in modules}
    where = {}
    for name, path in modules.items():
        for line, mod in _imports(path):
            target = mod if mod in modules else None
            if target is None or target == name:
                continue
            if name.startswith(target + "."):   # a module importing its own package's __init__
                continue
            if target.split(".")[0] == name.split(".")[0]:
                graph[name].add(target)
                where[name, target] = f"{path.relative_to(ROOT)}:{line}"
    # a package __init__ re-exporting its children is not a loop; every other cycle is
    loops = []
    state = {}

    def visit(m, stack):
        state[m] = 1
        stack.append(m)
        for t in sorted(graph[m]):
            if state.get(t) == 1:
                cyc = stack[stack.index(t):] + [t]
                if not any(c == c.split(".")[0] or modules[c].name == "__init__.py" for c in cyc[:-1]):
                    loops.append(" -> ".join(f"{a} ({where[a, b]})" for a, b in zip(cyc, cyc[1:])))
            elif state.get(t) is None:
                visit(t, stack)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if state.get(m) is None:
            visit(m, [])
    assert not loops, "import loops:\n" + "\n".join(loops)
