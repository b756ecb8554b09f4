#!/usr/bin/env bash
# The main job: the paper's default case (outer race, 0.5 mm, 22 kg, dry, 1500 rpm) with CVODE,
# writing summary.json, the signal, spectra plots and a Rerun recording into out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
export MPLBACKEND=Agg
exec ${PYTHON:-python3} -m bearing_cy.cli simulate --out out --rrd out/default.rrd "$@"
