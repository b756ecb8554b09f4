"""Property-based tests over the scenario space (hypothesis): bearing presets, speeds, loads,
defect sizes and positions, lubrication, modelling and solver options.

Every draw either returns finite results that satisfy the invariants, or raises one of the
documented errors (ValueError or TypeError for inputs, solvers.SolverError for a failed
integration). Never another exception, a hang (the profile's deadline) or a NaN.

Profiles (tests/conftest.py): ``ci`` (default: 24 examples, deterministic, 30 s deadline each),
``long`` (400 examples): ``HYPOTHESIS_PROFILE=long python -m pytest tests/test_properties.py``.
"""
import math

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import event, given, settings, strategies as st  # noqa: E402

from bearing_cy import Defect, Lubricant, Options, Scenario, preset, preset_names  # noqa: E402
from bearing_cy.scenario import DRY_LAWS  # noqa: E402
from bearing_cy.static import equilibrium  # noqa: E402
from solvers import SolverError, simulate  # noqa: E402

DOCUMENTED = (ValueError, TypeError, SolverError)
N_CASES = settings().max_examples


def _scaled(frac):
    return max(3, int(round(settings().max_examples * frac)))


@st.composite
def raw_cases(draw):
    """Raw inputs, some out of range on purpose (a load < 0, a defect wider than the ball, a
    low output rate at high speed): those must raise a documented error."""
    name = draw(st.sampled_from(preset_names()))
    rpm = draw(st.floats(60.0, 12000.0))
    pick = draw(st.integers(0, 9))          # 1 in 10: no load; 1 in 10: a negative one
    load = 0.0 if pick == 0 else draw(st.floats(-50.0, -1e-3)) if pick == 1 else \
        draw(st.floats(0.0, 3000.0))
    lubricated = draw(st.booleans())
    defects = draw(st.lists(st.tuples(st.sampled_from(["inner", "outer"]),
                                      st.floats(0.01, 1.05),        # width / d
                                      st.floats(1e-6, 1e-3),        # depth, m
                                      st.floats(-math.pi, math.pi)),  # angle, rad
                            max_size=2))
    opts = dict(housing=draw(st.sampled_from(["hanging", "hanging", "grounded"])),
                weights=draw(st.booleans()), dry_damping=draw(st.sampled_from(DRY_LAWS)),
                film_coupling=draw(st.sampled_from(["series", "paper"])),
                ehl=draw(st.sampled_from(["instantaneous", "frozen"])),
                centrifugal=draw(st.booleans()))
    eta0 = draw(st.sampled_from([0.01, 0.1, 1.0]))
    solver = draw(st.sampled_from(["cvode", "cvode", "cvode", "rk4"]))
    if solver == "cvode":
        sopts = dict(rtol=draw(st.sampled_from([1e-3, 1e-4, 1e-6])),
                     method=draw(st.sampled_from(["bdf", "adams"])),
                     linear_solver=draw(st.sampled_from(["arrowhead", "dense"])),
                     jacobian=draw(st.sampled_from(["analytic", "analytic", "dq"])))
    else:
        sopts = {} if lubricated else dict(dt=draw(st.sampled_from([1e-6, 5e-7])))
    run = dict(duration=draw(st.floats(0.004, 0.02)), settle=draw(st.floats(0.0, 0.01)),
               output_rate=draw(st.sampled_from([1e3, 5e3, 2e4, 2e4])))
    return name, rpm, load, lubricated, defects, opts, eta0, solver, sopts, run


def _build(name, rpm, load, lubricated, defects, opts, eta0):
    b = preset(name)
    return Scenario(bearing=name, speed=rpm * math.pi / 30, load=load, lubricated=lubricated,
                    lubricant=Lubricant(eta0=eta0), options=Options(**opts),
                    defects=tuple(Defect(r, w * b.d, h, a) for r, w, h, a in defects))


