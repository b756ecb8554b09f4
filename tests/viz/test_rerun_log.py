"""viz.rerun_log: the .rrd written from a Result, read back with Rerun's chunk reader."""
from __future__ import annotations

import gc
import math
import subprocess
import sys
import weakref

import numpy as np
import pytest

from _rrd import barchart, frame, scalars, text_document


def ns(t):
    return np.rint(np.asarray(t, float) * 1e9).astype(np.int64)


# ----------------------------------------------------------------------------- light imports

def test_core_and_viz_import_without_rerun_or_matplotlib():
    code = ("import sys, bearing_cy, bearing_cy.signals.spectra, solvers, viz\n"
            "from solvers import simulate\n"
            "simulate(solver='rk4', duration=0.002, settle=0.0, output_rate=10000.0)\n"
            "viz.__all__\n"
            "bad = [m for m in ('rerun', 'rerun_bindings', 'matplotlib', 'dask', 'distributed')\n"
            "       if m in sys.modules]\n"
            "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


# ----------------------------------------------------------------------------- contents

def test_entity_paths_all_present(store, result):
    import viz
    paths = set(store.schema().entity_paths())
    expected = {"/" + e for e in viz.ENTITIES(result.nb,
                                              families=viz.band_families(result.scenario))}
    assert expected <= paths, sorted(expected - paths)
    for must in ("/ring/races", "/ring/balls", "/ring/defects", "/forces/inner/ball_0",
                 f"/forces/outer/ball_{result.nb - 1}", "/forces/outer/events",
                 "/forces/inner/events", "/events/log", "/spectra/velocity/BPFO",
                 "/housing/x", "/housing/v", "/housing/a", "/shaft/x", "/shaft/v", "/shaft/a",
                 "/spectra/velocity", "/spectra/envelope", "/spectra/peaks"):
        assert must in paths


def test_sample_counts_and_times_equal_the_results(store, result):
    m = len(result.t)
    series = ([f"/forces/{r}/ball_{i}" for r in ("inner", "outer") for i in range(result.nb)]
              + [f"/{b}/{q}" for b in ("housing", "shaft") for q in "xva"])
    for ent in series:
        t, v = scalars(store, ent)
        assert len(v) == m, ent
        np.testing.assert_array_equal(t, ns(result.t), err_msg=ent)
    df = frame(store, "/ring/balls")
    assert len(df) == m
    assert all(len(p) == result.nb for p in df["/ring/balls:Points2D:positions"])


def test_contact_force_series_equal_the_results(store, result):
    for i in range(result.nb):
        _, v = scalars(store, f"/forces/outer/ball_{i}")
        np.testing.assert_array_equal(v, result.f_out[:, i])
        _, v = scalars(store, f"/forces/inner/ball_{i}")
        np.testing.assert_array_equal(v, result.f_in[:, i])
    # housing and shaft signals in um, mm/s, m/s^2
    for ent, x in (("/housing/x", result.x_h * 1e6), ("/housing/v", result.v_h * 1e3),
                   ("/housing/a", result.a_h), ("/shaft/x", result.x_s * 1e6),
                   ("/shaft/v", result.v_s * 1e3), ("/shaft/a", result.a_s)):
        np.testing.assert_allclose(scalars(store, ent)[1], x, rtol=1e-14, atol=0, err_msg=ent)


def test_ball_points_follow_the_cage_and_q(store, result):
    import viz
    from viz.rerun_log import load_colours
    b = result.scenario.bearing
    df = frame(store, "/ring/balls")
    pos = np.array([np.asarray(p.tolist() if hasattr(p, "tolist") else p, float).reshape(-1, 2)
                    for p in df["/ring/balls:Points2D:positions"]])
    r = (0.5 * b.D + result.q * viz.DEFAULT_EXAGGERATION) * 1e3
    th = result.theta
    np.testing.assert_allclose(pos[..., 0], r * np.sin(th), rtol=0, atol=2e-5)  # float32, mm
    np.testing.assert_allclose(pos[..., 1], -r * np.cos(th), rtol=0, atol=2e-5)
    # theta = 0, the load-zone centre (+X), is at the top of the view (screen y points down)
    top = np.cos(th) > 0.9
    assert top.any() and np.all(pos[..., 1][top] < 0)
    cols = np.array([list(c) for c in df["/ring/balls:Points2D:colors"]], dtype=np.uint32)
    scale = 4.0 * __import__("bearing_cy.static", fromlist=["x"]).load_distribution(
        result.scenario)["q_max"]
    np.testing.assert_array_equal(cols.ravel(), load_colours(np.maximum(result.f_in,
                                                                        result.f_out), scale))
    radii = df["/ring/balls:Points2D:radii"].iloc[0]
    np.testing.assert_allclose(list(radii), 0.5 * b.d * 1e3, rtol=1e-6)


def test_every_event_appears_once_at_its_exact_time(store, result):
    ev = result.events
    assert len(ev) > 5
    df = frame(store, "/events/log", index="event")
    assert len(df) == len(ev)
    np.testing.assert_array_equal(df["event"].to_numpy(), np.arange(len(ev)))
    # the output span's events at their exact sim_time; the settling's on the event timeline
    # only (sim_time starts at the first kept sample, where the viewer opens)
    span = ev.t >= result.t[0]
    assert span.any() and (~span).any()
    st = df["sim_time"]
    assert st[~span].isna().all() and st[span].notna().all()
    t = st[span].to_numpy().astype("timedelta64[ns]").astype(np.int64)
    np.testing.assert_array_equal(t, ns(ev.t[span]))
    assert np.all(np.abs(t * 1e-9 - ev.t[span]) <= 0.5e-9)
    texts = [c[0] for c in df["/events/log:TextLog:text"]]
    assert all(texts[j].endswith("(settling)") for j in np.nonzero(~span)[0])
    for j, s in enumerate(texts):
        assert s.startswith(ev.label(j)), (j, s)
        assert f"t = {ev.t[j]:.9f} s" in s
        assert ("outer" if ev.race[j] else "inner") in s and f"ball {ev.ball[j]}" in s
    # the event markers on the force plots: every event of the output span, once (this outer
    # defect's: all on the outer-race plot)
    in_span = ev.t >= result.t[0]
    assert np.all(ev.race == 1)
    dfe = frame(store, "/forces/outer/events", index="event")
    np.testing.assert_array_equal(dfe["event"].to_numpy(), np.nonzero(in_span)[0])
    te = dfe["sim_time"].to_numpy().astype("timedelta64[ns]").astype(np.int64)
    np.testing.assert_array_equal(te, ns(ev.t[in_span]))
    after = ev.f_out_after[in_span]
    np.testing.assert_array_equal(
        [c[0] for c in dfe["/forces/outer/events:Scalars:scalars"]], after)


def test_spectra_and_peak_labels(store, result):
    f, A = barchart(store, "/spectra/velocity")
    f0, A0 = result.spectrum(fs=1000.0)
    np.testing.assert_array_equal(f, f0)
    np.testing.assert_array_equal(A, A0)
    assert f.max() <= 500.0
    fe, Ae = barchart(store, "/spectra/envelope")
    fe0, Ae0 = result.envelope_spectrum()
    keep = fe0 <= 500.0
    np.testing.assert_array_equal(fe, fe0[keep])
    np.testing.assert_array_equal(Ae, Ae0[keep])
    from bearing_cy.signals.spectra import peak_table
    from viz.rerun_log import spectrum_bands
    doc = text_document(store, "/spectra/peaks")
    top = peak_table(f0, A0, spectrum_bands(result, 500.0, 1000.0))[0]
    assert (f"| {top['label']} | {top['freq_hz']:.1f} | {top['amplitude']:.4g} | "
            f"{top['snr_db']:.1f} |") in doc
    tope = peak_table(fe0[keep], Ae0[keep], spectrum_bands(result, 500.0, result.fs))[0]
    assert f"| {tope['label']} | {tope['freq_hz']:.1f} |" in doc
    assert "xBPFO" in doc
    # significant lines only, and the verdict of bearing_cy.signals.diagnosis on the same record
    assert "Significant lines only" in doc
    d = result.diagnose(fs=12000.0)
    assert d.summary().splitlines()[0] in doc


def test_static_races_and_defect_marker(store, result):
    b = result.scenario.bearing
    df = frame(store, "/ring/races", index=None)
    strips = df["/ring/races:LineStrips2D:strips"].iloc[0]
    radii = sorted(float(np.hypot(*np.asarray(list(s[0]), float))) for s in strips)
    np.testing.assert_allclose(radii, [0.5 * (b.D - b.d) * 1e3, 0.5 * (b.D + b.d) * 1e3],
                               rtol=1e-6)
    d = frame(store, "/ring/defects", index=None)["/ring/defects:Points2D:positions"].iloc[0]
    x, y = np.asarray(list(d[0]), float)
    r_o = 0.5 * (b.D + b.d) * 1e3
    a = result.scenario.defects[0].angle
    np.testing.assert_allclose([x, y], [r_o * math.sin(a), -r_o * math.cos(a)], atol=1e-5)


def test_rrd_verify_accepts_the_file(rrd_path):
    import viz
    p = subprocess.run([viz.rerun_executable(), "rrd", "verify", str(rrd_path)],
                       capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stdout + p.stderr


def test_blueprint_is_stored(rr, rrd_path):
    import rerun.blueprint as rrb
    import viz
    assert isinstance(viz.blueprint(), rrb.Blueprint)
    assert len(rr.chunk.RrdReader(rrd_path).blueprints()) == 1


# ----------------------------------------------------------------------------- streaming

def _all_tables(store, nb, families=()):
    """Every entity of a recording as arrow tables, on each index it has."""
    import viz
    out = {}
    for e in viz.ENTITIES(nb, families=families):
        ent = "/" + e
        for index in ("sim_time", None) + (("event",) if e == "events/log" or
                                            e.endswith("/events") else ()):
            out[ent, index] = store.reader(index=index, contents=ent).to_arrow_table()
    return out


@pytest.mark.parametrize("solver", ["rk4", "cvode"])
def test_streaming_during_a_solve_equals_writing_the_result(rr, tmp_path, solver):
    import viz
    from solvers import simulate
    streamed = tmp_path / "streamed.rrd"
    with viz.RerunObserver(streamed) as obs:
        # small chunks: many send_columns calls, and settling events in the first one
        r = simulate(solver=solver, duration=0.05, settle=0.02, output_rate=20000.0,
                     observer=obs, chunk=300)
    written = viz.write_rrd(r, tmp_path / "written.rrd")  # other chunking (4096)
    fam = viz.band_families(r.scenario)
    a = _all_tables(rr.chunk.RrdReader(streamed).stream().collect(), r.nb, fam)
    b = _all_tables(rr.chunk.RrdReader(written).stream().collect(), r.nb, fam)
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].equals(b[k]), k
    for e in {k[0] for k in a}:  # every entity holds data on some index
        assert max(t.num_rows for (ent, _), t in a.items() if ent == e) > 0, e
    assert a["/events/log", "event"].num_rows == len(r.events) > 0
    assert a["/forces/outer/ball_0", "sim_time"].num_rows == len(r.t)


def test_observer_keeps_no_chunk(rr, result, tmp_path):
    """Bounded memory: once sent (and flushed to the file), no chunk stays referenced, by the
    observer or by rerun. (Not measured with tracemalloc: rerun 0.41's writer thread crashes
    the interpreter when tracemalloc is on.)"""
    import viz
    from solvers.result import EventLog
    obs = viz.RerunObserver(tmp_path / "long.rrd", spectra=False)
    obs.start(result.scenario, result.nb)
    sl = slice(0, 1000)
    dt = result.t[1000] - result.t[0]
    refs = []
    for k in range(20):
        parts = [np.array(a, copy=True) for a in (
            result.t[sl] + k * dt, result.y[sl], result.f_in[sl], result.f_out[sl],
            result.acc[sl, 0], result.acc[sl, 1])]
        refs += [weakref.ref(a) for a in parts]
        obs.chunk(*parts, EventLog())
        del parts
    obs.flush()
    gc.collect()
    alive = sum(r() is not None for r in refs)
    big = [k for k, v in vars(obs).items() if isinstance(v, np.ndarray) and v.size > 1000]
    obs.close()
    assert alive == 0, f"{alive} of {len(refs)} chunk arrays still referenced"
    assert not big
    assert len(frame(rr.chunk.RrdReader(tmp_path / "long.rrd").stream().collect(),
                     "/housing/v")) == 20 * 1000


# ----------------------------------------------------------------------------- scenarios

def test_inner_defect_rotates_and_simultaneous_events_stay_apart(rr, tmp_path):
    """Two outer defects half a turn apart (8 balls: balls i and i+4 cross them at the same
    instant) and an inner-race defect, which turns with the shaft."""
    import viz
    from bearing_cy import Defect, Options, Scenario
    from solvers import simulate
    # slip 0: balls i and i + 4 reach the two outer defects at the same instant only on the
    # paper's rigid kinematics
    s = Scenario(defects=(Defect("outer", angle=0.0), Defect("outer", angle=math.pi),
                          Defect("inner", width=0.5e-3, angle=0.3)), options=Options(slip=0.0))
    r = simulate(s, solver="rk4", duration=0.04, settle=0.01, output_rate=20000.0)
    path = viz.write_rrd(r, tmp_path / "three.rrd", ring_every=4)
    st = rr.chunk.RrdReader(path).stream().collect()
    ev = r.events
    assert len(np.unique(ns(ev.t))) < len(ev), "expected simultaneous events"
    df = frame(st, "/events/log", index="event")
    assert len(df) == len(ev)
    span = ev.t >= r.t[0]
    t = df["sim_time"][span].to_numpy().astype("timedelta64[ns]").astype(np.int64)
    np.testing.assert_array_equal(t, ns(ev.t[span]))
    # ring every 4th sample; defects follow it, the inner one at angle + omega_s t
    dfd = frame(st, "/ring/defects")
    assert len(dfd) == len(frame(st, "/ring/balls")) == len(range(0, len(r.t), 4))
    tt = r.t[::4]
    pos = np.array([np.asarray(list(map(list, p)), float)
                    for p in dfd["/ring/defects:Points2D:positions"]])
    b = s.bearing
    r_in, r_out = 0.5 * b.d_inner * 1e3, 0.5 * b.d_outer * 1e3
    a = 0.3 + s.speed * tt
    np.testing.assert_allclose(pos[:, 2, 0], r_in * np.sin(a), atol=2e-5)
    np.testing.assert_allclose(pos[:, 2, 1], -r_in * np.cos(a), atol=2e-5)
    np.testing.assert_allclose(pos[:, 1, 1], r_out, atol=2e-5)  # outer, at theta = pi: bottom
    assert viz.rerun_log.ENTITIES(r.nb)[0] == "ring/races"


def test_exaggeration_zero_puts_balls_on_the_pitch_circle(rr, result, tmp_path):
    import viz
    path = viz.write_rrd(result, tmp_path / "flat.rrd", exaggeration=0, spectra=False)
    df = frame(rr.chunk.RrdReader(path).stream().collect(), "/ring/balls")
    pos = np.array([np.asarray(list(map(list, p)), float)
                    for p in df["/ring/balls:Points2D:positions"]])
    np.testing.assert_allclose(np.hypot(pos[..., 0], pos[..., 1]),
                               0.5 * result.scenario.bearing.D * 1e3, rtol=1e-6)


def test_bad_options_are_refused(tmp_path):
    import viz
    with pytest.raises(ValueError, match="exaggeration"):
        viz.RerunObserver(tmp_path / "x.rrd", exaggeration=-1)
    with pytest.raises(ValueError, match="ring_every"):
        viz.RerunObserver(tmp_path / "x.rrd", ring_every=0)
    with pytest.raises(FileNotFoundError):
        viz.view(tmp_path / "missing.rrd", block=False)


def test_timeline_starts_at_the_first_kept_sample_with_the_balls(store, result):
    """Nothing is on sim_time before the first output sample (the settling's events are on the
    event timeline only), and the ring's balls are there at that first instant: the viewer
    opens on a drawn ring, not an empty one at the first settling event."""
    import viz
    first = None
    for e in viz.ENTITIES(result.nb, families=viz.band_families(result.scenario)):
        df = store.reader(index="sim_time", contents="/" + e).to_pandas()
        if len(df) and df["sim_time"].notna().any():
            t0 = df["sim_time"].dropna().to_numpy().astype("timedelta64[ns]").astype(np.int64)
            first = t0.min() if first is None else min(first, t0.min())
    assert first == ns(result.t[:1])[0]
    assert (result.events.t < result.t[0]).any()          # there were settling events
    balls = frame(store, "/ring/balls")
    t_b = balls["sim_time"].to_numpy().astype("timedelta64[ns]").astype(np.int64)
    pos = balls["/ring/balls:Points2D:positions"].iloc[int(np.argmin(t_b))]
    assert t_b.min() == first and len(pos) == result.nb


def test_series_aggregate_min_max_and_the_load_key(store, result):
    import viz
    for ent in ("/housing/v", "/forces/outer/ball_0", "/forces/inner/ball_3"):
        tb = store.reader(index=None, contents=ent).to_arrow_table()
        col = [c for c in tb.column_names if c.endswith("aggregation_policy")]
        assert col, (ent, tb.column_names)
        # the component's enum: 'MinMax' is the 5th of Off, Average, Max, Min, MinMax (1-based)
        v = tb.column(col[0]).to_pylist()[0][0]
        assert v in (5, "MinMax"), v
    key = store.reader(index=None, contents="/ring/load_key").to_arrow_table()
    labels = key.column("/ring/load_key:Points2D:labels").to_pylist()[0]
    assert labels[0] == "0 N" and len(labels) == 5
    from bearing_cy.static import load_distribution
    assert labels[-1] == f"{4.0 * load_distribution(result.scenario)['q_max']:.0f} N"
