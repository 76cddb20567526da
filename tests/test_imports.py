"""The import graph of drake_gov has no cycle, counting function-local imports too, and a
function-local import of another library only defers a heavy one (Drake's modules, numba,
Dask, pandas, pyarrow, matplotlib, shapely, scipy, Pillow, earcut) that its module does not
import at the top anyway; one of drake_gov's own modules says why on its line, or sits in a
module that stays free of Drake at import (checked)."""

import ast
import os
import subprocess
import sys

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


#: Libraries heavy enough to load only where used (seconds, or a big share of `import drake_gov`).
HEAVY = ("pydrake", "numba", "dask", "distributed", "pandas", "pyarrow", "matplotlib", "shapely", "scipy",
         "PIL", "mapbox_earcut", "nbformat", "nbclient", "pyrvo")  # pyrvo: the optional crowd extra


def _local_imports(path: str) -> list:
    """(line, module) of every import inside a function of ``path`` that is not drake_gov's
    (one pickled by value to a Dask worker says so on its line)."""
    source = open(path, encoding="utf-8").read()
    lines, tree = source.splitlines(), ast.parse(source)
    found = []
    for function in ast.walk(tree):
        if not isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for node in ast.walk(function):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module]
            else:
                continue
            if "worker" in lines[node.lineno - 1]:
                continue
            found += [(node.lineno, name) for name in names if not name.startswith("drake_gov")]
    return found


def _top_imports(path: str) -> set:
    tree = ast.parse(open(path, encoding="utf-8").read())
    found = set()
    for node in tree.body:
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level:
            found.add(node.module)
    return found


def test_function_local_imports_of_other_libraries_only_defer_heavy_ones():
    wrong = []
    for module, path in _modules().items():
        top = _top_imports(path)
        for line, name in _local_imports(path):
            heavy = name.split(".")[0] in HEAVY
            # pydrake by submodule (pydrake.examples is more than pydrake.systems); the rest by library.
            loaded = name in top if name.startswith("pydrake") else any(t.split(".")[0] == name.split(".")[0]
                                                                        for t in top)
            if not heavy or loaded:
                wrong.append(f"{module}:{line} imports {name} inside a function")
    assert not wrong, wrong


def test_the_local_import_check_sees_a_needless_one(tmp_path):
    """The checker itself: a light library, or a heavy one already at the top, inside a function."""
    path = tmp_path / "m.py"
    path.write_text("import numba\n\ndef f():\n    import json\n    import numba\n    import scipy\n")
    assert _local_imports(str(path)) == [(4, "json"), (5, "numba"), (6, "scipy")]
    assert _top_imports(str(path)) == {"numba"}


#: A module free of Drake at import says so on a line of its own (its drake_gov imports that load
#: Drake are inside functions, for that reason); the test imports it alone to check.
LIGHT_MARK = "# Free of Drake at import:"


def _own_local_imports(path: str) -> list:
    """(line, text) of every import of a drake_gov module inside a function of ``path`` that
    gives no reason on its line (a comment)."""
    source = open(path, encoding="utf-8").read()
    lines, tree = source.splitlines(), ast.parse(source)
    found = set()
    for function in ast.walk(tree):
        if not isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for node in ast.walk(function):
            own = (isinstance(node, ast.ImportFrom) and ((node.module or "").startswith("drake_gov") or node.level)) \
                or (isinstance(node, ast.Import) and any(a.name.startswith("drake_gov") for a in node.names))
            text = " ".join(lines[node.lineno - 1:node.end_lineno]) if own else ""
            if own and "#" not in text:
                found.add((node.lineno, lines[node.lineno - 1].strip()))
    return sorted(found)


def test_function_local_imports_of_drake_gov_modules_state_why():
    """Each one says why on its line (what it defers: numba kernels, a meshcat, an extra), or its
    module is one that stays free of Drake at import, which is checked by importing it alone."""
    wrong, light = [], []
    for module, path in _modules().items():
        marked = LIGHT_MARK in open(path, encoding="utf-8").read()
        if marked:
            light.append(module)
            continue
        wrong += [f"{module}:{line} {text}" for line, text in _own_local_imports(path)]
    assert not wrong, wrong
    script = ("import importlib, sys\nfor name in sys.argv[1:]:\n    importlib.import_module(name)\n"
              "    assert 'pydrake' not in sys.modules, name\n")
    # One fresh interpreter for them all: none loads Drake exactly when it is absent after each.
    result = subprocess.run([sys.executable, "-c", script, *light], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, f"loads Drake at import: {result.stderr.strip().splitlines()[-1:]}"
    assert len(light) >= 10  # the CLI's modules, the scenario readers


def test_the_own_local_import_check_sees_an_unexplained_one(tmp_path):
    path = tmp_path / "m.py"
    path.write_text("def f():\n    from drake_gov import names\n    from drake_gov import x  # numba: here\n")
    assert _own_local_imports(str(path)) == [(2, "from drake_gov import names")]