def _check_static_equilibrium(s):
    """The initial state balances: every acceleration of the model is zero (force residual
    < 1e-6 of the load scale), and on a hanging housing the outer contact forces carry the
    radial load (sum Q_out cos theta = F_r).

    A ball on the defect's path at the instant checked moves with the path (psi' != 0 in its
    contacts' damping), so no state is at rest then: the balance is checked at the first
    instant (from t = 0 on) when no ball is on a moving path, and not at all when a wide
    defect never leaves every ball at rest."""
    k = s.kernel().copy()
    t = None
    for tt in np.linspace(0.0, 0.05, 201):
        k.set_modes_from_geometry(tt)
        if not any(np.any(r != 0.0) for r in k.psi(tt)[2:]):
            t = float(tt)
            break
    if t is None:
        event("a ball on a moving defect path at every instant checked")
        return
    y0 = equilibrium(s, t, k)
    assert np.all(np.isfinite(y0))
    n, nb = k.n, k.nb
    a = k.rhs(t, y0)[n // 2:]
    p = s.kernel_params()
    scale = s.radial_load + p.g_shaft + 1.0
    assert abs(p.Ms * a[0]) < 1e-6 * scale and abs(p.Mh * a[1]) < 1e-6 * scale
    assert np.all(np.abs(p.Mb * a[2:]) < 1e-6 * scale)
    fi, fo = k.forces(t, y0)
    assert np.all(fi >= 0) and np.all(fo >= 0)
    if s.options.housing == "hanging":
        th = k.ball_angles(t)[0]                  # with slip (MODEL.md D13)
        assert abs(np.sum(fo * np.cos(th)) - s.radial_load) < 1e-6 * scale


def _check_result(r, s, run):
    m = round(run["duration"] * run["output_rate"])
    assert r.success and r.t.shape == (m,)
    for arr in (r.t, r.y, r.f_in, r.f_out, r.acc, r.events.t, r.events.f_in_before,
                r.events.f_out_after):
        assert np.all(np.isfinite(arr))
    assert np.all(r.f_in >= 0) and np.all(r.f_out >= 0)         # contacts only push
    # the grid has round(duration * rate) samples: it may end half a sample after duration
    assert np.all(np.diff(r.t) > 0)
    assert r.t[-1] <= run["settle"] + run["duration"] + 0.5 / run["output_rate"] + 1e-9
    ev = r.events
    assert np.all(np.diff(ev.t) >= 0) and np.all(np.isin(ev.kind, (-1, 0, 1)))
    assert np.all((ev.ball >= 0) & (ev.ball < s.bearing.n_balls))
    assert np.all(ev.f_out_after >= 0) and np.all(ev.f_in_before >= 0)


@given(raw_cases())
def test_every_draw_is_finite_and_consistent_or_a_documented_error(case):
    *scen, solver, sopts, run = case
    try:
        s = _build(*scen)
        s.kernel_params()        # derived parameters: refused when outside the model's range
    except DOCUMENTED[:2] as e:
        event(f"input refused: {type(e).__name__}")
        return
    _check_static_equilibrium(s)
    try:
        r = simulate(s, solver, progress=False, **run, **sopts)
    except (ValueError, TypeError) as e:
        assert str(e)                       # a message naming the field
        event(f"run refused: {type(e).__name__}")
        return
    except SolverError as e:
        assert e.flag and e.t is not None and np.all(np.isfinite(e.result.y))
        event(f"SolverError {e.flag}")
        return
    _check_result(r, s, run)
    event(f"finite result ({solver})")


@settings(max_examples=_scaled(0.25))
@given(name=st.sampled_from(preset_names()), race=st.sampled_from(["inner", "outer"]),
       rpm=st.floats(600.0, 3000.0), load=st.floats(50.0, 1000.0),
       width=st.floats(0.2, 0.8), angle=st.floats(-0.5, 0.5), lubricated=st.booleans())
def test_defect_puts_a_line_at_its_kinematic_frequency(name, race, rpm, load, width, angle,
                                                        lubricated):
    """The envelope spectrum of the housing acceleration has a line at BPFO (outer defect) or
    BPFI (inner) at least 3x the same bearing's without the defect (measured on 65 draws while
    writing this test: >= 200x; the long profile's worst corner, a lubricated inner defect at
    600 rpm and 50 N: 7.9x).

    Not used, because not robust: "the largest line in [0.5, 1.5] x BPFO is at BPFO" failed on
    2 of 99 draws of the long profile (light load, high speed: shah2019, 2860 rpm, 50 N, largest
    line 186.7 Hz against BPFO 147.3 Hz), and for inner defects the load-zone modulation often
    puts BPFI - 2 f_r or a shaft harmonic above BPFI itself."""
    b = preset(name)
    s = Scenario(bearing=name, speed=rpm * math.pi / 30, load=load, lubricated=lubricated,
                 defects=(Defect(race, width * b.d, 1e-4, angle),))
    f = s.frequencies()
    fd = f["bpfo" if race == "outer" else "bpfi"]
    run = dict(duration=max(0.3, 10.0 / f["fr"]), settle=0.05, output_rate=2e4, progress=False)
    ff, A = simulate(s, **run).envelope_spectrum()
    _, A0 = simulate(s.with_(defects=()), **run).envelope_spectrum()
    tol = max(1.5 * (ff[1] - ff[0]), 0.01 * fd)
    near = np.abs(ff - fd) <= tol
    assert A[near].max() >= 3 * A0[near].max()
