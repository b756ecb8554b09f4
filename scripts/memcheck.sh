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
grep -E "ERROR SUMMARY|definitely lost|indirectly lost|possibly lost|still reachable|Invalid (read|write)" "$LOG" | sort | uniq -c | sed 's/^/  /'
# error records (blank-line separated blocks) that have one of our frames
ours=$(awk -v RS= '/(_model|_cvode|_rk4)\.cpython/ && /(Invalid|uninitialised|Mismatched|free\(\)|definitely lost)/' "$LOG")
n=$(printf '%s' "$ours" | grep -cE "Invalid (read|write)|uninitialised|Mismatched|Invalid free|definitely lost")
echo "records with a frame in bearing_cy/_model, solvers/_cvode or solvers/_rk4: $n"
if [ "$n" -gt 0 ]; then
  printf '%s\n' "$ours" | head -80
  exit 1
fi
[ $rc -eq 0 ] || exit 1
echo "memcheck: no invalid read or write, no uninitialised use and no definite leak in our extensions"
