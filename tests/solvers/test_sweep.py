"""Sweeps over many cases, in parallel processes."""
import json

import pytest

from bearing_cy import G, Scenario
from bearing_cy.cli import main
from solvers import simulate
from solvers.sweep import grid, summarize, sweep


def test_grid_and_parallel_sweep_match_single_runs():
    cases = grid(Scenario(), load=[12 * G, 32 * G], width=[0.5e-3, 1.0e-3])
    assert [(round(c.load / G), c.defects[0].width) for c in cases] == [
        (12, 0.5e-3), (12, 1.0e-3), (32, 0.5e-3), (32, 1.0e-3)]
    rows = sweep(cases, duration=0.1, settle=0.05, workers=2, progress=False)
    ref = summarize(simulate(cases[3], duration=0.1, settle=0.05))
    assert rows[3]["scenario"] == cases[3]
    assert rows[3]["1xBPFO_mm_s"] == pytest.approx(ref["1xBPFO_mm_s"], rel=1e-12)
    # a wider spall is a deeper drop (psi 6 -> 24 um): more vibration at the same load
    assert rows[1]["velocity_rms_mm_s"] > rows[0]["velocity_rms_mm_s"]
    assert all(r["status"] == 0 for r in rows)


def test_failed_case_does_not_stop_the_sweep():
    rows = sweep([Scenario(), Scenario()], duration=0.02, settle=0.0, workers=1,
                 progress=False, max_num_steps=5)
    assert all(r["status"] == -1 and "CV_TOO_MUCH_WORK" in r["message"] for r in rows)


def test_cli_sweep(tmp_path, capsys):
    out = tmp_path / "sw"
    assert main(["sweep", "--loads-kg", "22", "--widths-mm", "0.5", "1.0", "--contacts", "dry",
                 "--duration", "0.1", "--settle", "0.05", "--workers", "1", "--out", str(out),
                 "--no-progress"]) == 0
    rows = json.loads((out / "sweep.json").read_text())
    assert [r["width_mm"] for r in rows] == [0.5, 1.0]
    assert (out / "sweep.png").stat().st_size > 10000
    assert (out / "sweep.csv").read_text().count("\n") == 3
