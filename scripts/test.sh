#!/usr/bin/env bash
# The whole test suite: installs what it needs, builds, then runs pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh --with-browser
# keep Rerun's usage analytics out of test runs without touching the user's own setting
export XDG_CONFIG_HOME="${TMPDIR:-/tmp}/bearing_cy_xdg_config" XDG_DATA_HOME="${TMPDIR:-/tmp}/bearing_cy_xdg_data"
export MPLBACKEND=Agg
exec ${PYTHON:-python3} -m pytest -q tests "$@"
