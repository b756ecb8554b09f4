"""No Python function of the project is longer than 80 lines (issue 22): a long function is
split along the steps its comments name. Read with ``ast``; generated and Cython code aside."""
import ast
import os

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOPS = ("bearing_cy", "solvers", "viz", "studies", "bench", "scripts")
MAX_LINES = 80
#: the functions still over the limit (issue 22, item 7, not done yet), at their length on
#: 2026-12-25: each may only shrink; split along its named steps, then delete its line here
NOT_YET_SPLIT = {
    "bearing_cy/static.py equilibrium": 90,
    "solvers/crosscheck.py advance": 85,
    "solvers/api.py simulate": 126,
}


def long_functions(source, name="<source>"):
    """``(name:line function, lines)`` of every function in ``source`` over MAX_LINES lines
    (decorators and docstring included)."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            first = min([node.lineno] + [d.lineno for d in node.decorator_list])
            n = node.end_lineno - first + 1
            if n > MAX_LINES:
                out.append((f"{name}:{node.lineno} {node.name}", n))
    return out


def test_no_function_over_80_lines():
    found = []
    for top in TOPS:
        for d, dirs, files in os.walk(os.path.join(ROOT, top)):
            dirs[:] = [x for x in dirs if x not in ("__pycache__", "build")]
            for f in files:
                if f.endswith(".py"):
                    path = os.path.join(d, f)
                    with open(path, encoding="utf-8") as fh:
                        found += long_functions(fh.read(), os.path.relpath(path, ROOT))
    bad = []
    for where, n in found:
        path, rest = where.split(":", 1)
        key = f"{path} {rest.split()[1]}"
        if n > NOT_YET_SPLIT.get(key, MAX_LINES):
            bad.append(f"{where}: {n}")
    assert not bad, "functions over 80 lines:\n" + "\n".join(bad)
    # a function split is struck from the list
    gone = set(NOT_YET_SPLIT) - {f"{w.split(':')[0]} {w.split()[1]}" for w, _ in found}
    assert not gone, f"split already, delete from NOT_YET_SPLIT: {sorted(gone)}"


def test_the_check_sees_a_long_function():
    body = "".join(f"    x{i} = {i}\n" for i in range(MAX_LINES))
    assert [n for _, n in long_functions("def f():\n" + body)] == [MAX_LINES + 1]
    assert long_functions("def g():\n" + body[:-len("    x79 = 79\n")]) == []
