"""bench/run.py in smoke mode: it runs end to end, its JSON has every field, and its accuracy
numbers say what the physics says (no timings)."""
import json
import math
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

ROW_FIELDS = {"solver", "label", "options", "span_s", "status", "message", "wall_s",
              "wall_per_sim_s", "steps_per_sim_s", "rhs_per_sim_s", "jac_per_sim_s", "events",
              "harmonic_err_pct", "harmonic_err_max_pct", "rms_err_pct", "x_vs_rk4",
              "x_vs_numpy"}


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    env = dict(os.environ, MPLBACKEND="Agg")
    subprocess.run([sys.executable, os.path.join(ROOT, "bench", "run.py"), "--smoke",
                    "--json", str(out)], check=True, env=env, cwd=ROOT, capture_output=True)
    with open(out / "results.json") as fh:
        res = json.load(fh)
    return out, res


def test_smoke_json_has_every_field(smoke):
    out, res = smoke
    assert (out / "bench.png").stat().st_size > 1000
    assert res["meta"]["smoke"] is True
    assert [c["lubricated"] for c in res["cases"]] == [False, True]
    for case in res["cases"]:
        assert {r["solver"] for r in case["rows"]} == {"rk4", "cvode"}
        for r in case["rows"]:
            assert ROW_FIELDS <= set(r), ROW_FIELDS - set(r)
            assert r["status"] == 0 and r["steps_per_sim_s"] > 0 and r["events"] >= 1
            # errors are against RK4 at 1e-7 s: finite; every solver sees the same passages
            assert all(math.isfinite(e) for e in r["harmonic_err_pct"])
            assert math.isfinite(r["rms_err_pct"])
            assert r["events"] == case["rows"][0]["events"]
        assert case["rows"][0]["x_vs_rk4"] == 1.0
        assert len(case["reference_harmonics_mm_s"]) == 3
        # RK4 at its default step (1e-6 s dry, 2.5e-7 s lubricated) converges to the 1e-7 s
        # reference: its 1x-3x BPFO amplitudes within 1 %
        rk4 = next(r for r in case["rows"] if r["solver"] == "rk4")
        assert max(rk4["harmonic_err_pct"]) < 1.0, rk4["harmonic_err_pct"]
    for name in ("dry", "lubricated"):
        curve = res["rtol_curve"][name]
        assert [p["rtol"] for p in curve["points"]] == [1e-3, 1e-4]
        assert "cheapest_within_1pct" in curve
        # CVODE converges as rtol tightens: a tenth of the tolerance, less error
        loose, tight = curve["points"]
        assert tight["harmonic_err_max_pct"] < loose["harmonic_err_max_pct"]
        prof = res["step_profile"][name]
        assert sum(prof["steps_per_bin"]) > 0 and prof["events"] >= 1
    cost = res["rhs_cost"]
    assert {(c["lubricated"], c["nb"]) for c in cost} == {(l, n) for l in (False, True)
                                                          for n in (8, 16, 32)}
    assert all(c["rhs_ns"] > 0 and c["jac_ns"] > 0 for c in cost)
    sc = res["scaling"]
    assert {p["nb"] for p in sc["balls"]} == {8, 16}
    assert all(p["peak_rss_mb"] > 10 and p["status"] == 0 for p in sc["balls"] + sc["duration"])
    sw = res["sweep"]
    assert sw["ok"] == sw["cases"] == 2 and sw["paper_grid_cases"] == 64
    assert sw["cases_per_min"] > 0
    # issue 15: the reduced model's rows, the paper grid with each model, the equivalence
    for case in res["cases"]:
        red = [r for r in case["rows"] if r.get("model") == "reduced"]
        assert len(red) == 1 and red[0]["solver"] == "cvode"
        # its error against the full model's RK4 1e-7 s: the 1x-3x lines within a few %
        assert max(red[0]["harmonic_err_pct"]) < 10.0, red[0]["harmonic_err_pct"]
    assert {r.get("model") for r in res["rhs_cost"]} >= {"reduced"}
    for name in ("dry", "lubricated"):
        assert len(res["rtol_curve_reduced"][name]["points"]) == 2
    g = res["paper_grid"]
    assert set(g) == {"quasistatic", "dynamic"} and all(v["ok"] == v["cases"] == 4
                                                        for v in g.values())
    eq = res["equivalence"]
    assert len(eq["rows"]) == 4 and eq["reduced_vs_full"]["stats"]["all"]["1x-3x"]["n"] == 12


def test_report_renders_every_section(smoke, tmp_path):
    out, res = smoke
    md = tmp_path / "performance.md"
    subprocess.run([sys.executable, os.path.join(ROOT, "bench", "report.py"), "--json",
                    str(out / "results.json"), "--out", str(md), "--history", "none"],
                   check=True, cwd=ROOT)
    text = md.read_text()
    for head in ("Solvers side by side", "accuracy", "RHS", "balls", "Sweep",
                 "reduced model against the full model", "The paper's grid, each model"):
        assert head.lower() in text.lower(), head
