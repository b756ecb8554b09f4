"""`bearing-cy simulate` and `bearing-cy analyze` end to end."""
import json

import numpy as np
import pytest
import scipy.io

from studies.cli import main


def test_simulate_writes_outputs(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["simulate", "--duration", "0.3", "--settle", "0.05", "--out", str(out), "--json",
               "--no-progress"])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["solver"] == "cvode"
    for k in ("steps", "rhs_evals", "jac_evals", "events", "wall_s"):
        assert doc["stats"][k] is not None
    assert doc["stats"]["events"] > 0
    # the model's lines, at the cage's mean speed omega_c (1 - 0.3 slip) (MODEL.md D13)
    assert doc["frequencies"]["bpfo"] == pytest.approx(77.28 * (1 - 0.3 * 0.01), abs=0.01)
    assert doc["peaks"] and {"label", "freq_hz", "amplitude_mm_s"} <= set(doc["peaks"][0])
    assert doc["velocity_rms_mm_s"] > 0
    # the peak contact force after settling (fine grid around the passages) and its pressure
    im = doc["impacts"]
    assert im["peak_force_n"] > 162.6 and im["race"] in ("inner", "outer")
    assert 1e9 < im["peak_stress_pa"] < 3e9
    assert json.loads((out / "summary.json").read_text()) == doc
    z = np.load(out / "signal.npz")
    assert len(z["t"]) == 6000 and len(z["v_1k"]) == 300
    csv = np.loadtxt(out / "signal.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(csv[:, 2], z["v_h"])
    pngs = list(out.glob("*.png"))
    assert pngs and all(p.stat().st_size > 5000 for p in pngs)


def test_simulate_rk4_and_solver_failure(tmp_path, capsys):
    assert main(["simulate", "--solver", "rk4", "--duration", "0.02", "--settle", "0",
                 "--no-progress"]) == 0
    assert "rk4" in capsys.readouterr().out
    # a solver failure is reported with SUNDIALS' flag name, not a traceback
    rc = main(["simulate", "--duration", "0.02", "--settle", "0", "--max-steps", "5",
               "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 3 and "CV_TOO_MUCH_WORK" in err


def _cwru_like(path, fs=12000.0, rpm=1797.0, seconds=2.0, seed=0):
    """An outer-race-like signal: impulses at BPFO ringing a 3 kHz resonance, plus noise."""
    rng = np.random.default_rng(seed)
    fr = rpm / 60
    bpfo = 3.5848 * fr
    t = np.arange(int(fs * seconds)) / fs
    x = np.zeros_like(t)
    tau = np.arange(int(0.004 * fs)) / fs
    ring = np.exp(-tau / 0.0006) * np.sin(2 * np.pi * 3000 * tau)
    for t0 in np.arange(0.01, seconds - 0.01, 1 / bpfo):
        i = int(round((t0 + rng.normal(0, 1e-4)) * fs))
        x[i:i + len(ring)] += ring[: len(x) - i]
    x += 0.3 * np.sin(2 * np.pi * fr * t) + rng.normal(0, 0.2, len(t))
    scipy.io.savemat(path, {"X130_DE_time": x[:, None], "X130RPM": np.array([[rpm]])})
    return bpfo


def test_analyze_cwru_like_mat(tmp_path, capsys):
    p = tmp_path / "130.mat"
    bpfo = _cwru_like(p)
    assert main(["analyze", str(p), "--fs", "12000", "--bearing", "skf6205", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    top = doc["peaks"][0]
    assert top["label"] == "1xBPFO"
    assert abs(top["freq_hz"] - bpfo) <= 0.5 + 1e-9        # one bin of a 2 s record
    assert doc["rpm"] == 1797.0 and doc["var"] == "X130_DE_time"
    png = tmp_path / "env.png"
    assert main(["analyze", str(p), "--fs", "12000", "--png", str(png)]) == 0
    assert "1xBPFO" in capsys.readouterr().out
    assert png.stat().st_size > 10000


def test_analyze_errors(tmp_path, capsys):
    assert main(["analyze", str(tmp_path / "missing.mat"), "--fs", "12000"]) == 2
    assert "missing.mat" in capsys.readouterr().err
    p = tmp_path / "x.npy"
    np.save(p, np.random.default_rng(1).normal(size=4096))
    assert main(["analyze", str(p), "--fs", "12000"]) == 2
    assert "--rpm" in capsys.readouterr().err


def test_analyze_prints_the_verdict_first_and_json_has_it(tmp_path, capsys):
    p = tmp_path / "130.mat"
    bpfo = _cwru_like(p)
    assert main(["analyze", str(p), "--fs", "12000"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].startswith("diagnosis: outer (")
    assert main(["analyze", str(p), "--fs", "12000", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    d = doc["diagnosis"]
    assert d["fault"] == "outer" and d["band_source"] == "kurtogram"
    assert d["band_hz"][0] < 3000 < d["band_hz"][1]                 # the ring's resonance
    h = d["evidence"]["BPFO"]["harmonics"]
    assert h and all(r["snr_db"] >= 14.0 for r in h)
    assert abs(h[0]["freq_hz"] / int(h[0]["label"].split("x")[0]) - bpfo) <= 0.5
    assert all("snr_db" in r for r in doc["peaks"])
    # an explicit band overrides the kurtogram; options reach the verdict
    assert main(["analyze", str(p), "--fs", "12000", "--json", "--band-hz", "2000", "4000",
                 "--prewhiten", "--prominence-db", "20"]) == 0
    d = json.loads(capsys.readouterr().out)["diagnosis"]
    assert (d["band_hz"], d["band_source"], d["prewhitened"], d["prominence_db"]) == (
        [2000.0, 4000.0], "given", True, 20.0)
    assert d["kurtogram"] is None
    assert all(r["snr_db"] >= 20.0 for r in d["lines"])


def test_analyze_white_noise_says_none_and_labels_no_fault_line(tmp_path, capsys):
    p = tmp_path / "noise.npz"
    np.savez(p, x=np.random.default_rng(11).normal(size=24000), fs=12000.0, rpm=1797.0)
    png = tmp_path / "n.png"
    assert main(["analyze", str(p), "--json", "--png", str(png)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["diagnosis"]["fault"] == "none"
    assert not [r for r in doc["peaks"] if r["family"] != "fr"]
    assert png.stat().st_size > 10000


def test_simulate_record_switch_and_diagnosis_in_summary(tmp_path, capsys):
    # the outer-race main job, short: its summary labels no BPFI or BSF line, and the verdict on
    # its housing acceleration (the paper's bearing at 1500 rpm) is an outer-race fault
    rec = tmp_path / "acc.mat"
    out = tmp_path / "run"
    assert main(["simulate", "--duration", "1", "--out", str(out), "--json", "--no-progress",
                 "--record", str(rec), "--record-fs", "12000"]) == 0
    doc = json.loads(capsys.readouterr().out)
    labels = [p["label"] for p in doc["peaks"]]
    assert labels and not [lb for lb in labels if "BPFI" in lb], labels
    # on this bearing BPFO - f_s (52.07 Hz with the default slip) lies within the labelling
    # tolerance of BSF (52.02 Hz): a line labelled BSF must be that one, weak
    fq, top = doc["frequencies"], max(p["amplitude_mm_s"] for p in doc["peaks"])
    for p in doc["peaks"]:
        if "BSF" in p["label"]:
            assert abs(p["freq_hz"] - (fq["bpfo"] - fq["fr"])) < 0.25, p
            assert p["amplitude_mm_s"] < 0.05 * top, p
    assert all(p["snr_db"] >= 14.0 for p in doc["peaks"])
    assert doc["diagnosis"]["fault"] == "outer", doc["diagnosis"]["reason"]
    assert doc["diagnosis"]["fs_hz"] == 12000.0
    assert (out / "diagnosis.png").stat().st_size > 10000
    sig = scipy.io.loadmat(rec)
    assert sig["SIM_DE_time"].shape == (12000, 1) and float(sig["SIMRPM"][0, 0]) == 1500.0
    # the record is what analyze reads: the same verdict from the file
    assert main(["analyze", str(rec), "--bearing", "shah2019", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["diagnosis"]["fault"] == "outer"
