"""The sweep engine (studies.sweep): a resumable table, local cores or Dask, Result and dataset
export; the case vocabulary (studies.cases) and a run's numbers (studies.metrics)."""
import json
import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from bearing_cy import G, Scenario
from bearing_cy.signals.spectra import amplitude_spectrum
from solvers import simulate
from solvers.events import EventLog
from solvers.result import Result
from studies.cases import build_case, case_id
from studies.dataset import DatasetSpec
from studies.metrics import amplitude_at, case_metrics, signal_stats
from studies.sweep import ResultsTable, expand, run_sweep


# ============================================================================ the sweep engine
FAST = {"duration": 0.1, "settle": 0.05}
GRID4 = expand(FAST, {"load_kg": [12, 32], "race": ["outer", "inner"]})
TIMING = ("wall_s", "case_wall_s")


def _numeric_equal(rows_a, rows_b):
    """All columns agree: numbers to 1e-12 relative (except wall times), the rest exactly."""
    assert [r["case_id"] for r in rows_a] == [r["case_id"] for r in rows_b]
    n = 0
    for a, b in zip(rows_a, rows_b):
        for k in set(a) | set(b):
            if k in TIMING or k == "worker":
                continue
            va, vb = a.get(k), b.get(k)
            if isinstance(va, float) and isinstance(vb, float):
                assert (math.isnan(va) and math.isnan(vb)) or va == pytest.approx(vb, rel=1e-12,
                                                                                  abs=0), k
                n += 1
            else:
                assert va == vb, k
    return n


# ----------------------------------------------------------------------------- metric definitions
def test_signal_stats_against_closed_forms():
    a, n_per = 3.0, 40
    x = 0.7 + a * np.sin(2 * np.pi * np.arange(50 * n_per) / n_per)   # samples hit the peaks
    s = signal_stats(x)
    assert s["rms"] == pytest.approx(a / math.sqrt(2), rel=1e-12)
    assert s["peak"] == pytest.approx(a, rel=1e-12)
    assert s["kurtosis"] == pytest.approx(1.5, rel=1e-12)
    assert s["crest"] == pytest.approx(math.sqrt(2), rel=1e-12)
    sq = signal_stats(np.tile([2.0, -2.0], 100))                      # square wave: 1 and 1
    assert (sq["kurtosis"], sq["crest"], sq["rms"]) == pytest.approx((1.0, 1.0, 2.0))
    g = signal_stats(np.random.default_rng(1).normal(size=400_000))  # Gaussian: 3, SE ~0.008
    assert g["kurtosis"] == pytest.approx(3.0, abs=0.04)


def test_amplitude_at_reads_a_sine_of_known_amplitude():
    fs, n = 1000.0, 2000
    t = np.arange(n) / fs
    f, A = amplitude_spectrum(2.5 * np.sin(2 * np.pi * 50 * t) + 0.4 * np.cos(2 * np.pi * 120 * t),
                              fs)
    assert amplitude_at(f, A, 50.3) == pytest.approx(2.5, rel=1e-12)     # within one bin
    assert amplitude_at(f, A, 120.0) == pytest.approx(0.4, rel=1e-12)
    assert amplitude_at(f, A, 80.0) < 1e-12
    assert math.isnan(amplitude_at(f, A, 700.0))                          # above Nyquist


def test_case_metrics_of_a_synthetic_housing_signal():
    # a Result whose housing moves as a 2 mm/s sine at the shaft frequency (25 Hz)
    s = Scenario()
    fr, nb, fs = s.frequencies()["fr"], s.bearing.n_balls, 20000.0
    t = 0.2 + np.arange(1, 20001) / fs
    w = 2 * np.pi * fr
    y = np.zeros((t.size, 2 * nb + 4))
    y[:, 3 + nb] = 2e-3 * np.sin(w * t)
    acc = np.zeros((t.size, 2))
    acc[:, 1] = 2e-3 * w * np.cos(w * t)
    r = Result(t=t, y=y, f_in=np.zeros((t.size, nb)), f_out=np.zeros((t.size, nb)), acc=acc,
               events=EventLog(), stats={}, status=0, message="", solver="none", scenario=s)
    m = case_metrics(r)
    assert m["shaft_hz"] == fr and m["fault"] == "BPFO"
    assert m["amp_shaft_mm_s"] == pytest.approx(2.0, rel=1e-3)           # through the 1 kHz filter
    assert m["amp_1x_mm_s"] < 1e-3 * 2.0                                  # nothing at BPFO
    assert m["velocity_rms_mm_s"] == pytest.approx(2.0 / math.sqrt(2), rel=2e-3)
    assert m["accel_kurtosis"] == pytest.approx(1.5, rel=1e-6)
    assert m["accel_crest"] == pytest.approx(math.sqrt(2), rel=1e-5)


