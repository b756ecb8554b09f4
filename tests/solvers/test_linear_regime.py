"""Linear-regime analytic checks of how large the simulated vibration is (issue 11, item 7).

Every check here holds a simulated (or statically solved) number against a reference computed in
this module from the scenario's *inputs* (rig masses and stiffnesses, loss factor, unbalance,
loads, bearing geometry) and the documented laws of docs/model.md, never from
``Scenario.kernel_params`` or the compiled kernel: a wrong factor in the parameters the kernel
receives, or in the kernel, moves the simulation and not the reference.

The reference (:func:`linear_system`) is an independent linearisation of MODEL.md §9 about an
independently solved static equilibrium (:func:`static_state`) of the healthy dry bearing:

- DOFs X_s, X_h and the radial position q_i of every ball touching a race;
- each loaded contact is a spring of the Hertz tangent stiffness K' = dF/d(delta) =
  1.5 K delta^(1/2) = 1.5 K^(2/3) Q^(1/3) and, with the default "tangent" dry law
  (F = K delta^1.5 + beta 1.5 K delta^(1/2) delta', beta = 1e-5 s, docs/model.md §5), a
  damper beta K' along the contact normal (at rest the term in delta' delta'' vanishes);
- the shaft's cantilever K_s and the rig damping C_s = eta K_s / omega_s (MODEL.md §7);
- Hertz constants K_in, K_out from :mod:`bearing_cy.hertz` (checked against MODEL.md §3 in
  tests/bearing_cy/test_hertz.py).

Its two rig modes are the shaft and housing moving together on the cantilever (430 Hz for a
rigid bearing, sqrt(K_s/(M_s + M_h)), 406 Hz with the bearing's 64.5 N/um at 22 kg) and the
housing on the bearing (1.4 kHz); the balls' own modes sit above 20 kHz. The ball angles turn
with the cage, so the linearisation is periodic in the cage angle (one period per ball pass,
1/BPFO): the references are averaged over the simulated window, and the tolerances below say
how much the cage angle moves each number.

A healthy bearing excites itself through its varying compliance (BPFO and harmonics). Each
dynamic check runs the scenario twice from the same static equilibrium, once unperturbed, and
takes the difference: for small amplitudes superposition holds, and what remains is the linear
response to the perturbation alone.
"""
import math

from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq, curve_fit, least_squares

from bearing_cy import hertz
from bearing_cy.scenario import Options, Scenario
from bearing_cy.static import equilibrium
from solvers import simulate

G = 9.80665           # m/s^2
BETA_DEFAULT = 1e-5   # s, the "tangent" dry law's default (docs/model.md §5, Kraemer)
F_LOADED = 1e-6       # N: a contact below this carries nothing (round-off of an unloaded ball)
# CVODE tight enough that the difference of two runs is the physics: local errors ~1e-8 of the
# ~1e-5 m static displacements, against perturbations of ~5e-8 m
SOLVER = dict(solver="cvode", rtol=1e-8, atol=1e-15)


# ---- the independent reference ---------------------------------------------------------------
def _beta(scenario):
    """The contact damping law's time constant (s), from the scenario's options."""
    o = scenario.options
    if scenario.lubricated or o.housing != "hanging":
        raise NotImplementedError("the reference covers the dry bearing on the hanging housing")
    if o.dry_damping == "none":
        return 0.0
    if o.dry_damping != "tangent":
        raise NotImplementedError(f"no linear reference for dry_damping = {o.dry_damping!r}")
    return BETA_DEFAULT if o.dry_damping_value is None else float(o.dry_damping_value)


