"""Bearing geometry, material, presets and the kinematic (characteristic) frequencies.

All values in SI units: metres, kilograms, pascals, radians.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

from .plumbing.validate import check_int, check_real, reject_unknown_fields

STEEL_DENSITY = 7850.0  # kg/m^3, bearing steel (AISI 52100 ~ 7810-7850)


@reject_unknown_fields
@dataclass(frozen=True)
class Bearing:
    """Geometry and material of a deep-groove ball bearing (SI units).

    Parameters
    ----------
    name : str
        Label of the preset or user design.
    n_balls : int
        Number of balls N_b (3 ... 64).
    d : float
        Ball diameter, m.
    D : float
        Pitch diameter, m.
    r_i, r_o : float
        Inner and outer groove radii, m (must exceed d/2).
    clearance : float
        Diametral clearance P_d, m (>= -50e-6; negative: a preload, every ball compressed by
        -P_d/2 with no load, as a rig's axial preload puts it in the radial plane).
    contact_angle : float
        Nominal contact angle, rad (0 for a radially loaded deep-groove bearing).
    E : float
        Young's modulus, Pa (balls and rings, same material).
    nu : float
        Poisson's ratio.
    ball_mass : float or None
        Mass of one ball, kg. None: a solid steel sphere of diameter d.
    source : str
        Where the numbers come from, and which ones are assumptions.

    Examples
    --------
    >>> from bearing_cy.geometry import preset
    >>> b = preset("shah2019")
    >>> round(b.frequencies(2 * 3.141592653589793 * 25.0)["bpfo"], 2)
    77.28
    """

    name: str
    n_balls: int
    d: float
    D: float
    r_i: float
    r_o: float
    clearance: float
    contact_angle: float = 0.0
    E: float = 2.08e11
    nu: float = 0.3
    ball_mass: float | None = None
    source: str = ""

    def __post_init__(self):
        check_int("bearing.n_balls", self.n_balls, "", 3, 64)
        check_real("bearing.d", self.d, "m", 1e-4, 0.5, lo_open=False)
        check_real("bearing.D", self.D, "m", 1e-3, 2.0)
        if not self.D > self.d:
            raise ValueError(f"bearing.D (pitch diameter, m) = {self.D:g} must exceed the ball "
                             f"diameter d = {self.d:g} m (D - d > 0: the ball cannot fit between "
                             f"the races); accepted range ({self.d:g}, 2]")
        # balls must not overlap on the pitch circle
        if self.n_balls * self.d >= math.pi * self.D:
            raise ValueError(f"bearing.n_balls: {self.n_balls} balls of d = {self.d:g} m do not fit "
                             f"on a pitch circle of D = {self.D:g} m (need N_b*d < pi*D, accepted "
                             f"range 3 ... {int(math.pi * self.D / self.d)})")
        for nm in ("r_i", "r_o"):
            r = getattr(self, nm)
            check_real(f"bearing.{nm}", r, "m", self.d / 2, 10 * self.d, lo_open=True)
        check_real("bearing.clearance", self.clearance, "m", -50e-6, 1e-3)
        check_real("bearing.contact_angle", self.contact_angle, "rad", 0.0, math.radians(45))
        check_real("bearing.E", self.E, "Pa", 1e9, 1e13)
        check_real("bearing.nu", self.nu, "", 0.0, 0.5, hi_open=True)
        if self.ball_mass is not None:
            check_real("bearing.ball_mass", self.ball_mass, "kg", 0.0, 100.0, lo_open=True)

    # ----- derived geometry -------------------------------------------------------------
    @property
    def gamma(self) -> float:
        """d cos(alpha) / D."""
        return self.d * math.cos(self.contact_angle) / self.D

    @property
    def d_inner(self) -> float:
        """Inner-race contact diameter D - d, m."""
        return self.D - self.d

    @property
    def d_outer(self) -> float:
        """Outer-race contact diameter D + d, m."""
        return self.D + self.d

    @property
    def e_prime(self) -> float:
        """Reduced modulus E' = E / (1 - nu^2), Pa (MODEL.md §1)."""
        return self.E / (1.0 - self.nu ** 2)

    @property
    def m_ball(self) -> float:
        """Ball mass, kg (solid steel sphere when not given)."""
        if self.ball_mass is not None:
            return self.ball_mass
        return STEEL_DENSITY * math.pi * self.d ** 3 / 6.0

    def cage_speed(self, omega_s: float) -> float:
        """Cage angular speed, rad/s, with the outer ring fixed: (omega_s/2)(1 - gamma)."""
        return 0.5 * omega_s * (1.0 - self.gamma)

    def frequencies(self, omega_s: float) -> dict:
        """Characteristic frequencies in Hz for shaft speed omega_s (rad/s).

        Returns a dict with ``fr`` (shaft), ``ftf``, ``bpfo``, ``bpfi``, ``bsf``.
        """
        fr = omega_s / (2.0 * math.pi)
        g = self.gamma
        n = self.n_balls
        return {
            "fr": fr,
            "ftf": 0.5 * fr * (1.0 - g),
            "bpfo": 0.5 * n * fr * (1.0 - g),
            "bpfi": 0.5 * n * fr * (1.0 + g),
            "bsf": (self.D / (2.0 * self.d)) * fr * (1.0 - g * g),
        }

    def with_(self, **changes) -> "Bearing":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return asdict(self)


def _cat(name, n, d_mm, D_mm, fi, fo, pd_um, source, ball_mass=None):
    d = d_mm * 1e-3
    return Bearing(name=name, n_balls=n, d=d, D=D_mm * 1e-3, r_i=fi * d, r_o=fo * d,
                   clearance=pd_um * 1e-6, ball_mass=ball_mass, source=source)


_PRESETS = {
    "shah2019": Bearing(
        name="shah2019", n_balls=8, d=10.36e-3, D=45.6e-3, r_i=5.38e-3, r_o=5.48e-3,
        clearance=10e-6, ball_mass=4.49e-3,
        source="Shah & Patel, Measurement 137 (2019), Table 1 (SKF BB1B420206); contact diameters "
               "D -/+ d per MODEL.md §1; E = 2.08e11 Pa, nu = 0.3 assumed (not in the paper)"),
    # SKF catalogue gives N_b, d, D only. Groove conformities 0.52 (inner) / 0.53 (outer) are the
    # usual deep-groove values (Harris & Kotzalas, Rolling Bearing Analysis, 5th ed., §2.3);
    # clearance 12 um diametral is the middle of the CN radial-clearance group for a 25 mm bore
    # (ISO 5753-1: 5 ... 20 um); ball mass is a solid 52100 steel sphere.
    "skf6205": _cat("skf6205", 9, 7.94, 39.04, 0.52, 0.53, 12.0,
                    "SKF 6205-2RS: N_b, d, D from the catalogue (CWRU drive end); f_i = 0.52, "
                    "f_o = 0.53 (Harris) and P_d = 12 um (ISO 5753 CN) assumed; steel ball mass"),
    "skf6203": _cat("skf6203", 8, 6.746, 28.50, 0.52, 0.53, 10.0,
                    "SKF 6203-2RS: N_b, d, D from the catalogue (CWRU fan end); f_i = 0.52, "
                    "f_o = 0.53 (Harris) and P_d = 10 um (ISO 5753 CN, 17 mm bore) assumed; "
                    "steel ball mass"),
}


def preset_names() -> list[str]:
    """Names of the bearing presets."""
    return sorted(_PRESETS)


def preset(name: str) -> Bearing:
    """A bearing preset by name: ``shah2019`` (default), ``skf6205``, ``skf6203``."""
    if not isinstance(name, str):
        raise TypeError(f"bearing preset must be a str, got {type(name).__name__}")
    key = name.lower().replace("-", "").replace("_", "").replace("2rs", "")
    for k, v in _PRESETS.items():
        if k.replace("_", "") == key:
            return v
    raise ValueError(f"bearing: unknown preset {name!r}; accepted: {', '.join(preset_names())}")