def test_a_wider_spall_gives_more_vibration_and_the_rows_equal_single_runs(tmp_path):
    cases = expand(FAST, {"width_mm": [0.5, 1.0]})
    rep = run_sweep(cases, tmp_path / "t.parquet", workers=2, progress=False)
    s, run = build_case(cases[1])
    ref = case_metrics(simulate(s, **run))
    assert rep.rows[1]["amp_1x_mm_s"] == ref["amp_1x_mm_s"]
    # a wider spall is a deeper drop (psi 6 -> 24 um): more vibration at the same load
    assert rep.rows[1]["velocity_rms_mm_s"] > rep.rows[0]["velocity_rms_mm_s"]


def test_solver_options_of_every_solver_are_case_parameters():
    # the four CVODE Newton knobs simulate accepts are sweep parameters too (one options table)
    for k, v in (("lsetup_frequency", 10), ("jac_eval_frequency", 5), ("dgmax_lsetup", 0.2),
                 ("fused_ops", True), ("dt", 1e-6), ("max_order", 3)):
        s, run = build_case({k: v})
        assert run[k] == v


def test_case_ids_are_canonical():
    a = case_id(*build_case({"load_kg": 22, "rpm": 1500, **FAST}))
    b = case_id(*build_case({"load": 22 * G, "speed": 2 * math.pi * 25, **FAST}))
    assert a == b                                   # the same case, spelled two ways
    assert a != case_id(*build_case({"load_kg": 22, "duration": 0.2, "settle": 0.05}))
    assert a != case_id(*build_case({"load_kg": 22, **FAST}), {"fs": 2000.0})
    with pytest.raises(TypeError, match="'lod_kg' is not known; did you mean 'load_kg'"):
        build_case({"lod_kg": 3})
    with pytest.raises(ValueError, match="given twice"):
        build_case({"load_kg": 3, "load": 30.0})