def static_state(scenario, t=0.0):
    """Static equilibrium of the healthy dry bearing at time t (ball angles of t), solved here
    from MODEL.md §9 and D3: no defect, every velocity zero.

    For one ball, delta_in + delta_out = Delta cos th - C_r with Delta = X_s - X_h, and the ball's
    balance F_in - F_out + f = 0, f = -m_b g cos th (weights) + m_b (D/2) omega_c^2
    (centrifugal); the housing's sum F_out cos th = F_r fixes Delta; the shaft's
    K_s X_s + sum F_in cos th + M_s g = 0 fixes X_s.

    Returns
    -------
    dict
        ``c`` (cos th_i), ``F_in``, ``F_out`` (N), ``Delta``, ``Xs``, ``Xh`` (m), ``K_in``,
        ``K_out`` (N/m^1.5), ``Fr`` (N).
    """
    b, rig, opt = scenario.bearing, scenario.rig, scenario.options
    K_in, K_out = hertz.contact(b, "inner").K, hertz.contact(b, "outer").K
    nb = b.n_balls
    omega_c = 0.5 * scenario.speed * (1.0 - b.d * math.cos(b.contact_angle) / b.D)
    c = np.cos(scenario.theta0 + omega_c * t + 2 * np.pi * np.arange(nb) / nb)
    w = opt.weights
    Fr = scenario.load + ((rig.m_hanger + rig.M_h) * G if w else 0.0)
    f = -b.m_ball * G * c if w else np.zeros(nb)
    if opt.centrifugal:
        f = f + b.m_ball * 0.5 * b.D * omega_c ** 2
    Cr = 0.5 * b.clearance * (1.0 - c)

    def ball(gap, fi):
        # (F_in, F_out) of a ball whose two approaches sum to `gap`, F_out = F_in + fi
        lo = max(0.0, fi)

        def h(Fo):
            return ((Fo - fi) / K_in) ** (2 / 3) + (Fo / K_out) ** (2 / 3) - gap
        if h(lo) >= 0.0:          # one contact open: the ball rests on the other one
            return lo - fi, lo
        hi = lo + 1.0
        while h(hi) < 0.0:
            hi *= 2.0
        Fo = brentq(h, lo, hi, xtol=1e-15, rtol=1e-15)
        return Fo - fi, Fo

    def loads(D):
        r = np.array([ball(D * c[i] - Cr[i], f[i]) for i in range(nb)])
        return r[:, 0], r[:, 1]

    D = brentq(lambda D: np.dot(loads(D)[1], c) - Fr, -1e-4, 1e-4, xtol=1e-22, rtol=1e-15)
    F_in, F_out = loads(D)
    Xs = -(np.dot(F_in, c) + (rig.M_s * G if w else 0.0)) / rig.K_s
    return dict(c=c, F_in=F_in, F_out=F_out, Delta=D, Xs=Xs, Xh=Xs - D, K_in=K_in, K_out=K_out,
                Fr=Fr)


def _tangent(F, K):
    """dF/d(delta) of F = K delta^1.5 at the load F: 1.5 K^(2/3) F^(1/3) (N/m)."""
    return np.where(F > F_LOADED, 1.5 * K ** (2 / 3) * np.cbrt(np.maximum(F, 0.0)), 0.0)


def linear_system(scenario, t=0.0):
    """Mass, damping and stiffness matrices of the model linearised at its static equilibrium.

    DOFs ``[X_s, X_h, q_i for every ball touching a race]`` (a ball touching neither is
    decoupled). Returns ``(M, C, K, balls)``, ``balls`` the indices of the ball DOFs.
    """
    st = static_state(scenario, t)
    rig, b = scenario.rig, scenario.bearing
    beta = _beta(scenario)
    c = st["c"]
    ki, ko = _tangent(st["F_in"], st["K_in"]), _tangent(st["F_out"], st["K_out"])
    balls = [i for i in range(b.n_balls) if ki[i] + ko[i] > 0.0]
    n = 2 + len(balls)
    M = np.diag([rig.M_s, rig.M_h] + [b.m_ball] * len(balls))
    Kc = np.zeros((n, n))
    for j, i in enumerate(balls):
        a_in = np.zeros(n)      # d(delta_in) / d(dof)
        a_in[0], a_in[2 + j] = c[i], -1.0
        a_out = np.zeros(n)     # d(delta_out) / d(dof)
        a_out[1], a_out[2 + j] = -c[i], 1.0
        Kc += ki[i] * np.outer(a_in, a_in) + ko[i] * np.outer(a_out, a_out)
    K = Kc.copy()
    K[0, 0] += rig.K_s
    C = beta * Kc
    C[0, 0] += rig.loss_factor * rig.K_s / scenario.speed      # C_s, Genta (MODEL.md §7)
    return M, C, K, balls


