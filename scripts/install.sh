#!/usr/bin/env bash
# Install everything bearing_cy needs on Debian 12 into the project's own virtual environment
# .venv (git-ignored), from the locked versions in requirements/lock.txt, then build the Cython
# extensions in place and install the project editable into .venv (console script
# .venv/bin/bearing-cy). Nothing is pip-installed into the system's interpreter. Safe to run twice:
# the second run skips pip while the lock file is unchanged, and the build while the sources are.
#   bash scripts/install.sh [--with-browser]     (--with-browser: also apt's chromium, for the test
#                                                 that renders the Rerun web viewer)
# PYTHON=/path/to/python3.11 picks the interpreter the environment is made from (default python3).
set -euo pipefail
cd "$(dirname "$0")/.."
HERE=$(pwd)
SUDO=""
if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
PY=${PYTHON:-python3}
VENV="$HERE/.venv"
VPY="$VENV/bin/python"
LOCK=requirements/lock.txt

APT="libsundials-dev"
command -v gcc >/dev/null 2>&1 || APT="$APT build-essential"
if [ "${1:-}" = "--with-browser" ]; then APT="$APT chromium"; fi
# Debian's own python3 makes a virtual environment only with python3-venv (ensurepip)
if [ ! -x "$VPY" ] && ! "$PY" -c "import ensurepip, venv" >/dev/null 2>&1; then
  APT="$APT python3-venv"
fi
# pip, quiet; this machine's pip configuration names extra local package folders that may not
# hold a given package, and pip says so once per package: those notices are dropped, not others
pipq() {
  "$VPY" -m pip "$@" 2> >(grep -v "is ignored: it is neither a file nor a directory" >&2)
}
missing=""
for p in $APT; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  echo "[install] apt:$missing"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing </dev/null
fi

# the environment: made once; made again if its interpreter no longer runs (moved, upgraded)
if [ -x "$VPY" ] && ! "$VPY" -c "import sys" >/dev/null 2>&1; then
  echo "[install] .venv does not run any more: making it again"
  rm -rf "$VENV"
fi
if [ ! -x "$VPY" ]; then
  echo "[install] making the virtual environment .venv ($("$PY" --version 2>&1), $PY -m venv)"
  "$PY" -m venv "$VENV"
fi

# the locked Python packages: only when the lock file differs from the one last installed
want=$(sha256sum "$LOCK" | cut -d' ' -f1)
have=$(cat "$VENV/.bearing_cy-lock.sha256" 2>/dev/null || true)
if [ "$want" != "$have" ]; then
  echo "[install] pip: the locked versions of $LOCK into .venv (a few minutes the first time)"
  pipq install -q --disable-pip-version-check --no-input -r "$LOCK"
  echo "$want" > "$VENV/.bearing_cy-lock.sha256"
  rm -f "$VENV/.bearing_cy-editable"        # new build tools: install the project again
else
  echo "[install] .venv already holds the versions of $LOCK (pip skipped)"
fi

# the compiled extensions, in place; setup.py rebuilds only what changed
echo "[install] building the Cython extensions in place (setup.py build_ext --inplace;" \
     "about 3 minutes when the .pyx files changed, seconds otherwise)"
"$VPY" setup.py -q build_ext --inplace
echo "[install] extensions: $(ls bearing_cy/*.so solvers/*.so 2>/dev/null | wc -l) built"

# console script .venv/bin/bearing-cy: the project installed editable into .venv, once per
# checkout (redone when the environment's build tools changed or the checkout moved)
if [ "$(cat "$VENV/.bearing_cy-editable" 2>/dev/null || true)" != "$HERE" ] \
   || [ ! -x "$VENV/bin/bearing-cy" ]; then
  echo "[install] pip install -e . into .venv (console script .venv/bin/bearing-cy)"
  pipq install -q --disable-pip-version-check --no-input --no-build-isolation \
      --no-deps -e .
  echo "$HERE" > "$VENV/.bearing_cy-editable"
fi
echo "[install] ok: $VPY ($("$VPY" --version 2>&1)); run .venv/bin/bearing-cy, or" \
     "source .venv/bin/activate first"
