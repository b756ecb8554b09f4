"""Local race defects: extra deflection, angular windows and exact kinematic crossing times
(MODEL.md §8).

The extra deflection psi is the drop of the ball centre into the gap of a curved race: with the
nearer edge of the gap at angle phi from the ball centre (seen from the bearing centre), a ball
of radius r_b on a race of radius R drops by

    outer (concave, R = d_o / 2):  psi = R cos(phi) - sqrt(r_b^2 - R^2 sin^2 phi) - (R - r_b)
    inner (convex,  R = d_i / 2):  psi = (R + r_b) - R cos(phi) - sqrt(r_b^2 - R^2 sin^2 phi)

capped at the depth. With phi the half-angle b / (2 R) this is the peak (the ball between both
edges); on the ball path (``Options(defect_profile="path")``, MODEL.md D11) phi = h - |Delta|,
Delta the ball's angle from the defect centre.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .plumbing.validate import check_choice, check_real, reject_unknown_fields

RACES = ("inner", "outer")
KINDS = ("inner", "outer", "ball")     # where a defect can be: a race or a ball


@reject_unknown_fields
@dataclass(frozen=True)
class Defect:
    """A rectangular spall on one race or on one ball (SI units).

    Parameters
    ----------
    race : {"outer", "inner", "ball"}
        The defective body. An outer-race defect is fixed; an inner-race one turns with the
        shaft; a ball defect (MODEL.md D14) turns with ball ``ball``'s spin and meets the outer
        and the inner race alternately, once each per spin relative to the cage (2 x BSF).
    width : float
        Width b along the rolling direction, m (0 < b < ball diameter).
    depth : float
        Depth h_d, m; the extra deflection is capped at it.
    angle : float
        Race defect: angular position of its centre at t = 0, rad, from the load-zone centre
        (theta = 0, +X). Ball defect: its spin angle phi_0 at t = 0, rad, from the ball's outer
        contact (it faces the outer race at phi = 0 and the inner at phi = pi).
    ball : int
        Ball defect only: the pitted ball's index k (0 .. N_b - 1; ball k sits at theta_0 +
        2 pi k / N_b). Ignored on a race.

    Notes
    -----
    ``width < d`` keeps an outer-race defect narrower than the spacing between balls
    (2 b / (D + d) < 2 pi / N_b follows from N_b d < pi D), so one ball at a time is inside it.
    An inner-race window 2 b / (D - d) can be wider than the spacing on a tightly packed bearing;
    that is accepted: each ball has its own mode flag, so two balls are then inside at once, and
    every entry and exit is still located.

    Examples
    --------
    >>> from bearing_cy.defects import Defect
    >>> from bearing_cy.geometry import preset
    >>> b = preset("shah2019")
    >>> round(Defect("outer", 0.5e-3).psi(b) * 1e6, 3), round(Defect("inner", 0.5e-3).psi(b) * 1e6, 3)
    (4.919, 7.809)
    """

    race: str = "outer"
    width: float = 0.5e-3
    depth: float = 0.1e-3
    angle: float = 0.0
    ball: int = 0

    def __post_init__(self):
        check_choice("defect.race", self.race, KINDS)
        check_real("defect.width", self.width, "m", 0.0, 0.05, lo_open=True)
        check_real("defect.depth", self.depth, "m", 0.0, 0.05, lo_open=True)
        check_real("defect.angle", self.angle, "rad", -2 * math.pi, 2 * math.pi)
        if isinstance(self.ball, bool) or not isinstance(self.ball, (int, np.integer)):
            raise TypeError(f"defect.ball (ball index) must be an integer, got "
                            f"{self.ball!r}; accepted range [0, N_b - 1]")
        if not 0 <= self.ball < 64:
            raise ValueError(f"defect.ball (ball index) = {self.ball}: accepted range "
                             f"[0, N_b - 1] (at most 64 balls)")

    @property
    def on_ball(self) -> bool:
        return self.race == "ball"

    def check_fits(self, bearing):
        if self.width >= bearing.d:
            raise ValueError(f"defect.width (m) = {self.width:g} must be smaller than the ball "
                             f"diameter {bearing.d:g} m; accepted range (0, {bearing.d:g})")
        if self.on_ball and self.ball >= bearing.n_balls:
            raise ValueError(f"defect.ball (ball index) = {self.ball}: accepted range "
                             f"[0, {bearing.n_balls - 1}] for a bearing of {bearing.n_balls} "
                             f"balls")

    def race_radius(self, bearing, race=None) -> float:
        """Radius of the defective race at the contact, m: d_o / 2 or d_i / 2 (a ball defect:
        of the race ``race`` it meets)."""
        race = self.race if race is None else race
        if race == "ball":
            raise ValueError("a ball defect meets both races: name the race")
        return 0.5 * (bearing.d_outer if race == "outer" else bearing.d_inner)

    def psi_geometric(self, bearing, phi=None, race=None) -> float:
        """Drop of the ball centre (m) with the nearer edge at angle ``phi`` (rad; default the
        half-angle: the ball between both edges), on this defect's curved race, uncapped. A
        ball defect: the approach of race ``race`` ("outer" or "inner") into the pit on the
        ball (:func:`psi_ball`), phi on the ball."""
        if self.on_ball:
            return psi_ball(race, self.race_radius(bearing, race), 0.5 * bearing.d,
                            self.half_angle(bearing) if phi is None else phi)
        return psi_curved(self.race, self.race_radius(bearing), 0.5 * bearing.d,
                          self.half_angle(bearing) if phi is None else phi)

    def psi(self, bearing, race=None) -> float:
        """Peak extra deflection min(psi, depth), m, on the race the defect is on (a ball
        defect: at its contact with ``race``; default the larger, the inner)."""
        if self.on_ball and race is None:
            return max(self.psi(bearing, "inner"), self.psi(bearing, "outer"))
        return min(self.psi_geometric(bearing, race=race), self.depth)

    def psi_path(self, bearing, delta) -> np.ndarray:
        """Extra deflection on the ball path (m) at angles ``delta`` (rad) of the ball from the
        defect centre: min(psi(h - |delta|), depth) inside the window |delta| <= h, else 0."""
        delta = np.asarray(delta, dtype=float)
        h = self.half_angle(bearing)
        phi = h - np.abs(delta)
        out = np.where(phi >= 0, psi_curved(self.race, self.race_radius(bearing), 0.5 * bearing.d,
                                            np.clip(phi, 0.0, None)), 0.0)
        return np.minimum(out, self.depth)

    def half_angle(self, bearing) -> float:
        """Half of the angular window, rad: b / d_o (outer) or b / d_i (inner); on a ball,
        b / d (the window in the ball's spin angle)."""
        if self.on_ball:
            return self.width / bearing.d
        dia = bearing.d_outer if self.race == "outer" else bearing.d_inner
        return self.width / dia

    def summary(self, bearing) -> dict:
        out = {"race": self.race, "width": self.width, "depth": self.depth, "angle": self.angle,
               "psi": self.psi(bearing), "half_angle": self.half_angle(bearing)}
        if self.on_ball:
            out["ball"] = self.ball
            out["psi_inner"] = self.psi(bearing, "inner")
            out["psi_outer"] = self.psi(bearing, "outer")
        return out

    def kernel_windows(self, bearing, source=0) -> list:
        """The kernel's defect entries (SI): one for a race defect; two for a ball defect, its
        windows at the outer contact (spin angle 0) and the inner (pi)."""
        base = {"half_angle": self.half_angle(bearing), "depth": self.depth, "source": source}
        if not self.on_ball:
            return [dict(base, race=self.race, angle=self.angle, psi=self.psi(bearing),
                         R=self.race_radius(bearing), kind="race", ball=-1, rho=0.0)]
        dc = bearing.d * math.cos(bearing.contact_angle)
        rho = (bearing.D + dc) / dc        # kinematics.spin_ratio (no import: no circle)
        # Delta = rho (theta_k - theta_k(0)) - angle_kernel = phi_spin - facing
        return [dict(base, race=race, kind="ball", ball=self.ball, rho=rho,
                     angle=facing - self.angle, psi=self.psi(bearing, race),
                     R=self.race_radius(bearing, race))
                for race, facing in (("outer", 0.0), ("inner", math.pi))]


def psi_curved(race, R, rb, phi):
    """Drop of a ball of radius ``rb`` (m) whose centre is at angle ``phi`` (rad) from an edge
    of a race of radius ``R`` (m): the module's formula, written without the cancellation of
    R cos(phi) - (R - r_b) at small phi. Works on arrays."""
    phi = np.asarray(phi, dtype=float)
    sh = np.sin(0.5 * phi)
    s2 = np.sin(phi) ** 2
    v = R * R * s2 / (rb + np.sqrt(np.maximum(rb * rb - R * R * s2, 0.0)))
    out = v - 2 * R * sh * sh if race == "outer" else v + 2 * R * sh * sh
    return float(out) if out.ndim == 0 else out


def psi_ball(race, R, rb, phi):
    """Approach (m) of a race of radius ``R`` (outer concave, inner convex) into a pit on a
    ball of radius ``rb`` whose nearer edge is at angle ``phi`` (rad, on the ball) from the
    contact: the construction of :func:`psi_curved` with the ball as the pitted body (MODEL.md
    D14). Outer: rb (1 - cos phi) - (R - sqrt(R^2 - rb^2 sin^2 phi)); inner: rb (1 - cos phi)
    + R - sqrt(R^2 - rb^2 sin^2 phi). For small phi both give b^2/8 (1/rb -+ 1/R), as the race
    defects of the same width do. Works on arrays."""
    phi = np.asarray(phi, dtype=float)
    sh = np.sin(0.5 * phi)
    s2 = np.sin(phi) ** 2
    v = rb * rb * s2 / (R + np.sqrt(np.maximum(R * R - rb * rb * s2, 0.0)))
    out = 2 * rb * sh * sh - v if race == "outer" else 2 * rb * sh * sh + v
    return float(out) if out.ndim == 0 else out


def relative_speed(race: str, omega_s: float, omega_c: float) -> float:
    """Angular speed of a ball relative to the defect, rad/s."""
    return omega_c if race == "outer" else omega_c - omega_s


def crossing_times(defects, bearing, omega_s, omega_c, t0, t1, theta0=0.0, profile="path"):
    """Exact entry, centre and exit times of every ball over every defect in (t0, t1].

    Returns a dict of arrays sorted by time: ``t`` (s), ``ball``, ``defect``, ``kind`` (+1 entry,
    0 the pass of the defect centre, where the ball strikes the trailing edge on the ball path,
    -1 exit). Ball i is at ``theta0 + omega_c t + 2 pi i / N_b``. ``profile="step"`` (the
    rectangle) has no centre event: only entries and exits are listed.
    """
    rows = []
    nb = bearing.n_balls
    for k, d in enumerate(defects):
        h = d.half_angle(bearing)
        w = relative_speed(d.race, omega_s, omega_c)
        if w == 0.0:
            continue
        for i in range(nb):
            phi0 = theta0 + 2 * math.pi * i / nb - d.angle
            # entering the window happens at -h when moving forward, at +h when moving backward
            targets = ((-h, 1), (h, -1)) if w > 0 else ((h, 1), (-h, -1))
            if profile == "path":
                targets = targets + ((0.0, 0),)
            for target, kind in targets:
                # solve phi0 + w t = target + 2 pi m
                m_lo = math.floor((phi0 + w * t0 - target) / (2 * math.pi)) - 1 if w > 0 else \
                    math.floor((phi0 + w * t1 - target) / (2 * math.pi)) - 1
                m_hi = math.ceil((phi0 + w * t1 - target) / (2 * math.pi)) + 1 if w > 0 else \
                    math.ceil((phi0 + w * t0 - target) / (2 * math.pi)) + 1
                for m in range(m_lo, m_hi + 1):
                    t = (target + 2 * math.pi * m - phi0) / w
                    if t0 < t <= t1:
                        rows.append((t, i, k, kind))
    rows.sort()
    if not rows:
        return {"t": np.zeros(0), "ball": np.zeros(0, int), "defect": np.zeros(0, int),
                "kind": np.zeros(0, int)}
    a = np.array(rows)
    return {"t": a[:, 0], "ball": a[:, 1].astype(int), "defect": a[:, 2].astype(int),
            "kind": a[:, 3].astype(int)}
