#!/usr/bin/env bash
# The whole test suite: installs what it needs into .venv (scripts/install.sh), builds, then runs
# pytest with the environment's interpreter (its bin/ first on PATH, for the `rerun` viewer).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh --with-browser
# keep Rerun's usage analytics out of test runs without touching the user's own setting
export XDG_CONFIG_HOME="${TMPDIR:-/tmp}/bearing_cy_xdg_config" XDG_DATA_HOME="${TMPDIR:-/tmp}/bearing_cy_xdg_data"
export MPLBACKEND=Agg
export PATH="$(pwd)/.venv/bin:$PATH"
exec .venv/bin/python -m pytest -q tests "$@"
