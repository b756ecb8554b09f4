"""Ball angles with cage slip and pocket wander (MODEL.md D13), and the spin of a ball (D14).

Ball i sits at

    theta_i(t) = theta_c(t) + 2 pi i / N_b + phi_i(t)
    theta_c(t) = theta_0 + omega_c (1 - s_m) t + sum_j A_j sin(W_j t + P_j)    (the cage)
    phi_i(t)   = sum_j a sin(w_j t + p_ij)                                     (its pocket)

with s = ``Options.slip`` and every amplitude, frequency and phase drawn once from
``numpy.random.default_rng(Options.seed)``: a run is reproducible from its seed, the angles are
smooth (the defect crossings stay planned, exact events) and known before the integration.
The compiled kernel evaluates the same sums (``bearing_cy._model``, no Python in the loop); this
module builds them and evaluates them in NumPy, for the independent root solves of the tests and
the fine grid of :mod:`solvers.impacts`.

One number sets the level: s = ``Options.slip`` is the impact-spacing jitter the random parts
are scaled to (std / mean of the intervals between strikes; Randall & Antoni 2001: 1-2 %, a CWRU
record: 1.04 %), and the cage's mean slip is s_m = :data:`MEAN_SHARE` s: on the CWRU records
the lines sit a few tenths of a per cent below their nominal frequencies (Smith & Randall 2015)
while the spacing jitters by about 1 %, so a mean slip equal to the jitter would put every
line 1 % low, three times what is measured. The budget, for the interval between two balls
passing a fixed point,
T = (2 pi / N_b + phi_{i+1} - phi_i) / theta_c':

- the cage speed wanders slowly (W_j in [0.05, 0.3] omega_c) by an rms fraction eps = s / 4;
- the pockets (w_j in [0.5, 2] omega_c, shared by the balls so that the kernel evaluates
  one sine and cosine per frequency; the phases p_ij are each ball's own, so the balls wander
  independently) carry the rest:
  sqrt(2) sigma_phi / (2 pi / N_b) = s sqrt(1 - 1/16), so that the relative std of T is s.

The pocket wander is bounded: N_POCKET a <= c_p / D, the half-play c_p / 2 of a pocket
(diametral clearance c_p = :data:`POCKET_CLEARANCE` d, an assumption: pressed-steel cages of
small bearings have a few tenths of a millimetre) seen from the bearing centre at the pitch
radius D / 2. Asking for more wander than the pocket allows clips sigma_phi (the jitter then falls
short of s; :meth:`Kinematics.summary` says so).

A ball rolls on the stationary outer race, so its spin, measured from the outward radius (the
outer contact), is phi_spin(t) = phi_0 + rho (theta_i(t) - theta_i(0)), rho = (D + d cos a) /
(d cos a) (a the contact angle); at s = 0 its rate is rho omega_c = 2 pi BSF.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from .defects import crossing_times

N_CAGE = 2            # sinusoids of the cage wander
N_POCKET = 3          # sinusoids of each ball's pocket wander (frequencies shared)
CAGE_SHARE = 0.25     # eps / s: the cage speed's rms fluctuation, a fraction of the slip
MEAN_SHARE = 0.3      # s_m / s: the cage's mean slip (CWRU: lines a few tenths of % low)
POCKET_CLEARANCE = 0.06   # pocket diametral clearance / ball diameter (assumed)
CAGE_BAND = (0.05, 0.3)   # cage wander frequencies, x omega_c
POCKET_BAND = (0.5, 2.0)  # pocket wander frequencies, x omega_c
SLIP_MAX = 0.05


@dataclass(frozen=True)
class Kinematics:
    """The ball angles of one scenario (SI units; build with :meth:`from_scenario`).

    Attributes
    ----------
    nb : int
    theta0, omega_c : float
        Cage angle at t = 0 (rad) and the kinematic cage speed (rad/s).
    slip : float
        s: the jitter level; the cage runs at omega_c (1 - MEAN_SHARE s) on average.
    seed : int
    cage : ndarray (3, N_CAGE)
        Rows A (rad), W (rad/s), P (rad) of the cage wander.
    pocket : ndarray (3, nb, N_POCKET)
        Rows a (rad), w (rad/s, the same for every ball), p (rad) of each ball's pocket
        wander.
    clipped : bool
        True when the pocket bound clipped the wander asked for.
    """

    nb: int
    theta0: float
    omega_c: float
    slip: float
    seed: int
    cage: np.ndarray
    pocket: np.ndarray
    clipped: bool = False

    @classmethod
    def build(cls, nb, theta0, omega_c, slip, seed, pocket_bound):
        """Draw the wander for ``slip`` (fraction) from ``seed``; ``pocket_bound`` (rad) caps
        sum_j |a_ij|."""
        cage = np.zeros((3, N_CAGE))
        pocket = np.zeros((3, nb, N_POCKET))
        clipped = False
        if slip > 0.0:
            rng = np.random.default_rng(int(seed))
            wc = omega_c * rng.uniform(*CAGE_BAND, N_CAGE)
            eps = CAGE_SHARE * slip
            # rms of sum_j A_j W_j cos(.) = eps omega_c (1 - s), equal shares
            cage[0] = eps * omega_c * (1.0 - MEAN_SHARE * slip) * math.sqrt(2.0 / N_CAGE) / wc
            cage[1] = wc
            cage[2] = rng.uniform(0.0, 2 * math.pi, N_CAGE)
            sigma = slip * math.sqrt(1.0 - CAGE_SHARE ** 2) * (2 * math.pi / nb) / math.sqrt(2.0)
            a = sigma * math.sqrt(2.0 / N_POCKET)
            if N_POCKET * a > pocket_bound:
                a = pocket_bound / N_POCKET
                clipped = True
            pocket[0] = a
            pocket[1] = omega_c * rng.uniform(*POCKET_BAND, N_POCKET)[None, :]
            pocket[2] = rng.uniform(0.0, 2 * math.pi, (nb, N_POCKET))
        return cls(int(nb), float(theta0), float(omega_c), float(slip), int(seed), cage, pocket,
                   clipped)

    @classmethod
    def from_scenario(cls, scenario):
        b = scenario.bearing
        opt = scenario.options
        bound = 0.5 * POCKET_CLEARANCE * b.d / (0.5 * b.D)
        return cls.build(b.n_balls, scenario.theta0, scenario.omega_c, opt.slip, opt.seed, bound)

    @property
    def on(self) -> bool:
        return self.slip > 0.0

    @property
    def mean_slip(self) -> float:
        """s_m = MEAN_SHARE s, the cage's mean slip (fraction)."""
        return MEAN_SHARE * self.slip

    @property
    def omega_mean(self) -> float:
        """Mean cage speed omega_c (1 - s_m), rad/s."""
        return self.omega_c * (1.0 - self.mean_slip)

    def cage_angle(self, t):
        """theta_c(t), rad (unwrapped), for an array of times (s)."""
        t = np.asarray(t, dtype=float)
        th = self.theta0 + self.omega_mean * t if self.on else self.theta0 + self.omega_c * t
        if self.on:
            A, W, P = self.cage
            th = th + np.sum(A * np.sin(np.multiply.outer(t, W) + P), axis=-1)
        return th

    def pocket_angle(self, t):
        """phi_i(t), rad, shape t.shape + (nb,)."""
        t = np.asarray(t, dtype=float)
        if not self.on:
            return np.zeros(t.shape + (self.nb,))
        a, w, p = self.pocket
        return np.sum(a * np.sin(t[..., None, None] * w + p), axis=-1)

    def ball_angles(self, t):
        """theta_i(t), rad (unwrapped), shape t.shape + (nb,)."""
        t = np.asarray(t, dtype=float)
        pitch = 2 * np.pi * np.arange(self.nb) / self.nb
        if not self.on:
            return (self.theta0 + self.omega_c * t)[..., None] + pitch
        return self.cage_angle(t)[..., None] + pitch + self.pocket_angle(t)

    def ball_rates(self, t):
        """d theta_i / dt, rad/s, shape t.shape + (nb,)."""
        t = np.asarray(t, dtype=float)
        if not self.on:
            return np.full(t.shape + (self.nb,), self.omega_c)
        A, W, P = self.cage
        wc = self.omega_mean + np.sum(A * W * np.cos(np.multiply.outer(t, W) + P), axis=-1)
        a, w, p = self.pocket
        return wc[..., None] + np.sum(a * w * np.cos(t[..., None, None] * w + p), axis=-1)

    def kernel_params(self) -> dict:
        """The kernel's ``slip`` entry: the sums' coefficients as flat lists."""
        a, w, p = self.pocket
        # a sin(w t + p) = (a cos p) sin(w t) + (a sin p) cos(w t)
        return {"on": self.on, "omega": self.omega_mean if self.on else self.omega_c,
                "cage": self.cage.tolist(), "pocket_w": w[0].tolist() if self.nb else [],
                "pocket_A": (a * np.cos(p)).ravel().tolist(),
                "pocket_B": (a * np.sin(p)).ravel().tolist()}

    def summary(self) -> dict:
        """Slip, seed, the mean cage speed (rad/s), the rms cage-speed fluctuation (fraction),
        the pocket wander's rms and bound (rad) and the jitter the wander was scaled to."""
        a = self.pocket[0]
        sig = float(np.sqrt(np.mean(np.sum(a ** 2, axis=-1) / 2))) if self.on else 0.0
        A, W, _ = self.cage
        eps = float(np.sqrt(np.sum((A * W) ** 2) / 2) / self.omega_mean) if self.on else 0.0
        return {"slip": self.slip, "seed": self.seed, "mean_slip": self.mean_slip,
                "omega_cage": self.omega_mean,
                "cage_speed_rms": eps, "pocket_rms_rad": sig,
                "pocket_bound_rad": float(np.max(np.sum(np.abs(a), axis=-1))) if self.on else 0.0,
                "design_jitter": float(math.sqrt(eps ** 2 + 2 * sig ** 2
                                                 / (2 * math.pi / self.nb) ** 2)),
                "clipped": self.clipped}