# ----------------------------------------------------------------------------- execution
def test_sweep_same_rows_on_local_cores_and_on_a_dask_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    local = run_sweep(GRID4, tmp_path / "local.parquet", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        dask = run_sweep(GRID4, tmp_path / "dask.parquet", scheduler=client, progress=False)
        # the CLI with a scheduler address (its own Client): the same cases, the same rows
        from studies.cli import main
        assert main(["sweep", "--vary", "race=outer,inner", "--loads-kg", "12", "32",
                     "--duration", "0.1", "--settle", "0.05", "--out", str(tmp_path / "cli"),
                     "--scheduler", cluster.scheduler_address, "--no-progress"]) == 0
    cli = ResultsTable(tmp_path / "cli" / "sweep.parquet").load()
    _numeric_equal(local.rows, [cli[r["case_id"]] for r in local.rows])
    assert all(r["ok"] for r in local.rows + dask.rows)
    assert len({r["worker"] for r in dask.rows}) >= 1
    assert all(not r["worker"].endswith(f":{os.getpid()}") for r in dask.rows)
    assert _numeric_equal(local.rows, dask.rows) >= 25 * 4      # float columns compared
    # and the same numbers as a single run here
    s, run = build_case(GRID4[3])
    ref = case_metrics(simulate(s, **run))
    assert local.rows[3]["amp_1x_mm_s"] == ref["amp_1x_mm_s"] and ref["fault"] == "BPFI"
    # a wider spread of numbers from the files as written
    import pyarrow.parquet as pq
    _numeric_equal(pq.read_table(tmp_path / "local.parquet").to_pylist(),
                   pq.read_table(tmp_path / "dask.parquet").to_pylist())


def test_resume_recomputes_only_the_missing_cases(tmp_path):
    out = tmp_path / "t.parquet"
    seen = []

    def stop_after_two(row):
        seen.append(row["case_id"])
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(GRID4, out, workers=1, progress=False, on_row=stop_after_two)
    old = ResultsTable(out).load()
    assert sorted(old) == sorted(seen)
    rep = run_sweep(GRID4, out, workers=2, progress=False)
    assert sorted(rep.computed) == sorted(set(r["case_id"] for r in rep.rows) - set(seen))
    assert sorted(rep.skipped) == sorted(seen)
    for r in rep.rows:                               # the old rows are untouched
        if r["case_id"] in old:
            assert r["case_wall_s"] == old[r["case_id"]]["case_wall_s"]
    assert len(ResultsTable(out).load()) == 4
    assert run_sweep(GRID4, out, workers=1, progress=False).computed == []


def test_max_cases_then_resume(tmp_path):
    out = tmp_path / "t.parquet"
    first = run_sweep(GRID4, out, workers=1, progress=False, max_cases=1)
    second = run_sweep(GRID4, out, workers=1, progress=False)
    assert len(first.computed) == 1 and len(second.computed) == 3
    assert set(first.computed).isdisjoint(second.computed)


def test_a_killed_sweep_keeps_its_finished_rows(tmp_path):
    out = tmp_path / "sw"
    table = out / "sweep.parquet"
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    cmd = [sys.executable, "-m", "studies.cli", "sweep", "--loads-kg", "0", "12", "22", "32",
           "--contacts", "dry", "--duration", "0.3", "--settle", "0.05", "--workers", "1",
           "--out", str(out), "--no-progress"]
    p = subprocess.Popen(cmd, cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    journal = str(table) + ".journal.jsonl"
    t_end = time.monotonic() + 120
    while time.monotonic() < t_end and p.poll() is None:
        if os.path.exists(journal) and open(journal).read().count("\n") >= 1:
            break
        time.sleep(0.002)
    p.kill()
    p.wait()
    saved = ResultsTable(table).load()
    assert 1 <= len(saved) < 4, "the sweep was not killed part way"
    rc = subprocess.run(cmd, cwd=root, capture_output=True, text=True, timeout=300)
    assert rc.returncode == 0, rc.stderr
    assert f"{4 - len(saved)} computed, {len(saved)} already in the table" in rc.stdout
    rows = ResultsTable(table).load()
    assert len(rows) == 4 and not os.path.exists(journal)
    for cid, r in saved.items():
        assert rows[cid]["case_wall_s"] == r["case_wall_s"]


def test_a_killed_worker_loses_only_its_cases(tmp_path):
    import signal
    cases = expand({"duration": 0.2, "settle": 0.05}, {"load_kg": [0, 12, 22, 32, 42, 52]})
    out = tmp_path / "t.parquet"
    killed = []

    def kill_a_worker(row):
        if not killed:
            killed.append(int(row["worker"].split(":")[1]))
            os.kill(killed[0], signal.SIGKILL)

    first = run_sweep(cases, out, workers=2, progress=False, on_row=kill_a_worker)
    ids = [r["case_id"] for r in first.rows] + first.lost
    assert len(set(ids)) == 6 and len(first.computed) == len(first.rows)
    assert all(r["ok"] for r in first.rows)          # a dead worker is not the case's fault
    second = run_sweep(cases, out, workers=2, progress=False)
    assert sorted(second.computed) == sorted(first.lost)
    assert sorted(second.skipped) == sorted(first.computed)


def test_failing_cases_are_recorded_and_the_others_finish(tmp_path):
    out = tmp_path / "t.parquet"
    cases = [GRID4[0], {**GRID4[0], "max_num_steps": 10}, {**GRID4[1], "width_mm": 20.0},
             GRID4[1]]
    rep = run_sweep(cases, out, workers=2, progress=False)
    ok, too_much, bad, ok2 = rep.rows
    assert ok["ok"] and ok2["ok"] and ok["status"] == 0 and ok["amp_1x_mm_s"] > 0
    assert not too_much["ok"] and too_much["error_type"] == "SolverError"
    assert too_much["status"] == -1 and "TOO_MUCH_WORK" in too_much["message"]
    assert too_much["steps"] == 10 and math.isnan(too_much["amp_1x_mm_s"])
    assert not bad["ok"] and bad["error_type"] == "ValueError" and bad["status"] is None
    assert "defect.width" in bad["message"] and "0.01036" in bad["message"]
    assert sorted(rep.failed) == sorted([too_much["case_id"], bad["case_id"]])
    assert run_sweep(cases, out, workers=1, progress=False).computed == []
    again = run_sweep(cases, out, workers=1, progress=False, retry_failed=True)
    assert sorted(again.computed) == sorted(rep.failed)


def test_results_kept_per_case(tmp_path):
    rep = run_sweep(GRID4[:2], tmp_path / "t.parquet", workers=1, progress=False,
                    results_dir=tmp_path / "res")
    for r in rep.rows:
        res = Result.load(tmp_path / "res" / f"{r['case_id']}.npz")
        assert res.scenario.to_json() == r["scenario_json"]
        assert case_metrics(res)["amp_1x_mm_s"] == r["amp_1x_mm_s"]


# ----------------------------------------------------------------------------- dataset export
def _log_intervals(ev):
    """[entry, exit] of every passage, paired here from the raw log (ball, defect)."""
    out, open_ = [], {}
    for i in range(len(ev)):
        key = (ev.ball[i], ev.defect[i])
        if ev.kind[i] == 1:
            open_[key] = ev.t[i]
        elif ev.kind[i] == -1:              # kind 0: the strike at the centre, inside
            out.append((open_.pop(key, -np.inf), ev.t[i]))
    return out + [(t, np.inf) for t in open_.values()]


@pytest.mark.parametrize("rate", [20000.0, 12000.0])
def test_dataset_windows_and_labels_agree_with_the_event_log(tmp_path, rate):
    spec = DatasetSpec(str(tmp_path / "ds"), rate=rate, window=256, hop=192,
                       channels=("acceleration", "velocity"))
    rep = run_sweep(GRID4[2:], tmp_path / "t.parquet", workers=1, progress=False,
                    results_dir=tmp_path / "res", dataset=spec)
    import pyarrow.parquet as pq
    index = pq.read_table(tmp_path / "ds" / "index.parquet").to_pylist()
    assert [r["case_id"] for r in index] == [r["case_id"] for r in rep.rows]
    for row in rep.rows:
        res = Result.load(tmp_path / "res" / f"{row['case_id']}.npz")
        z = np.load(tmp_path / "ds" / f"{row['case_id']}.npz")
        n_win = z["x"].shape[0]
        assert z["x"].shape == (n_win, 2, 256) and n_win == (int(0.1 * rate) - 256) // 192 + 1
        t = z["t0"][:, None] + np.arange(256)[None, :] / rate
        # the signals: raw at the output rate, else the decimated sensor signal
        acc = res.a_h if rate == res.fs else res.sensor("acceleration", rate)[1]
        k = (t - res.t[0]) * rate
        assert np.allclose(k, np.round(k), atol=1e-6)
        assert np.array_equal(z["x"][:, 0, :], acc[np.round(k).astype(int)].astype(np.float32))
        # labels: in a passage of the log iff [entry, exit] holds the sample time
        ivals = _log_intervals(res.events)
        want = np.zeros(t.shape, bool)
        for a, b in ivals:
            want |= (t >= a) & (t <= b)
        assert np.array_equal(z["in_defect"].astype(bool), want)
        assert 0 < want.mean() < 0.2
        # ... and the balls are where the kinematics put them: inside the defect's window
        s = res.scenario
        d, nb = s.defects[0], s.bearing.n_balls
        ball = z["ball"]
        inside = ball >= 0
        th = s.kinematics().ball_angles(t[inside])            # with slip (MODEL.md D13)
        phi = th[np.arange(len(th)), ball[inside]] - d.angle
        if d.race == "inner":
            phi = phi - s.speed * t[inside]
        phi = (phi + np.pi) % (2 * np.pi) - np.pi
        assert np.all(np.abs(phi) <= d.half_angle(s.bearing) * (1 + 1e-6))
        # last passage: the latest entry at or before each sample
        entries = z["passage_entry"]
        lp = z["last_passage"]
        assert np.all(entries[lp[lp >= 0]] <= t[lp >= 0])
        # the strike (ball path) lies half-way through its passage in angle, where the log puts
        # it: half-way in time too within the slip's speed change over a passage (< 1e-7 s)
        st, ex = z["passage_strike"], z["passage_exit"]
        full = np.isfinite(entries) & np.isfinite(ex)
        assert full.any() and np.all(np.isfinite(st[full]))
        np.testing.assert_allclose(st[full], 0.5 * (entries[full] + ex[full]), rtol=0, atol=1e-7)
        np.testing.assert_allclose(np.sort(st[np.isfinite(st)]),
                                   np.sort(res.events.t[res.events.kind == 0]), atol=0)
        assert json.loads(str(z["params_json"]))["race"] == d.race


def test_core_imports_do_not_load_dask():
    code = ("import sys, bearing_cy, solvers, studies.sweep, studies.jobs, studies.cli\n"
            "bad = [m for m in ('dask', 'distributed') if m in sys.modules]\n"
            "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