def rig_modes(scenario, t=0.0):
    """The two rig modes of :func:`linear_system`: ``[shaft_and_housing, housing_on_bearing]``.

    Each a dict: ``wn`` (rad/s), ``zeta``, ``wd`` (damped, rad/s), ``shape`` (real mode shape
    over the DOFs, largest of X_s, X_h = 1), ``balls``. They are the two modes whose kinetic
    energy is mostly in X_s and X_h (the others are ball modes, > 20 kHz, or a ball resting on
    one race by its weight).
    """
    M, C, K, balls = linear_system(scenario, t)
    n = len(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, V = np.linalg.eig(A)
    up = lam.imag > 0
    lam, V = lam[up], V[:n, up]
    e = np.diag(M)[:, None] * np.abs(V) ** 2
    rig_share = (e[0] + e[1]) / e.sum(axis=0)
    pick = np.argsort(-rig_share)[:2]
    pick = pick[np.argsort(np.abs(lam[pick]))]
    out = []
    for j in pick:
        v = V[:, j] / V[np.argmax(np.abs(V[:2, j])), j]
        out.append(dict(wn=abs(lam[j]), zeta=-lam[j].real / abs(lam[j]), wd=lam[j].imag,
                        shape=v.real, balls=balls))
    return out


def reference_bearing_damping(scenario, t=0.0):
    """The bearing's small-amplitude radial stiffness and damping at the static equilibrium,
    by hand: the reference for ``Scenario.bearing_damping()`` (issue 11, item 4).

    Each loaded ball is its inner and outer contact in series, k_i = (1/K'_in + 1/K'_out)^-1,
    projected on X with cos^2 th_i; a ball with a contact open adds nothing. With the tangent
    law both contacts of a ball have c = beta K', so the series pair is (1 + i omega beta) k_i
    exactly and c_radial = beta k_radial.

    Returns
    -------
    dict
        ``k_radial`` (N/m), ``c_radial`` (N s/m); ``zeta_housing``, the damping ratio of the
        housing-on-bearing mode of the full linearisation (balls' masses and C_s included);
        ``zeta_housing_2dof``, the same mode of the two-mass model M_s, M_h, K_s, C_s, k_radial,
        c_radial (no ball mass); ``f_housing`` (Hz) of the full linearisation.
    """
    st = static_state(scenario, t)
    ki, ko = _tangent(st["F_in"], st["K_in"]), _tangent(st["F_out"], st["K_out"])
    both = (ki > 0) & (ko > 0)
    ks = np.where(both, ki * ko / np.where(both, ki + ko, 1.0), 0.0)
    k_r = float(np.sum(ks * st["c"] ** 2))
    c_r = _beta(scenario) * k_r
    rig = scenario.rig
    Cs = rig.loss_factor * rig.K_s / scenario.speed
    M2 = np.diag([rig.M_s, rig.M_h])
    K2 = np.array([[rig.K_s + k_r, -k_r], [-k_r, k_r]])
    C2 = np.array([[Cs + c_r, -c_r], [-c_r, c_r]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)],
                  [-np.linalg.solve(M2, K2), -np.linalg.solve(M2, C2)]])
    lam = np.linalg.eigvals(A)
    hi = lam[np.argmax(np.abs(lam))]
    high = rig_modes(scenario, t)[1]
    return dict(k_radial=k_r, c_radial=c_r, zeta_housing=high["zeta"],
                zeta_housing_2dof=float(-hi.real / abs(hi)), f_housing=high["wn"] / (2 * np.pi))


def _window_mode(scenario, which, span, n=21):
    """Mode ``which`` averaged over the cage angles of [0, span], weighted by the free decay's
    energy exp(-2 zeta omega t) (the fit sees the early cycles most)."""
    ts = np.linspace(0.0, span, n)
    ms = [rig_modes(scenario, t)[which] for t in ts]
    wd = np.array([m["wd"] for m in ms])
    zeta = np.array([m["zeta"] for m in ms])
    w = np.exp(-2.0 * np.mean(zeta * wd) * ts)
    return dict(wd=np.sum(wd * w) / np.sum(w), zeta=np.sum(zeta * w) / np.sum(w),
                wd_range=(wd.min(), wd.max()), start=ms[0])


def _difference_run(scenario, y0, dy, span, fs=200000.0):
    """Simulated response to the perturbation dy alone: run(y0 + dy) - run(y0)."""
    r0 = simulate(scenario, duration=span, settle=0.0, output_rate=fs, y0=y0, **SOLVER)
    r1 = simulate(scenario, duration=span, settle=0.0, output_rate=fs, y0=y0 + dy, **SOLVER)
    return r0.t, r1.y - r0.y


