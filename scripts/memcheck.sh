#!/usr/bin/env bash
# Memory safety of the compiled extensions under valgrind memcheck (valgrind 3.19):
# short runs of every C path (scripts/memcheck_cases.py). Python runs with PYTHONMALLOC=malloc
# so that valgrind sees every allocation; CPython's own noise is suppressed (Debian's
# python3.supp) and the report is then filtered on frames in our .so files:
#   - invalid reads/writes, uses of uninitialised values, bad frees whose stack has a frame in
#     bearing_cy/_model, solvers/_cvode or solvers/_rk4;
#   - definite leaks allocated from those frames.
# Usage: bash scripts/memcheck.sh [LOG]   (exit 0: none found; 1: some found; 2: valgrind missing)
set -u
cd "$(dirname "$0")/.."
LOG=${1:-memcheck.log}
if ! command -v valgrind >/dev/null; then
  echo "valgrind not found (Debian: apt-get install valgrind)" >&2
  exit 2
fi
SUPP=()
[ -f /usr/lib/valgrind/python3.supp ] && SUPP=(--suppressions=/usr/lib/valgrind/python3.supp)
# the interpreter itself, not a wrapper script (pyenv shims): valgrind must run Python
PY=$("${PYTHON:-python3}" -c "import sys; print(sys.executable)")
PYTHONMALLOC=malloc valgrind --tool=memcheck --leak-check=full --show-leak-kinds=definite \
  --errors-for-leak-kinds=definite --num-callers=40 "${SUPP[@]}" --log-file="$LOG" \
  "$PY" scripts/memcheck_cases.py
rc=$?
echo "python exit code: $rc"
# valgrind's records are blocks of "==PID== " lines separated by an empty one; keep the summary
# and the error or definite-leak records that have a frame in our extensions (or in SUNDIALS,
# which only they call)
"$PY" - "$LOG" <<'PYEOF'
import re, sys
text = open(sys.argv[1], errors="replace").read()
lines = [re.sub(r"^==\d+== ?", "", l) for l in text.splitlines()]
for l in lines:
    if re.match(r"\s*(definitely|indirectly|possibly) lost:|\s*still reachable:|ERROR SUMMARY", l):
        print("  " + l.strip())
blocks, cur = [], []
for l in lines:
    if l.strip():
        cur.append(l)
    elif cur:
        blocks.append(cur)
        cur = []
kinds = re.compile(r"Invalid (read|write|free)|uninitialised|Mismatched|definitely lost in loss")
ours = re.compile(r"_model\.|_cvode\.|_rk4\.|7solvers_|10bearing_cy|pymod_exec__(cvode|rk4|model)|sundials|CVode|N_V|SUNLinSol|SUNMat")
hits = [b for b in blocks if kinds.search(b[0]) and any(ours.search(x) for x in b)]
other = sum(1 for b in blocks if kinds.search(b[0])) - len(hits)
print(f"  error or definite-leak records elsewhere (CPython, numpy, ld.so): {other}")
print(f"  records with a frame in bearing_cy/_model, solvers/_cvode, solvers/_rk4 or SUNDIALS: "
      f"{len(hits)}")
for b in hits[:10]:
    print("\n".join("    " + x for x in b[:25]))
sys.exit(1 if hits else 0)
PYEOF
found=$?
[ $found -eq 0 ] && [ $rc -eq 0 ] || exit 1
echo "memcheck: no invalid read or write, no uninitialised use and no definite leak in our extensions"
