"""The film's zero (MODEL.md §6, issue 19): with the film taking clearance (the central film
h_c at P + q_reg) the regulariser q_reg no longer sets the answer: the lubricated fault lines
move < 2 % for q_reg from 0.1 to 1 N (the first film element, measuring its compression from
zero thickness, moved them +-30 %: 0.0411 / 0.0315 / 0.0280 mm/s at 0.1 / 0.5 / 1 N)."""
import numpy as np
import pytest

from bearing_cy import Defect, Lubricant, Scenario


def _lines(r, f0, n=3):
    f, A = r.spectrum(fs=1000.0)
    df = f[1] - f[0]
    return np.array([A[np.abs(f - h * f0) <= 1.01 * df].max() for h in range(1, n + 1)])


@pytest.mark.parametrize("race", ["outer", "inner"])
def test_lubricated_lines_move_less_than_2_pct_over_q_reg(race):
    from solvers import simulate
    from solvers.options import default_atol
    out = []
    for q in (0.1, 1.0):
        s = Scenario(lubricated=True, defects=(Defect(race, 0.5e-3),),
                     lubricant=Lubricant(q_reg=q))
        k = s.kernel()
        f0 = s.frequencies()["bpfo" if race == "outer" else "bpfi"]
        # converged runs (the default tolerances are proven at the default q_reg: at 0.1 N the
        # unloaded films relax in 0.3 us and the small 1xBPFO line is 2 % off there)
        r = simulate(s, duration=0.5, settle=0.1, progress=False, rtol=1e-6,
                     atol=default_atol(k.nb, k.nz) * 1e-2)
        out.append(_lines(r, f0))
    a, b = out
    assert np.all(a > 1e-3)
    np.testing.assert_allclose(b, a, rtol=0.02)