def _damped_cosine(t, A, sigma, wd, phase):
    return A * np.exp(-sigma * t) * np.cos(wd * t + phase)


def _free_decay(scenario, which, amplitude, span):
    """Perturb the static equilibrium along rig mode ``which`` (displacements only), simulate,
    and fit A exp(-sigma t) cos(wd t + phase) to the modal coordinate. Returns (wd, zeta,
    log decrement, relative rms residual, the reference mode at t = 0)."""
    nb = scenario.bearing.n_balls
    ref = rig_modes(scenario, 0.0)[which]
    y_eq = equilibrium(scenario)
    dy = np.zeros_like(y_eq)
    dy[0], dy[1] = amplitude * ref["shape"][:2]
    for j, i in enumerate(ref["balls"]):
        dy[2 + i] = amplitude * ref["shape"][2 + j]
    t, d = _difference_run(scenario, y_eq, dy, span)
    rig = scenario.rig
    if which == 0:      # the centre of mass of shaft and housing: the low mode, little else
        x = (rig.M_s * d[:, 0] + rig.M_h * d[:, 1]) / (rig.M_s + rig.M_h)
    else:               # the bearing's deflection: the high mode
        x = d[:, 0] - d[:, 1]
    assert np.abs(d[:, 2 + nb:]).max() > 0       # it moved
    p0 = [np.abs(x).max(), ref["zeta"] * ref["wn"], ref["wd"], 0.0]
    (A, sigma, wd, phase), _ = curve_fit(_damped_cosine, t, x, p0=p0)
    resid = np.std(x - _damped_cosine(t, A, sigma, wd, phase)) / abs(A)
    zeta = sigma / math.hypot(sigma, wd)
    return wd, zeta, 2 * math.pi * sigma / wd, resid, ref


# ---- the tests -------------------------------------------------------------------------------
def test_reference_reduces_to_the_textbook_two_mass_rig():
    """The helper's low mode against closed forms: the two-mass rig (M_s on K_s, M_h on the
    bearing's k_radial) has omega^2 roots of M_s M_h w^4 - ((K_s + k) M_h + k M_s) w^2 + K_s k
    = 0; with a rigid bearing it is sqrt(K_s/(M_s + M_h)) = 430.2 Hz (MODEL.md §7). The ball
    masses (loaded balls ride along) lower it by ~0.25 %. The rig damping alone gives
    zeta = C_s/(2 (M_s + M_h) omega) = 0.52 % for a rigid bearing."""
    s = Scenario(defects=())
    rig = s.rig
    f_rigid = math.sqrt(rig.K_s / (rig.M_s + rig.M_h)) / (2 * math.pi)
    assert f_rigid == pytest.approx(430.2, abs=0.05)
    k = reference_bearing_damping(s)["k_radial"]
    a, b_, c = rig.M_s * rig.M_h, -((rig.K_s + k) * rig.M_h + k * rig.M_s), rig.K_s * k
    w2 = np.sort(np.roots([a, b_, c]).real)
    low, high = rig_modes(s, 0.0)
    assert low["wn"] == pytest.approx(math.sqrt(w2[0]), rel=3e-3)
    assert high["wn"] == pytest.approx(math.sqrt(w2[1]), rel=2e-2)
    assert low["wn"] / (2 * math.pi) < 0.96 * f_rigid       # the bearing's compliance counts
    # a soft shaft makes the bearing rigid: one mass, M_s + M_h and the balls that touch a
    # race riding along their radius (m_b cos^2 th each: 18 g of 3.63 kg here)
    stiff = s.with_(rig=rig.__class__(K_s=rig.K_s * 1e-3))
    low_s = rig_modes(stiff, 0.0)[0]
    c = static_state(stiff)["c"]
    m = rig.M_s + rig.M_h + s.bearing.m_ball * np.sum(c[low_s["balls"]] ** 2)
    w_s = math.sqrt(stiff.rig.K_s / m)
    assert low_s["wn"] == pytest.approx(w_s, rel=1e-3)
    Cs = stiff.rig.loss_factor * stiff.rig.K_s / stiff.speed
    assert low_s["zeta"] == pytest.approx(Cs / (2 * m * w_s), rel=2e-3)


