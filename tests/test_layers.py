"""The layers import downward only, and no module imports itself back through a circle.

bearing_cy (the model) <- solvers (integration) <- viz (pictures) <- studies (applications).
Every import statement is read with ``ast`` (function-level imports included), and the Cython
sources' ``import`` / ``cimport`` lines with a regular expression. Also: every project module a
test, a benchmark or a script names exists in this checkout (an editable install elsewhere must
not hide a stale import), and each layer uses only the third-party packages it may.
"""
import ast
import os
import re
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LAYERS = {"bearing_cy": 0, "solvers": 1, "viz": 2, "studies": 3}
# third-party packages each layer may import (besides the standard library and lower layers)
THIRD_PARTY = {
    "bearing_cy": {"numpy", "scipy", "cython"},
    "solvers": {"numpy", "scipy", "cython", "sksundae", "pandas", "xarray", "tqdm"},
    "viz": {"numpy", "scipy", "matplotlib", "rerun"},
    "studies": {"numpy", "scipy", "matplotlib", "pyarrow", "pandas", "dask", "distributed",
                "sklearn"},
}
CYTHON_BUILTIN = {"libc", "cpython", "posix", "libcpp"}     # Cython's own declarations
_CY_IMPORT = re.compile(r"^\s*(?:from\s+(\.*[\w.]*)\s+c?import\s+([\w., ()*]+)|c?import\s+([\w.]+))",
                        re.M)


def _module_name(path):
    rel = os.path.relpath(path, ROOT)
    parts = rel.split(os.sep)
    parts[-1] = re.sub(r"\.(py|pyx|pxd)$", "", parts[-1])
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _is_package(mod):
    return os.path.isfile(os.path.join(ROOT, *mod.split("."), "__init__.py"))


def _exists(mod):
    base = os.path.join(ROOT, *mod.split("."))
    return (_is_package(mod) or any(os.path.isfile(base + ext) for ext in (".py", ".pyx", ".pxd")))


def _files(top):
    for d, dirs, files in os.walk(os.path.join(ROOT, top)):
        dirs[:] = [x for x in dirs if x not in ("__pycache__", "build")]
        for f in files:
            if f.endswith((".py", ".pyx", ".pxd")):
                yield os.path.join(d, f)


def _resolve(importer, level, module, names):
    """The absolute names of what an import statement imports: ``from X import n`` is X.n when
    that is a module of the project, else X."""
    if level:
        pkg = importer if _is_package(importer) else importer.rpartition(".")[0]
        for _ in range(level - 1):
            pkg = pkg.rpartition(".")[0]
        module = f"{pkg}.{module}" if module else pkg
    if names is None:
        return [module]
    out = []
    for n in names:
        out.append(f"{module}.{n}" if n != "*" and _exists(f"{module}.{n}") else module)
    return out


