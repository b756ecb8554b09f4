"""Static solutions: Harris' load distribution (MODEL.md §4) and the static equilibrium of the full
dynamic model (§9, D6), which is the initial state of every simulation."""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from . import hertz


def load_distribution(scenario, theta0=None) -> dict:
    """Static ball loads from Harris' discrete-ball equilibrium (combined stiffness K).

    Solves ``F_r = sum_i K <delta_r cos th_i - P_d/2>^1.5 cos th_i`` for the radial approach
    delta_r.

    Returns
    -------
    dict
        ``radial_load`` (N), ``delta_r`` (m), ``theta`` (rad), ``ball_loads`` (N),
        ``q_max`` (N), ``load_zone_deg`` (2 arccos(P_d / (2 delta_r)) in degrees).

    Examples
    --------
    >>> from bearing_cy.scenario import Scenario, Options
    >>> s = Scenario(load=22 * 9.80665, options=Options(weights=False))
    >>> round(load_distribution(s)["q_max"])     # MODEL.md §4: 149.1 N
    149
    """
    b = scenario.bearing
    ci, co = scenario.contacts()
    K = hertz.combined_stiffness(ci.K, co.K)
    Fr = scenario.radial_load
    th = (scenario.theta0 if theta0 is None else theta0) + 2 * np.pi * np.arange(b.n_balls) / b.n_balls
    c = np.cos(th)
    half = 0.5 * b.clearance
    dr = _harris_approach(K, half, c, Fr)
    Q = K * np.clip(dr * c - half, 0.0, None) ** 1.5
    zone = 2 * math.degrees(math.acos(max(-1.0, min(1.0, half / dr)))) if dr > 0 else 0.0
    return {"radial_load": Fr, "delta_r": dr, "theta": th, "ball_loads": Q,
            "q_max": float(Q.max()), "load_zone_deg": zone}


def _film_zeros(kernel):
    """(z_in(0), z_out(0)) m: minus the unloaded films' thickness (0, 0 without films): a
    contact carries load once its approach exceeds it."""
    if not kernel.nz:
        return 0.0, 0.0
    return (kernel.film_compression("inner", 0.0)[0], kernel.film_compression("outer", 0.0)[0])


def _ball_position(kernel, A, B, f_ext, zeros=(0.0, 0.0)):
    """Radial position q of a ball between delta_in = A - q and delta_out = q - B in static
    balance F_in - F_out + f_ext = 0 (h(q) is non-increasing). ``zeros``: the approaches at
    which the contacts start to carry load (:func:`_film_zeros`)."""
    def h(q):
        return (kernel.contact_force("inner", A - q)[0] - kernel.contact_force("outer", q - B)[0]
                + f_ext)
    lo, hi = min(A, B), max(A, B)
    if f_ext == 0.0 and A - B <= zeros[0] + zeros[1]:
        # free in its clearance (its films included): no force either way; put it in the
        # middle of the gap
        return 0.5 * (A + B) + 0.5 * (zeros[1] - zeros[0])
    s = 1e-7
    while h(lo - s) <= 0.0:
        s *= 2
    a = lo - s
    s = 1e-7
    while h(hi + s) >= 0.0:
        s *= 2
    return brentq(h, a, hi + s, xtol=1e-22, rtol=1e-15, maxiter=500)


def equilibrium(scenario, t=0.0, kernel=None):
    """Static equilibrium of the dynamic model at time t (ball angles and defect modes of t).

    Every velocity is zero; shaft, housing and ball positions balance the load, the weights and
    the contact forces with the kernel's own contact law. A ball that touches neither race sits
    in the middle of its gap. With the film element every film is at rest (z' = 0): its state,
    the film force, is its contact's force (and its compression z(F), = F / k_EHL for constant
    coefficients).

    With massless balls (``options.balls = "quasistatic"``) the same positions are the
    reduced model's equilibrium too (a ball at rest passes its contact force on in both
    models); the state returned is then the reduced one, ``[X_s, X_h, 0, 0, (P...)]``.

    Returns
    -------
    y0 : ndarray, (n,)
        State vector ``[X_s, X_h, q..., 0..., (P_in..., P_out...)]`` (the kernel's layout).

    Examples
    --------
    >>> from bearing_cy.scenario import Scenario
    >>> from bearing_cy.static import equilibrium
    >>> y0 = equilibrium(Scenario())
    >>> bool(y0[1] < 0)   # the housing hangs below the shaft
    True
    """
    k = (kernel if kernel is not None else scenario.kernel()).copy()
    k.set_modes_from_geometry(t)
    p = k.spec
    nb = p.nb
    th = k.ball_angles(t)[0]          # with slip (MODEL.md D13) as the kernel evaluates them
    c = np.cos(th)
    # the defects' extra deflections at t (the path's rate plays no part at rest)
    psi_in, psi_out, _, _ = k.psi(t)
    f_ext = p.f_centrifugal - p.g_ball * c
    Cr = 0.5 * p.Pd * (1 - c)

    zeros = _film_zeros(k)

    def balls(Xs, Xh):
        A = Xs * c - Cr - psi_in
        B = Xh * c + psi_out
        q = np.array([_ball_position(k, A[i], B[i], f_ext[i], zeros) for i in range(nb)])
        fi = np.array([k.contact_force("inner", A[i] - q[i])[0] for i in range(nb)])
        fo = np.array([k.contact_force("outer", q[i] - B[i])[0] for i in range(nb)])
        return q, fi, fo

    if p.Kh == 0.0:
        Xs, Xh = _hanging_housing(k, balls, c, f_ext)
    else:
        Xs, Xh = _grounded_housing(k, balls, c)
    q, fi, fo = balls(Xs, Xh)
    y0 = np.zeros(k.n_full)
    y0[0], y0[1], y0[2:2 + nb] = Xs, Xh, q
    if k.nz:
        # the film states are the films' forces: at rest each carries its contact's
        m = 2 * (2 + nb)
        y0[m:m + nb] = fi
        y0[m + nb:m + 2 * nb] = fo
    return k.reduce_state(y0)


