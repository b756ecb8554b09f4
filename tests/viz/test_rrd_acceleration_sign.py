"""The housing acceleration in the .rrd is dv_h/dt (issue 19: a sign inverted in the outputs
got through every test)."""
import numpy as np

from _rrd import scalars


def test_housing_acceleration_is_dv_dt_in_the_rrd(rr, tmp_path):
    import viz
    from bearing_cy import Options, Scenario
    from solvers import simulate
    r = simulate(Scenario(options=Options(balls="quasistatic")), duration=0.03, settle=0.01,
                 progress=False)
    path = viz.write_rrd(r, tmp_path / "r.rrd")
    store = rr.chunk.RrdReader(str(path)).stream().collect()
    ta, a = scalars(store, "/housing/a")
    tv, v = scalars(store, "/housing/v")
    assert len(a) == len(v) > 100 and np.array_equal(ta, tv)
    dv = np.gradient(v * 1e-3, tv * 1e-9)              # v is logged in mm/s
    a0, d0 = a - a.mean(), dv - dv.mean()
    corr = float(np.dot(a0, d0) / np.sqrt(np.dot(a0, a0) * np.dot(d0, d0)))
    assert corr > 0.99                          # a wrong sign gives -1
    assert abs(np.std(a) / np.std(dv) - 1) < 0.05