def _imports(path):
    """(absolute module name, line) of every import in a source file."""
    me = _module_name(path)
    text = open(path, encoding="utf-8").read()
    found = []
    if path.endswith(".py"):
        for node in ast.walk(ast.parse(text, path)):
            if isinstance(node, ast.Import):
                found += [(a.name, node.lineno) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                for m in _resolve(me, node.level, node.module, [a.name for a in node.names]):
                    found.append((m, node.lineno))
    else:
        for m in _CY_IMPORT.finditer(text):
            line = text.count("\n", 0, m.start()) + 1
            if m.group(3):
                found.append((m.group(3), line))
            else:
                mod = m.group(1)
                level = len(mod) - len(mod.lstrip("."))
                names = [n.strip(" ()") for n in m.group(2).split(",")]
                names = [n.split(" as ")[0].strip() for n in names if n.strip(" ()")]
                for r in _resolve(me, level, mod.lstrip(".") or None, names):
                    found.append((r, line))
    return me, found


def _graph():
    graph, where = {}, {}
    for top in LAYERS:
        for path in _files(top):
            me, found = _imports(path)
            graph.setdefault(me, set())
            for mod, line in found:
                if mod.split(".")[0] in LAYERS and mod != me:
                    graph[me].add(mod)
                    where.setdefault((me, mod), f"{os.path.relpath(path, ROOT)}:{line}")
    return graph, where


def _upward(graph):
    return sorted((a, b) for a in graph for b in graph[a]
                  if LAYERS[b.split(".")[0]] > LAYERS[a.split(".")[0]])


def _circles(graph):
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, comps = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return comps


def test_no_module_imports_a_higher_layer():
    graph, where = _graph()
    bad = [f"{where[a, b]}: {a} imports {b}" for a, b in _upward(graph)]
    assert not bad, "upward imports:\n" + "\n".join(bad)


def test_no_import_circles():
    graph, where = _graph()
    comps = _circles(graph)
    detail = ["; ".join(f"{where[a, b]}: {a} -> {b}" for a in c for b in sorted(graph[a])
                        if b in c) for c in comps]
    assert not comps, "import circles:\n" + "\n".join(detail)


def test_each_layer_uses_only_its_third_party_packages():
    stdlib = set(sys.stdlib_module_names)
    bad = []
    for top in LAYERS:
        allowed = THIRD_PARTY[top] | stdlib | set(LAYERS) | CYTHON_BUILTIN
        for path in _files(top):
            _, found = _imports(path)
            for mod, line in found:
                if mod and mod.split(".")[0] not in allowed and not mod.startswith("."):
                    bad.append(f"{os.path.relpath(path, ROOT)}:{line}: {mod}")
    assert not bad, "imports outside the layer's dependencies:\n" + "\n".join(bad)


@pytest.mark.parametrize("top", ["tests", "bench", "scripts"] + list(LAYERS))
def test_every_project_module_named_exists_in_this_checkout(top):
    bad = []
    for path in _files(top):
        if not path.endswith(".py"):
            continue
        _, found = _imports(path)
        for mod, line in found:
            if mod.split(".")[0] in LAYERS and not _exists(mod) and not _exists(
                    mod.rpartition(".")[0]):
                bad.append(f"{os.path.relpath(path, ROOT)}:{line}: {mod}")
    assert not bad, "imports of modules that are not in this checkout:\n" + "\n".join(bad)


def _private_imports(path):
    """``from M import _x`` of a project module M (relative or absolute) in one file: the
    private names it takes from another module, with their lines."""
    tree = ast.parse(open(path, encoding="utf-8").read())
    out = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.ImportFrom):
            continue
        if not (node.level or (node.module or "").split(".")[0] in LAYERS):
            continue
        out += [(a.name, node.lineno) for a in node.names
                if a.name.startswith("_") and not a.name.startswith("__")]
    return out


def test_no_private_name_is_imported_across_modules():
    """A name shared by two modules is public: ``from .study import _select`` says the name is
    the module's own while another module depends on it."""
    bad = []
    for top in list(LAYERS) + ["bench", "scripts"]:
        for path in _files(top):
            if path.endswith(".py"):
                bad += [f"{os.path.relpath(path, ROOT)}:{line}: {name}"
                        for name, line in _private_imports(path)]
    assert not bad, "private names imported from another module:\n" + "\n".join(bad)


def test_the_private_name_check_sees_one(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("from .study import _select\nfrom viz.figures import new_figure, _save\n"
                 "from os import _exit\n")
    assert [n for n, _ in _private_imports(str(f))] == ["_select", "_save"]


def test_the_checker_sees_an_upward_import_and_a_circle(tmp_path):
    """The checks above can fail: a function-level upward import and a circle through a
    relative import, in a package written here, are found."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from studies.cli import main\n    from . import b\n")
    (pkg / "b.py").write_text("from .a import f\n")
    global ROOT
    old, ROOT = ROOT, str(tmp_path)
    try:
        graph = {}
        for name in ("a", "b"):
            me, found = _imports(str(pkg / f"{name}.py"))
            graph[me] = {m for m, _ in found}
    finally:
        ROOT = old
    assert graph == {"pkg.a": {"studies.cli", "pkg.b"}, "pkg.b": {"pkg.a"}}
    assert _circles(graph) == [["pkg.a", "pkg.b"]]
    LAYERS["pkg"] = 0
    try:
        assert _upward({"pkg.a": {"studies.cli"}}) == [("pkg.a", "studies.cli")]
    finally:
        del LAYERS["pkg"]