@pytest.mark.parametrize("case", ["22kg", "12kg", "no_weights", "skf6205"])
def test_static_radial_stiffness_against_hand_linearisation(case):
    """k_radial measured from the code's static equilibrium (bearing_cy.static.equilibrium, the
    kernel's contact law) under F_r +- 0.5 N, as the change of the bearing's approach
    X_s - X_h, against sum_i cos^2 th_i (1/K'_in + 1/K'_out)^-1 of the hand linearisation.
    Reference at 22 kg: 64.5 N/um. Tolerance 1e-5: a central difference's error is of order
    (dF/F_r)^2 (measured 4e-7 ... 1e-6)."""
    s = {"22kg": Scenario(defects=()), "12kg": Scenario(defects=(), load=12 * G),
         "no_weights": Scenario(defects=(), options=Options(weights=False)),
         "skf6205": Scenario(defects=(), bearing="skf6205")}[case]
    # the paper's ball positions (slip 0), where Scenario.bearing_damping linearises
    s = s.with_(options=replace(s.options, slip=0.0))
    dF = 0.5
    yp, ym = equilibrium(s.with_(load=s.load + dF)), equilibrium(s.with_(load=s.load - dF))
    k_measured = 2 * dF / ((yp[0] - yp[1]) - (ym[0] - ym[1]))
    ref = reference_bearing_damping(s)
    assert k_measured == pytest.approx(ref["k_radial"], rel=1e-5)
    # and the static positions themselves agree with the independent solve
    st, y = static_state(s), equilibrium(s)
    assert y[0] == pytest.approx(st["Xs"], rel=1e-9)
    assert y[1] == pytest.approx(st["Xh"], rel=1e-9)


def test_free_decay_of_the_shaft_and_housing_mode():
    """The shaft and housing together on the cantilever, perturbed by 50 nm along the mode
    shape from the static equilibrium (difference of two 30 ms runs), fitted with a damped
    cosine. Reference: the linearisation, averaged over the cage angles of the window
    (406 Hz; zeta 0.58 %: C_s = eta K_s/omega_s gives 0.43 %, the contacts' beta K' the rest,
    since the bearing takes ~19 % of the mode's deflection).
    Tolerances: frequency 0.1 % (the cage angle moves it over 404.8 ... 406.4 Hz; measured
    -0.02 %); zeta 2 % (the parametric variation at BPFO around a single-mode fit; measured
    +0.6 %). Hertz's nonlinearity at 50 nm moves both by < 1e-5 (runs at 25 ... 200 nm)."""
    s = Scenario(defects=())
    span = 0.03
    wd, zeta, logdec, resid, ref0 = _free_decay(s, 0, 5e-8, span)
    ref = _window_mode(s, 0, span)
    assert resid < 0.02                                     # one mode is what moves
    assert wd == pytest.approx(ref["wd"], rel=1e-3)
    assert zeta == pytest.approx(ref["zeta"], rel=0.02)
    assert logdec == pytest.approx(2 * math.pi * ref["zeta"] / math.sqrt(1 - ref["zeta"] ** 2),
                                   rel=0.02)


def test_free_decay_of_the_housing_on_bearing_mode():
    """The housing against the shaft on the bearing's contacts, perturbed by 20 nm of bearing
    deflection along the mode shape (difference of two 5 ms runs), fitted on X_s - X_h.
    Reference: the linearisation with c = beta K' per contact, beta = 1e-5 s, so
    c_radial = beta k_radial (645 N s/m at 22 kg); averaged over the window's cage angles
    (1415 Hz, zeta 4.14 %). This is the check of ``reference_bearing_damping``'s
    ``zeta_housing``. Tolerances: frequency 0.5 % (the cage angle moves it over
    1389 ... 1417 Hz, 2 %; measured -0.14 %); zeta 2 % (measured -0.1 %)."""
    s = Scenario(defects=())
    span = 0.005
    wd, zeta, logdec, resid, ref0 = _free_decay(s, 1, 2e-8, span)
    ref = _window_mode(s, 1, span)
    assert resid < 0.03
    assert ref["wd_range"][0] < wd < ref["wd_range"][1]
    assert wd == pytest.approx(ref["wd"], rel=5e-3)
    assert zeta == pytest.approx(ref["zeta"], rel=0.02)
    bd = reference_bearing_damping(s)
    assert bd["zeta_housing"] == pytest.approx(ref0["zeta"])
    # the bearing's damping is what damps this mode: zeta ~ beta omega / 2
    assert zeta == pytest.approx(BETA_DEFAULT * wd / 2, rel=0.2)


