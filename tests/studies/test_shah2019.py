"""``bearing-cy reproduce shah2019 --reduced``: the paper's study end to end on a small grid.

The report must be built from the run alone: it is checked against the run's JSON (re-rendered,
and number by number), the kinematic frequencies against the closed-form kinematics, and the
claim shares against a recount from the stored cases.
"""
import copy
import json
import math
import os
import re

import numpy as np
import pytest

from bearing_cy import Scenario
from studies.cli import main
from studies import shah2019 as rp

FIGURES = ("fig8_spectra.png", "fig9_spectra.png", "fig21_spectra.png", "amplitude_vs_load.png",
           "amplitude_vs_size.png", "sensitivity.png", "amplitude_vs_speed.png")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduction")
    code = main(["reproduce", "shah2019", "--reduced", "--out", str(out), "--no-progress",
                 "--workers", "2"])
    assert code == 0
    with open(out / "results.json") as fh:
        doc = json.load(fh)
    return out, doc, (out / "README.md").read_text()


def _section(text, title):
    part = text.split(f"## {title}", 1)[1]
    return part.split("\n## ", 1)[0]


def test_report_figures_and_results_exist(run):
    out, doc, text = run
    for name in FIGURES + ("README.md", "results.json", "spectra.npz"):
        p = out / name
        assert p.exists() and p.stat().st_size > 0, name
    for name in FIGURES:
        assert f"]({name})" in text
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert all(r["status"] >= 0 for r in doc["cases"])
    # the reduced grid: 2 loads x 2 widths x 2 races x 2 contacts + 2 x 2 healthy
    assert len([r for r in doc["cases"] if r["group"] == "grid"]) == 20
    with np.load(out / "spectra.npz") as z:
        for r in doc["cases"]:
            A = z[f"A_{r['id']}"]
            f = z[f"f_{len(A)}"]
            # the stored spectrum is the one the lines were read from, on the record's grid
            near = np.abs(f - r["lines"]["1xBPFO"]["hz"]) <= 1.01 * (f[1] - f[0])
            assert r["lines"]["1xBPFO"]["mm_s"] == pytest.approx(float(A[near].max()), rel=1e-6)
            assert f[1] - f[0] == pytest.approx(r["df_hz"], rel=1e-12)


def test_claims_table_has_all_eight_rows_with_a_verdict(run):
    _, doc, text = run
    rows = [ln for ln in _section(text, "The paper's claims").splitlines()
            if re.match(r"\| \d \|", ln)]
    assert [int(ln.split("|")[1]) for ln in rows] == list(range(1, 9))
    for ln, c in zip(rows, doc["claims"]):
        verdict = ln.rstrip(" |").split("|")[-1].strip().strip("*")
        assert verdict in ("agrees", "disagrees")
        assert verdict == c["verdict"]
        assert c["number"] in ln
        if verdict == "disagrees":
            assert f"**Claim {c['n']}.**" in text and c["why"]


def test_frequency_table_kinematics_equal_the_scenarios(run):
    _, doc, text = run
    s = Scenario()
    fr = s.bearing.frequencies(s.speed)
    rows = {r["line"]: r for r in doc["frequency_table"]}
    assert rows["BPFO"]["kinematic_hz"] == fr["bpfo"]
    assert rows["BPFI"]["kinematic_hz"] == fr["bpfi"]
    # independently: the closed form with the paper's geometry, and the paper's printed values
    d, D, nb, fs = 10.36, 45.6, 8, 25.0
    assert fr["bpfo"] == pytest.approx(nb / 2 * fs * (1 - d / D), rel=1e-12)
    assert fr["bpfi"] == pytest.approx(nb / 2 * fs * (1 + d / D), rel=1e-12)
    table = _section(text, "Frequency table")
    line = next(ln for ln in table.splitlines() if ln.startswith("| BPFO |"))
    cells = [c.strip() for c in line.split("|")[1:-1]]
    assert cells[2] == f"{fr['bpfo']:.2f}" == "77.28"
    assert cells[3] == "77.28" and cells[4] == "78.89"          # the paper's, as data
    line = next(ln for ln in table.splitlines() if ln.startswith("| BPFI |"))
    assert [c.strip() for c in line.split("|")[1:-1]][2] == f"{fr['bpfi']:.2f}" == "122.72"
    assert "5.24 % dry, 3.51 % lubricated" in table
    # the error column is the stated formula applied to the stored peak
    bp = rows["BPFO"]["dry"]
    assert bp["error_pct"] == pytest.approx(abs(bp["peak_hz"] - 78.89) / 78.89 * 100, rel=1e-12)