def _hanging_housing(k, balls, c, f_ext):
    """``(X_s, X_h)`` at rest with a hanging housing (a step of :func:`equilibrium`;
    ``balls(Xs, Xh)`` gives the balls' positions and forces)."""
    p = k.spec
    Fr, Ks, gs = p.Fr, p.Ks, p.g_shaft
    # hanging housing: the shaft carries everything the balls pass on, so X_s is explicit
    # (sum F_in c = sum F_out c - sum f_ext c = F_r - sum f_ext c)
    Xs = -(Fr - np.sum(f_ext * c) + gs) / Ks
    dist = load_distribution_from(k, Fr)
    guess = Xs - (dist - 0.5 * p.Pd)

    def res(Xh):
        return np.sum(balls(Xs, Xh)[2] * c) - Fr
    r0 = res(Xs) if Fr - np.sum(f_ext * c) <= 0.0 else -1.0
    if r0 == 0.0:
        # nothing to carry and no contact loaded with the rings concentric (dry): there
        Xh = Xs
    elif r0 > 0.0 and Fr - np.sum(f_ext * c) <= 0.0 and not k.nz:
        Xh = Xs
    else:
        lo, hi = guess - 1e-6, guess + 1e-6
        while res(lo) < 0:
            lo -= 2 * (hi - lo)
        while res(hi) > 0:
            hi += 2 * (hi - lo)
        Xh = brentq(res, lo, hi, xtol=1e-22, rtol=1e-15, maxiter=500)
    return Xs, Xh


def _grounded_housing(k, balls, c):
    """``(X_s, X_h)`` at rest with a grounded housing (a step of :func:`equilibrium`)."""
    p = k.spec
    Fr, Ks, Kh, gs = p.Fr, p.Ks, p.Kh, p.g_shaft

    # grounded housing (MODEL.md D1, printed model): nested monotone 1-D solves
    def housing(Xs):
        def res(Xh):
            return np.sum(balls(Xs, Xh)[2] * c) - Fr - Kh * Xh
        return _bracketed_root(res, -Fr / Kh, 1e-9, decreasing=True)

    def shaft(Xs):
        return Ks * Xs + np.sum(balls(Xs, housing(Xs))[1] * c) + gs
    Xs = _bracketed_root(shaft, -(Fr + gs) / Ks, 1e-7, decreasing=False)
    return Xs, housing(Xs)


def _harris_approach(K, half, c, Fr):
    """delta_r (m) solving F_r = sum K <delta_r c_i - P_d/2>^1.5 c_i (monotone in delta_r)."""
    if Fr <= 0.0:
        return half

    def f(dr):
        return np.sum(K * np.clip(dr * c - half, 0.0, None) ** 1.5 * c) - Fr
    # a preload (P_d < 0) loads every ball at delta_r = 0, where f = -F_r: bracket from there
    lo = max(half, 0.0)
    hi = abs(half) + 1e-6
    while f(hi) < 0:
        hi *= 2
    return brentq(f, lo, hi, xtol=1e-22, rtol=1e-15)


def load_distribution_from(kernel, Fr):
    """Radial approach delta_r (m) of Harris' distribution for the kernel's stiffnesses (a
    starting guess for the full equilibrium)."""
    p = kernel.spec
    K = hertz.combined_stiffness(p.K_in, p.K_out)
    c = np.cos(p.theta0 + 2 * np.pi * np.arange(p.nb) / p.nb)
    return _harris_approach(K, 0.5 * p.Pd, c, Fr)


def _bracketed_root(f, x0, step, decreasing):
    """Root of a monotone scalar function, bracketing outward from x0."""
    sign = -1.0 if decreasing else 1.0
    lo, hi = x0 - step, x0 + step
    while sign * f(lo) > 0:
        lo -= 2 * (hi - lo)
    while sign * f(hi) < 0:
        hi += 2 * (hi - lo)
    return brentq(f, lo, hi, xtol=1e-22, rtol=1e-15, maxiter=500)