def spin_ratio(bearing) -> float:
    """rho = (D + d cos a) / (d cos a): a ball's spin from the outer contact per radian of its
    orbit (rolling on the stationary outer race); rho omega_c = 2 pi BSF."""
    dc = bearing.d * math.cos(bearing.contact_angle)
    return (bearing.D + dc) / dc


# ---------------------------------------------------------------------------------------------
# crossings by an independent root solve (NumPy + scipy.optimize.brentq)

def relative_angle_fn(defect, bearing, omega_s, kin, ball=None):
    """The unwrapped angle Delta(t) (rad) of the contact from the defect's centre, and its
    window half-angle h, for one ball: a function of an array of times.

    Race defect: Delta = theta_i(t) - angle (- omega_s t on the inner race), h = b / d_r.
    Ball defect (ball k): one function per race it meets, see :func:`ball_windows`."""
    if defect.race == "ball":
        raise ValueError("use ball_windows for a ball defect")
    i = ball
    inner = defect.race == "inner"

    def f(t):
        t = np.asarray(t, dtype=float)
        d = kin.ball_angles(t)[..., i] - defect.angle
        return d - omega_s * t if inner else d
    return f, defect.half_angle(bearing)


def ball_windows(defect, bearing, kin):
    """The two windows of a ball defect: [(race, Delta(t), h)], race "outer" (the defect faces
    the outer contact at spin angle 0) and "inner" (at pi); h = b / d on the ball."""
    k = defect.ball
    rho = spin_ratio(bearing)
    th0 = float(kin.ball_angles(np.zeros(1))[0, k])
    h = defect.width / bearing.d

    def spin(t):
        t = np.asarray(t, dtype=float)
        return defect.angle + rho * (kin.ball_angles(t)[..., k] - th0)
    return [("outer", spin, h), ("inner", lambda t: spin(t) - math.pi, h)]


