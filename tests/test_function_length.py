"""No function of the project is longer than 80 lines (issue 22): a long function is split along
the steps its comments name. A function's docstring is not counted: it is documentation, not
code (a numpydoc docstring with its example is often longer than the code it documents).

The Python sources are read with ``ast`` (decorators counted); the Cython sources (.pyx, .pxi,
.pxd) with a simple line scanner, :func:`long_cython_functions`. Generated code aside."""
import ast
import glob
import os
import re

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOPS = ("bearing_cy", "solvers", "viz", "studies", "bench", "scripts")
CYTHON = ("bearing_cy/*.pyx", "bearing_cy/*.pxi", "bearing_cy/*.pxd", "solvers/*.pyx",
          "solvers/*.pxd")
MAX_LINES = 80


def _docstring_lines(node):
    """Lines of the docstring of the function ``node`` (0 without one)."""
    first = node.body[0]
    if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
            and isinstance(first.value.value, str)):
        return first.end_lineno - first.lineno + 1
    return 0


def long_functions(source, name="<source>"):
    """``(name:line function, lines)`` of every function in ``source`` over MAX_LINES lines
    (decorators included, the docstring not)."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            first = min([node.lineno] + [d.lineno for d in node.decorator_list])
            n = node.end_lineno - first + 1 - _docstring_lines(node)
            if n > MAX_LINES:
                out.append((f"{name}:{node.lineno} {node.name}", n))
    return out


_CY_START = re.compile(r"^(\s*)(cdef|cpdef|def)\s+[^=]*\(")
_CY_NOT_FUNCTION = re.compile(r"^\s*(cdef|cpdef)\s+(extern|class|struct|union|enum|packed)\b")
_TRIPLE = re.compile(r"\"\"\"|'''")


def _code(line):
    """``line`` without its comment, stripped (a ``#`` in a string is rare in our sources)."""
    return line.split("#", 1)[0].strip()


def _indent(line):
    return len(line) - len(line.lstrip())


def _cython_definition_end(lines, i):
    """Index of the last line of the signature starting at ``lines[i]`` if it is a function
    definition (the parentheses closed, then ``:``), else None (a declaration)."""
    depth = 0
    for j in range(i, min(i + 30, len(lines))):
        code = _code(lines[j])
        depth += code.count("(") + code.count("[") - code.count(")") - code.count("]")
        if depth <= 0:
            return j if code.endswith(":") else None
    return None


def _cython_docstring(lines, j):
    """Number of lines of a docstring starting at ``lines[j]`` (0 if none is there)."""
    s = lines[j].strip() if j < len(lines) else ""
    m = re.match(r"^[rRuU]?(\"\"\"|''')", s)
    if not m:
        return 0
    if s.count(m.group(1)) >= 2:
        return 1
    for k in range(j + 1, len(lines)):
        if m.group(1) in lines[k]:
            return k - j + 1
    return len(lines) - j


def long_cython_functions(source, name="<source>"):
    """``(name:line function, lines)`` of every Cython function (``def``, ``cdef``,
    ``cpdef``) in ``source`` over MAX_LINES lines, by a line scanner: a function starts at its
    definition (``cdef extern``, ``cdef class``, ``cdef struct`` and declarations aside) and
    ends at its last code line before the next non-blank, non-comment line indented at or less
    than its start (lines inside triple-quoted strings aside); its docstring is not counted."""
    lines = source.splitlines()
    out = []
    for i, line in enumerate(lines):
        m = _CY_START.match(line)
        if not m or _CY_NOT_FUNCTION.match(line):
            continue
        sig_end = _cython_definition_end(lines, i)
        if sig_end is None:
            continue
        base = len(m.group(1).expandtabs())
        doc = _cython_docstring(lines, sig_end + 1)
        last, in_string = sig_end, False
        for k in range(sig_end + 1 + doc, len(lines)):
            code = _code(lines[k]) if not in_string else lines[k].strip()
            if not in_string and code and _indent(lines[k].expandtabs()) <= base:
                break
            if code:
                last = k
            if len(_TRIPLE.findall(lines[k])) % 2:
                in_string = not in_string
        n = last - i + 1 - doc
        if n > MAX_LINES:
            fname = re.search(r"(\w+)\s*\(", line[m.end(2):]).group(1)
            out.append((f"{name}:{i + 1} {fname}", n))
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
    assert not found, "functions over 80 lines:\n" + "\n".join(f"{w}: {n}" for w, n in found)


def test_no_cython_function_over_80_lines():
    paths = sorted(p for pattern in CYTHON for p in glob.glob(os.path.join(ROOT, pattern)))
    assert paths, "no Cython sources found"
    found = []
    for path in paths:
        with open(path, encoding="utf-8") as fh:
            found += long_cython_functions(fh.read(), os.path.relpath(path, ROOT))
    assert not found, ("Cython functions over 80 lines:\n"
                       + "\n".join(f"{w}: {n}" for w, n in found))


def test_the_check_sees_a_long_function():
    body = "".join(f"    x{i} = {i}\n" for i in range(MAX_LINES))
    assert [n for _, n in long_functions("def f():\n" + body)] == [MAX_LINES + 1]
    assert long_functions("def g():\n" + body[:-len("    x79 = 79\n")]) == []
    # the docstring is not counted
    doc = '    """A docstring\n    of three\n    lines."""\n'
    assert long_functions("def h():\n" + doc + body[:-len("    x79 = 79\n")]) == []
    assert [n for _, n in long_functions("def h():\n" + doc + body)] == [MAX_LINES + 1]


def test_the_scanner_sees_a_long_cython_function():
    body = "".join(f"        x{i} = {i}\n" for i in range(MAX_LINES - 1))
    doc = '        """A docstring\n\n        of three lines."""\n'
    src = ("cdef extern from \"x.h\":\n    double f(double x) nogil\n\n"
           "cdef double a = g(1)\ncdef double h(double x) nogil\n\n"
           "cdef class K:\n    cdef int n\n\n"
           "    cdef double long_one(self, double x,\n"
           "                         double y) nogil:\n" + doc + body + "        # a comment\n"
           "\n    # a comment at the class's indentation\n    cpdef int short(self):\n"
           "        return 1\n\n"
           "def tail():\n    pass\n")
    assert long_cython_functions(src) == [("<source>:10 long_one", MAX_LINES + 1)]
    # one line shorter: within the limit; a declaration without ``:`` is no function
    short = src.replace("        x0 = 0\n", "", 1)
    assert long_cython_functions(short) == []
