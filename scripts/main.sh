#!/usr/bin/env bash
# The main job: the paper's default case (outer race, 0.5 mm, 22 kg, dry, 1500 rpm) with CVODE,
# writing summary.json, the signal, spectra plots and a Rerun recording into out/, with the
# project's own environment .venv (made by scripts/install.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
export MPLBACKEND=Agg
# 4.096 s after settling: the paper's instrument record, 4096 samples at 1 kHz; out/ is this job's own
# folder: --overwrite replaces its previous outputs (safe to run twice)
exec .venv/bin/python -m studies.cli simulate --duration 4.096 --out out --overwrite --rrd out/default.rrd "$@"