def _roots_of(fn, target, t0, t1, dt, method="bisect"):
    """Times in (t0, t1] where the smooth, monotone fn(t) - target crosses a multiple of 2 pi:
    a sampled bracket every dt, then either a vectorised bisection to 1e-15 s
    (``"bisect"``, the fast default) or scipy.optimize.brentq on each (``"brentq"``)."""
    n = max(2, int(math.ceil((t1 - t0) / dt)) + 1)
    tt = np.linspace(t0, t1, n)
    v = fn(tt) - target
    m = np.floor(v / (2 * math.pi))
    j = np.flatnonzero(m[1:] != m[:-1])       # a multiple of 2 pi lies in (v_j, v_j+1]
    if not len(j):
        return []
    lev = 2 * math.pi * np.maximum(m[j], m[j + 1])
    a, b = tt[j].copy(), tt[j + 1].copy()
    if method == "brentq":
        from scipy.optimize import brentq
        out = [brentq(lambda s, L=L: float(fn(np.array([s]))[0]) - target - L, lo, hi,
                      xtol=1e-15, rtol=1e-15, maxiter=200) for lo, hi, L in zip(a, b, lev)]
        out = np.array(out)
    else:
        ga = fn(a) - target - lev
        for _ in range(60):
            c = 0.5 * (a + b)
            gc = fn(c) - target - lev
            left = np.sign(gc) == np.sign(ga)
            a = np.where(left, c, a)
            ga = np.where(left, gc, ga)
            b = np.where(left, b, c)
            if np.all(b - a <= 1e-15):
                break
        out = 0.5 * (a + b)
    return [float(t) for t in out if t0 < t <= t1]