def _unbalance_reference(scenario):
    """Steady 1 x f_r amplitudes (complex, m; X = Re[Z e^(i omega t)]) of X_s and X_h for the
    unbalance force m e omega^2 cos(omega t + phi) on the shaft: Z = (K - omega^2 M + i omega
    C)^-1 F of the linearisation at t = 0."""
    M, C, K, _ = linear_system(scenario, 0.0)
    w = scenario.speed
    F = np.zeros(len(M), complex)
    F[0] = scenario.unbalance * w ** 2 * np.exp(1j * scenario.unbalance_phase)
    Z = np.linalg.solve(K - w ** 2 * M + 1j * w * C, F)
    return Z[0], Z[1]


def _unbalance_fit(f_r, me, phase, span):
    """The simulated 1 x f_r housing motion from an unbalance m e at f_r (Hz), and its
    reference. Returns (Z fitted, Z reference, rms residual of the fit, m e omega^2 / K_s,
    the low mode's omega_n)."""
    s0 = Scenario(defects=(), speed=2 * math.pi * f_r)
    s1 = s0.with_(unbalance=me, unbalance_phase=phase)
    y_eq = equilibrium(s0)
    fs = 100000.0
    r0 = simulate(s0, duration=span, settle=0.0, output_rate=fs, y0=y_eq, **SOLVER)
    r1 = simulate(s1, duration=span, settle=0.0, output_rate=fs, y0=y_eq, **SOLVER)
    t, x = r0.t, r1.y[:, 1] - r0.y[:, 1]
    w = s0.speed
    _, Zh = _unbalance_reference(s1)
    low, high = rig_modes(s0, 0.0)

    def model(p):
        a, b, A1, s1_, w1, p1, A2, s2, w2, p2 = p
        return (a * np.cos(w * t) + b * np.sin(w * t)
                + A1 * np.exp(-s1_ * t) * np.cos(w1 * t + p1)
                + A2 * np.exp(-s2 * t) * np.cos(w2 * t + p2))
    p0 = [Zh.real, -Zh.imag, abs(Zh), low["zeta"] * low["wn"], low["wd"], 0.0,
          0.01 * abs(Zh), high["zeta"] * high["wn"], high["wd"], 0.0]
    fit = least_squares(lambda p: model(p) - x, p0, x_scale="jac")
    Z = fit.x[0] - 1j * fit.x[1]
    return Z, Zh, np.std(fit.fun), me * w ** 2 / s0.rig.K_s, low["wn"]


@pytest.mark.parametrize("f_r, me, phase, span, rtol, ptol", [
    (25.0, 1e-4, 0.0, 0.04, 1e-3, 1e-4),
    (200.0, 1e-5, 0.5, 0.02, 1e-2, 2e-3),
])
def test_unbalance_response_at_the_shaft_frequency(f_r, me, phase, span, rtol, ptol):
    """The housing's (the sensor's) 1 x f_r motion caused by an unbalance m e, against the
    transfer function of the linearisation. Simulated: the difference of runs with and without
    the unbalance from the same equilibrium; its 1 x f_r part is fitted together with the free
    transients of the two rig modes the force's start excites.
    1500 rpm, 100 g mm (2.47 N): |X_h| = 93.9 nm, 0.4 % above F/K_s (the rig's mass), phase
    -6.0e-4 rad (C_s omega / K_s). 12000 rpm, 10 g mm (15.8 N): |X_h| = 806 nm, 1.35 x F/K_s.
    Tolerances: amplitude 0.1 % at 25 Hz (measured 0.001 %), 1 % at 200 Hz (measured 0.4 %:
    there the housing rides on the bearing's stiffness, which the cage angle modulates by
    +-3 % at BPFO); phase 1e-4 rad (measured 2e-5), 2e-3 rad (measured 4e-4)."""
    Z, Zh, resid, static, wn = _unbalance_fit(f_r, me, phase, span)
    assert resid < 0.02 * abs(Zh)
    assert abs(Z) == pytest.approx(abs(Zh), rel=rtol)
    assert abs(np.angle(Z / Zh)) < ptol
    # the reference is not just the static deflection: the rig's mass counts
    w = 2 * math.pi * f_r
    assert abs(Zh) > (1 + 0.5 * (w / wn) ** 2) * static
