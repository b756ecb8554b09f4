#!/usr/bin/env bash
# Install everything bearing_cy needs on Debian 12, then build it in place. Safe to run twice.
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
APT="libsundials-dev"
command -v gcc >/dev/null 2>&1 || APT="$APT build-essential"
# the test suite also renders the Rerun web viewer in headless Chromium
if [ "${1:-}" = "--with-browser" ]; then APT="$APT chromium"; fi
missing=""
for p in $APT; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  echo "[install] apt:$missing"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing
fi
PY=${PYTHON:-python3}
# Debian's own python3 is "externally managed" (PEP 668): pip then needs an explicit go-ahead
PIPX=""
if [ -f "$($PY -c 'import sysconfig; print(sysconfig.get_path("stdlib"))')/EXTERNALLY-MANAGED" ]; then
  PIPX="--break-system-packages"
fi
need=0
$PY - <<'PYEOF' || need=1
import importlib.util, sys
mods = ["numpy", "scipy", "matplotlib", "pandas", "pyarrow", "tqdm", "Cython", "sksundae", "rerun",
        "pytest", "hypothesis", "datafusion", "dask", "distributed", "xarray", "sklearn"]
missing = [m for m in mods if importlib.util.find_spec(m) is None]
sys.exit(1 if missing else 0)
PYEOF
if [ "$need" = "1" ]; then
  echo "[install] pip: Python dependencies"
  $PY -m pip install -q --disable-pip-version-check $PIPX "setuptools>=61" wheel "cython>=3.0" \
      "numpy>=1.24" "scipy>=1.10" "matplotlib>=3.6" "pandas>=2.0" "pyarrow>=14" "tqdm>=4.60" \
      "scikit-sundae>=1.2" "rerun-sdk[catalog]==0.41.*" "pytest>=7" "hypothesis>=6" \
      "dask>=2024" "distributed>=2024" "xarray>=2023.1" "scikit-learn>=1.3"
fi
echo "[install] building the Cython extensions (setup.py build_ext --inplace)"
$PY setup.py -q build_ext --inplace >/dev/null
# console script `bearing-cy`: an editable install without rebuilding isolation
# (checked from / so that this folder's own packages do not hide where the installed ones are;
# an install of an older layout, without studies/ or with another entry point, is redone)
HERE=$(pwd)
if ! command -v bearing-cy >/dev/null 2>&1 || ! (cd / && $PY -c "
import sys
from importlib.metadata import entry_points
import bearing_cy, studies
ep = [e.value for e in entry_points(group='console_scripts') if e.name == 'bearing-cy']
here = all(m.__file__.startswith('$HERE/') for m in (bearing_cy, studies))
sys.exit(0 if here and ep == ['studies.cli:main'] else 1)") 2>/dev/null; then
  echo "[install] pip install -e . (console script bearing-cy)"
  $PY -m pip install -q --disable-pip-version-check $PIPX --no-build-isolation --no-deps -e .
fi
echo "[install] ok"