def crossings(scenario, t0, t1, profile=None, method="bisect"):
    """Entry, centre and exit times of every ball over every defect in (t0, t1], found by an
    independent root solve on the ball angles (NumPy, brentq): the reference for the events.

    Returns a dict of arrays sorted by time: ``t`` (s), ``ball``, ``defect`` (index in the
    scenario's defects), ``race`` (0 inner, 1 outer: the contact the defect meets), ``kind``
    (+1 entry, 0 centre, -1 exit; the centre only on the ball path). At slip 0 a race
    defect's crossings are the closed form of :func:`bearing_cy.defects.crossing_times`
    (unless ``method="brentq"``)."""
    b = scenario.bearing
    prof = scenario.options.defect_profile if profile is None else profile
    kin = Kinematics.from_scenario(scenario)
    rows = []
    for k, d in enumerate(scenario.defects):
        if not kin.on and d.race != "ball" and method == "bisect":
            # slip 0: the closed form (bearing_cy.defects.crossing_times)
            ct = crossing_times([d], b, scenario.speed, scenario.omega_c, t0, t1,
                                scenario.theta0, profile=prof)
            rc = 0 if d.race == "inner" else 1
            rows += [(t, i, k, rc, kind) for t, i, kind in zip(ct["t"], ct["ball"], ct["kind"])]
            continue
        if d.race == "ball":
            wins = [(race, fn, h, d.ball) for race, fn, h in ball_windows(d, b, kin)]
            speed = spin_ratio(b) * scenario.omega_c
        else:
            wins = []
            for i in range(b.n_balls):
                fn, h = relative_angle_fn(d, b, scenario.speed, kin, i)
                wins.append((d.race, fn, h, i))
            speed = abs(scenario.omega_c - (scenario.speed if d.race == "inner" else 0.0))
        if speed == 0.0:
            continue
        dt = 0.5 / speed            # Delta is monotone: < 1 rad a sample, one root a bracket
        for race, fn, h, ball in wins:
            rc = 0 if race == "inner" else 1
            sgn = 1.0 if float(fn(np.array([1.0]))[0] - fn(np.array([0.0]))[0]) > 0 else -1.0
            targets = [(-sgn * h, 1), (sgn * h, -1)]
            if prof == "path":
                targets.append((0.0, 0))
            for target, kind in targets:
                for t in _roots_of(fn, target, t0, t1, dt, method):
                    rows.append((t, ball, k, rc, kind))
    rows.sort()
    if not rows:
        z = np.zeros(0, int)
        return {"t": np.zeros(0), "ball": z, "defect": z.copy(), "race": z.copy(),
                "kind": z.copy()}
    a = np.array(rows)
    return {"t": a[:, 0], "ball": a[:, 1].astype(int), "defect": a[:, 2].astype(int),
            "race": a[:, 3].astype(int), "kind": a[:, 4].astype(int)}
