"""examples/: the scripts run and say what they claim, and the notebook executes (nbclient).

Each script runs in this test's temporary folder, with short durations; its numbers are checked
against the scenario's own characteristic frequencies and the static load distribution, not
against stored results."""
import os
import runpy
import shutil

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EX = os.path.join(ROOT, "examples")
CWRU = os.path.join(os.path.dirname(ROOT), "shared", "data", "cwru")


def _script(name):
    return runpy.run_path(os.path.join(EX, f"{name}.py"), run_name="example")


def test_paper_case_shows_the_outer_race_fault_lines(capsys):
    r = _script("paper_case")["main"](duration=0.3)
    bpfo = r.scenario.frequencies()["bpfo"]
    top = r.peaks()[:3]
    # the strongest lines are BPFO harmonics, each at k x BPFO within the 1 kHz record's bin
    df = 1.0 / (len(r.sensor("velocity", fs=1000.0)[1]) / 1000.0)
    for p in top:
        assert p["label"].endswith("xBPFO"), top
        k = int(p["label"].split("x")[0])
        assert abs(p["freq_hz"] - k * bpfo) <= df
    assert f"BPFO = {bpfo:.2f} Hz" in capsys.readouterr().out


def test_impact_study_events_and_peak_force():
    from bearing_cy.static import load_distribution
    r, kept = _script("impact_study")["main"](duration=0.1)
    assert len(kept) > 0 and not kept.settling.any() and (kept.t >= 0.05).all()
    # the largest dynamic contact force exceeds the static Q_max of the same scenario
    assert r.impacts["peak_force_n"] > load_distribution(r.scenario)["q_max"]


def test_sweep_plot_writes_its_figure(tmp_path):
    df, png = _script("sweep_plot")["main"](out=str(tmp_path / "sw"), loads_kg=(12, 32),
                                            duration=0.1)
    assert list(df["load_kg"]) == [12.0, 32.0] and df["ok"].all()
    assert os.path.getsize(png) > 5000
    with open(png, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"


@pytest.mark.skipif(not os.path.isdir(CWRU), reason=f"{CWRU} absent")
def test_measured_record_is_diagnosed_inner():
    d = _script("measured_record")["main"](CWRU, seconds=1.0)
    assert d.fault == "inner"


def test_notebook_executes(tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    work = tmp_path / "examples"
    shutil.copytree(EX, work)
    if os.path.isdir(CWRU):
        monkeypatch.setenv("BEARING_CY_CWRU", CWRU)
    # the kernel imports this checkout, whatever is installed
    monkeypatch.setenv("PYTHONPATH", ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(work / "tour.ipynb", as_version=4)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(work)}})
    client.execute()
    text = "\n".join(o.get("text", "") or str(o.get("data", {}).get("text/plain", ""))
                     for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []))
    from bearing_cy import Scenario
    # the paper's case: the model's BPFO (the kinematic 77.28 Hz less the cage's mean slip)
    assert f"BPFO = {Scenario().frequencies()['bpfo']:.2f} Hz" in text
    assert not any(o.get("output_type") == "error" for c in nb.cells
                   for o in c.get("outputs", []))
    if os.path.isdir(CWRU):
        assert "inner (clear)" in text or "diagnosis: inner" in text