def test_report_numbers_are_those_of_the_json(run):
    _, doc, text = run
    assert rp.render(doc) == text                        # the report is a function of the JSON
    changed = copy.deepcopy(doc)
    r = next(c for c in changed["cases"] if c["group"] == "grid" and c["race"] == "outer")
    r["fault_mm_s"] *= 3.0
    assert rp.render(changed) != text                    # ... and it reads the data
    # number by number: every grid case's 1x fault amplitude is in its table cell
    grid = [c for c in doc["cases"] if c["group"] == "grid" and c["race"] != "none"]
    for race, name in (("outer", "BPFO"), ("inner", "BPFI")):
        block = text.split(f"1×{name} amplitude, mm/s, {race} race", 1)[1].split("\n\n", 2)[1]
        for c in doc["cases"]:
            if c["group"] == "grid" and c["race"] == race:
                row = next(ln for ln in block.splitlines()
                           if ln.startswith(f"| {c['load_kg']:.3g} |"))
                cells = [x.strip() for x in row.split("|")[2:-1]]
                widths = sorted({x["width_mm"] for x in grid})
                col = widths.index(c["width_mm"]) + (len(widths) if c["lubricated"] else 0)
                assert cells[col] == f"{c['fault_mm_s']:.3g}"
    assert f"{doc['wall_s']['total']:.3g} s" in text


def test_claim_shares_recount_from_the_cases(run):
    _, doc, _ = run
    grid = [c for c in doc["cases"] if c["group"] == "grid" and c["race"] != "none"]
    dry = {(c["race"], c["load_kg"], c["width_mm"]): c["fault_mm_s"] for c in grid
           if not c["lubricated"]}
    below = [c["fault_mm_s"] < dry[(c["race"], c["load_kg"], c["width_mm"])]
             for c in grid if c["lubricated"]]
    assert doc["claims"][6]["values"]["share"] == pytest.approx(np.mean(below))
    outer = {(c["load_kg"], c["width_mm"], c["lubricated"]): c["lines"]["1xBPFO"]["mm_s"]
             for c in grid if c["race"] == "outer"}
    more = [outer[(c["load_kg"], c["width_mm"], c["lubricated"])] > c["lines"]["1xBPFI"]["mm_s"]
            for c in grid if c["race"] == "inner"]
    assert doc["claims"][7]["values"]["share"] == pytest.approx(np.mean(more))
    healthy = [c for c in doc["cases"] if c["group"] == "grid" and c["race"] == "none"]
    assert doc["claims"][0]["values"]["share_fs"] == pytest.approx(
        np.mean([c["lines"]["1xfr"]["present"] for c in healthy]))


def test_line_reading_on_a_synthetic_spectrum():
    # a known line at 77.28 Hz on a small floor: present, its amplitude and frequency recovered
    fs, n = 1000.0, 4096
    t = np.arange(n) / fs
    rng = np.random.default_rng(1)
    x = 0.5 * np.sin(2 * np.pi * 77.28 * t) + 1e-4 * rng.standard_normal(n)
    from bearing_cy.signals.spectra import amplitude_spectrum
    f, A = amplitude_spectrum(x, fs, window="hann")
    floor, lines = rp.read_spectrum(f, A, {"a": 77.28, "b": 25.0})
    assert lines["a"]["present"] and not lines["b"]["present"]
    assert lines["a"]["peak_hz"] == pytest.approx(77.28, abs=0.05)
    assert 0.5 * 0.84 < lines["a"]["mm_s"] <= 0.5 * 1.001     # Hann scalloping <= 16 %
    assert floor < 1e-3


def test_bad_input_is_refused_before_running(tmp_path, capsys):
    assert main(["reproduce", "shah2019", "--reduced", "--duration", "-1", "--out",
                 str(tmp_path)]) == 2
    assert "duration (s)" in capsys.readouterr().err
    assert not os.listdir(tmp_path)
    assert main(["reproduce", "shah2019", "--workers", "0", "--out", str(tmp_path)]) == 2
    assert math.isfinite(rp.TREND_SHARE)


def test_reanalysis_of_the_stored_cases_gives_the_same_report(run):
    # what --report-only does, without the figures: the claims come from the stored cases
    _, doc, text = run
    again = {k: copy.deepcopy(v) for k, v in doc.items()
             if k not in ("claims", "frequency_table", "sensitivity", "speed", "physics")}
    rp.analyse(again)
    assert rp.render(again) == text


def test_study_cases_run_the_same_on_a_dask_cluster():
    """The reproduction goes through the sweep engine's executors: a Dask LocalCluster gives the
    same per-case summaries (line amplitudes, floor, spectrum) as local processes."""
    distributed = pytest.importorskip("distributed")
    grid, _, _ = rp.study_cases(reduced=True)
    dry = [c for c in grid if not c["lubricated"]]
    cases = [next(c for c in dry if c["race"] == r) for r in ("none", "outer", "inner")]
    local = rp.run_cases(cases, duration=0.05, settle=0.02, workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        dask = rp.run_cases(cases, duration=0.05, settle=0.02, scheduler=client, progress=False)
    for a, b in zip(local, dask):
        assert a["status"] == b["status"] == 0
        assert a["fault_mm_s"] == b["fault_mm_s"] and a["floor_mm_s"] == b["floor_mm_s"]
        np.testing.assert_array_equal(a["_spectrum"], b["_spectrum"])
    assert {a["fault"] for a in local} == {"VC", "BPFO", "BPFI"}
