"""The package's structure rules (issue 8): small modules and functions, no import cycle, no reads of another
module's private names. Checked on the source by the standard library's ``ast``, so a new violation fails here
with its place."""

import ast
from pathlib import Path

import pingrasp

ROOT = Path(pingrasp.__file__).resolve().parent
SOURCES = sorted(p for p in ROOT.rglob("*.py"))
MAX_MODULE_LINES, MAX_FUNCTION_LINES = 600, 120


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _tree(path: Path):
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def test_modules_are_small():
    big = {str(p.relative_to(ROOT)): n for p in SOURCES if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not big, f"modules over {MAX_MODULE_LINES} lines: {big}"


def test_functions_are_small():
    long = []
    for p in SOURCES:
        for node in ast.walk(_tree(p)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{p.relative_to(ROOT)}:{node.lineno} {node.name} ({n} lines)")
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines: {long}"


def _imports(path: Path) -> set[str]:
    """pingrasp modules imported anywhere in a file (module level or inside functions)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.startswith("pingrasp"):
                out.add(mod)
                for alias in node.names:  # `from . import x` imports the module pingrasp.x
                    out.add(f"{mod}.{alias.name}")
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("pingrasp")}
    return out


def test_no_import_cycle():
    modules = {_module_name(p): p for p in SOURCES}
    graph = {}
    for name, path in modules.items():
        deps = {d for d in _imports(path) if d in modules and d != name}
        # a package's __init__ re-exports its modules: importing a submodule does not need the parent's exports
        graph[name] = {d for d in deps if not name.startswith(d + ".")}
    cycles = []

    def visit(node, stack, on_stack, done):
        on_stack.add(node)
        stack.append(node)
        for d in graph[node]:
            if d in on_stack:
                cycles.append(" -> ".join(stack[stack.index(d):] + [d]))
            elif d not in done:
                visit(d, stack, on_stack, done)
        stack.pop()
        on_stack.discard(node)
        done.add(node)

    done = set()
    for n in graph:
        if n not in done and not n.endswith("__init__"):
            visit(n, [], set(), done)
    # the top-level package imports everything to re-export it; cycles through it are not layering cycles
    cycles = [c for c in cycles if " -> pingrasp -> " not in f" -> {c} -> " and not c.startswith("pingrasp ->")]
    assert not cycles, f"import cycles: {sorted(set(cycles))}"


def _own_private_names(tree) -> set[str]:
    """Private attribute names a module defines itself (``self._x = ...``, class-level ``_x: T = ...``): reading
    them from another instance of the same class (``other._x`` in ``__eq__``) is not reaching into another module."""
    own = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef):
            for item in node.body:
                target = item.target if isinstance(item, ast.AnnAssign) else None
                if isinstance(target, ast.Name) and target.id.startswith("_"):
                    own.add(target.id)
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            for t in (node.targets if isinstance(node, ast.Assign) else [node.target]):
                if isinstance(t, ast.Attribute) and isinstance(t.value, ast.Name) and t.value.id == "self":
                    own.add(t.attr)
    return own


def test_no_reads_of_other_modules_private_names():
    bad = []
    for p in SOURCES:
        tree = _tree(p)
        own = _own_private_names(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module is not None or isinstance(node, ast.ImportFrom):
                for alias in node.names:
                    if alias.name.startswith("_") and not alias.name.startswith("__"):
                        bad.append(f"{p.relative_to(ROOT)}:{node.lineno} imports {alias.name}")
            if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
                owner = node.value
                if isinstance(owner, ast.Name) and owner.id in ("self", "cls"):
                    continue
                if isinstance(owner, ast.Call) and isinstance(owner.func, ast.Name) and owner.func.id == "super":
                    continue
                if node.attr in own:
                    continue
                bad.append(f"{p.relative_to(ROOT)}:{node.lineno} reads .{node.attr}")
    assert not bad, f"reads of private names from outside their object: {bad}"
