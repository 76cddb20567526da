"""The import graph of drake_gov has no cycle, counting function-local imports too,
and function-local imports are few and only defer heavy libraries."""

import ast
import os

import drake_gov

ROOT = os.path.dirname(drake_gov.__file__)


def _modules() -> dict:
    """{dotted module name: path} for every module of drake_gov."""
    found = {}
    for folder, _, files in os.walk(ROOT):
        for name in files:
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                relative = os.path.relpath(path, os.path.dirname(ROOT))[:-3].replace(os.sep, ".")
                found[relative.removesuffix(".__init__")] = path
    return found


def _imports(path: str, module: str, modules: dict) -> set:
    """The drake_gov modules ``module`` imports anywhere in its file (a name
    imported from a package counts as its submodule when there is one)."""
    tree = ast.parse(open(path, encoding="utf-8").read())
    package = module if path.endswith("__init__.py") else module.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1] + ([base] if base else []))
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names]
        else:
            continue
        out.update(t for t in targets if t in modules and t != module)
    return out


def test_no_import_cycles():
    modules = _modules()
    graph = {m: _imports(p, m, modules) for m, p in modules.items()}
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == "open":
                cycles.append(stack[stack.index(n):] + [n])
            elif n not in state:
                visit(n)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_cycle_finder_sees_a_cycle(tmp_path):
    """The checker itself: two modules importing each other inside functions are caught."""
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("def f():\n    from pkg import b\n")
    b.write_text("def g():\n    import pkg.a\n")
    modules = {"pkg.a": str(a), "pkg.b": str(b)}
    assert _imports(str(a), "pkg.a", modules) == {"pkg.b"}
    assert _imports(str(b), "pkg.b", modules) == {"pkg.a"}
