"""Result.to_pandas / to_xarray, EventLog.to_pandas, and the settling events marked
consistently with Result.t."""
import math
import sys

import numpy as np
import pytest

from bearing_cy.scenario import Scenario
from solvers import Result, simulate

SETTLE = 0.03


@pytest.fixture(scope="module")
def run():
    return simulate(Scenario(), duration=0.04, settle=SETTLE, output_rate=20000.0,
                    progress=False)


def test_to_pandas_is_time_indexed_with_units(run):
    df = run.to_pandas()
    nb = run.nb
    assert df.index.name == "t" and len(df) == len(run.t)
    np.testing.assert_array_equal(df.index.to_numpy(), run.t)
    assert df.shape[1] == 6 + 4 * nb
    u = df.attrs["units"]
    assert (u["t"], u["x_h"], u["v_h"], u["a_h"], u["q_0"], u["f_out_7"]) == \
        ("s", "m", "m/s", "m/s^2", "m", "N")
    # the columns are what they say, checked by physics, not by name: the displacement is the
    # time integral of the velocity (trapezoids; impacts make the 20 kHz samples rough, so 3 %
    # of the swing)
    from scipy.integrate import cumulative_trapezoid
    t = df.index.to_numpy()
    for x, v in (("x_h", "v_h"), ("x_s", "v_s")):
        X = df[x].to_numpy()
        integral = X[0] + cumulative_trapezoid(df[v].to_numpy(), t, initial=0.0)
        assert np.max(np.abs(integral - X)) < 0.03 * np.ptp(X), (x, v)
    np.testing.assert_array_equal(df["a_h"].to_numpy(), run.acc[:, 1])
    np.testing.assert_array_equal(df["qdot_4"].to_numpy(), run.y[:, 2 + nb + 2 + 4])
    np.testing.assert_array_equal(df["f_in_2"].to_numpy(), run.f_in[:, 2])
    assert df.attrs["solver"] == "cvode" and df.attrs["settle_s"] == SETTLE
    assert Scenario.from_json(df.attrs["scenario_json"]) == run.scenario


def test_to_pandas_columns_and_a_wrong_name(run):
    df = run.to_pandas(["v_h", "a_h"])
    assert list(df.columns) == ["v_h", "a_h"] and set(df.attrs["units"]) == {"t", "v_h", "a_h"}
    with pytest.raises(KeyError, match="v_x.*the columns are x_s, x_h"):
        run.to_pandas(["v_x"])


def test_to_xarray_coordinates_and_units(run):
    xr = pytest.importorskip("xarray")
    ds = run.to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert ds.sizes == {"t": len(run.t), "ball": run.nb}
    assert ds["t"].attrs["units"] == "s"
    assert ds["f_out"].dims == ("t", "ball") and ds["f_out"].attrs["units"] == "N"
    assert ds["v_h"].dims == ("t",) and ds["v_h"].attrs["units"] == "m/s"
    np.testing.assert_array_equal(ds["q"].sel(ball=5).to_numpy(), run.q[:, 5])
    np.testing.assert_array_equal(ds["a_h"].to_numpy(), run.a_h)
    # the same series as to_pandas, under the same names
    df = run.to_pandas()
    np.testing.assert_array_equal(ds["f_in"].sel(ball=1).to_numpy(), df["f_in_1"].to_numpy())


def test_to_xarray_without_xarray_says_it_is_an_extra(run, monkeypatch):
    monkeypatch.setitem(sys.modules, "xarray", None)      # import xarray -> ImportError
    with pytest.raises(ImportError, match=r"optional extra.*bearing_cy\[xarray\]"):
        run.to_xarray()
    assert run.to_pandas().shape[0] == len(run.t)      # pandas needs no xarray


def _kinematic_crossings(s, t_end):
    """Entry and exit times of every ball at the outer-race defect, from the cage speed alone
    (independent of the solver): ball i is at theta_i(t) = 2 pi i / N_b + omega_c t; the window
    is the defect angle +- b / (D + d); on the ball path (the default profile) the pass of the
    defect centre is an event too (kind 0, the strike on the trailing edge)."""
    b = s.bearing
    d0 = s.defects[0]
    half = d0.width / (b.D + b.d)
    wc = b.cage_speed(s.speed)
    out = []
    for i in range(b.n_balls):
        phase = 2 * math.pi * i / b.n_balls + s.theta0
        edges = ((d0.angle - half, +1), (d0.angle + half, -1))
        if s.options.defect_profile == "path":
            edges += ((d0.angle, 0),)
        for edge, kind in edges:
            k = math.floor((phase - edge) / (2 * math.pi)) + 1     # first t > 0
            while True:
                t = (edge + 2 * math.pi * k - phase) / wc
                if t > t_end:
                    break
                if t > 0:
                    out.append((t, i, kind))
                k += 1
    return sorted(out)


def test_settling_events_are_kept_and_marked_against_t(run):
    ev = run.events
    if run.scenario.options.slip > 0:
        # with slip: the independent root solve on the ball angles (bearing_cy.kinematics)
        from bearing_cy.kinematics import crossings
        c = crossings(run.scenario, 0.0, float(run.t[-1]))
        ref = list(zip(c["t"], c["ball"], c["kind"]))
    else:
        ref = _kinematic_crossings(run.scenario, float(run.t[-1]))
    assert len(ev) == len(ref) and len(ev) > 6
    np.testing.assert_allclose(ev.t, [r[0] for r in ref], atol=1e-9, rtol=0)
    np.testing.assert_array_equal(ev.ball, [r[1] for r in ref])
    np.testing.assert_array_equal(ev.kind, [r[2] for r in ref])
    # settling: exactly the events before the settling time, i.e. before every sample of t
    assert ev.settle == SETTLE
    n_settle = sum(r[0] < SETTLE for r in ref)
    assert 0 < n_settle < len(ref)
    np.testing.assert_array_equal(ev.settling, [r[0] < SETTLE for r in ref])
    assert np.all(ev.t[ev.settling] < run.t[0])
    assert np.all((ev.t[~ev.settling] > SETTLE) & (ev.t[~ev.settling] <= run.t[-1]))
    assert run.stats["events"] == len(ref)              # the counter counts them all
    assert f"{n_settle} during settling" in repr(ev)
    df = ev.to_pandas()
    assert df.index.name == "event" and list(df.index) == list(range(len(ev)))
    np.testing.assert_array_equal(df["settling"].to_numpy(), ev.settling)
    np.testing.assert_array_equal(df["t"].to_numpy(), ev.t)
    assert df.attrs["units"]["t"] == "s" and df.attrs["units"]["f_out_after"] == "N"
    assert df.attrs["settle"] == SETTLE


def test_the_mark_survives_save_and_load_and_selection(run, tmp_path):
    back = Result.load(run.save(tmp_path / "r.npz") or tmp_path / "r.npz")
    assert back.events.settle == SETTLE
    np.testing.assert_array_equal(back.events.settling, run.events.settling)
    sub = run.events.select(slice(2, None))
    np.testing.assert_array_equal(sub.settling, run.events.settling[2:])


def test_a_run_without_settling_has_no_settling_events():
    r = simulate(Scenario(), duration=0.02, settle=0.0, progress=False)
    assert len(r.events) > 0 and r.events.settle == 0.0 and not r.events.settling.any()
