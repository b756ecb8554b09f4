"""Units: the one place where the units people use (rpm, kg, mm, degrees, g mm) meet SI.

The Python API is SI throughout (m, N, kg, s, rad/s). The command line, the sweep files and the
reproduction speak the units of the workshop; their names say the unit (``rpm``, ``load_kg``,
``width_mm`` ...) and :data:`ALIASES` converts each to its SI name.

Examples
--------
>>> from bearing_cy.units import G, to_si
>>> round(22 * G, 4)
215.7463
>>> name, v = to_si("rpm", 1500)
>>> name, round(v, 4)
('speed', 157.0796)
"""
from __future__ import annotations

import math

G = 9.80665                      # m/s^2, standard gravity: a load "in kg" is a hanging mass
RPM = 2.0 * math.pi / 60.0       # rad/s per rpm
MM = 1e-3                        # m per mm
DEG = math.pi / 180.0            # rad per degree
GMM = 1e-6                       # kg m per g mm (an unbalance m e)

# CLI-unit name -> (SI name, factor): value_SI = value * factor
ALIASES = {"rpm": ("speed", RPM), "speed_rad_s": ("speed", 1.0), "load_kg": ("load", G),
           "load_n": ("load", 1.0),
           "width_mm": ("width", MM), "depth_mm": ("depth", MM), "angle_deg": ("angle", DEG),
           "unbalance_gmm": ("unbalance", GMM)}

#: names without their unit that :meth:`bearing_cy.Scenario.from_units` refuses, with the names
#: that carry it (a load "22" is 22 N in SI but 22 kg on the command line)
UNIT_NAMES = {"speed": ("rpm", "speed_rad_s"), "load": ("load_kg", "load_n")}


def rpm_of(speed):
    """Shaft speed in rpm of ``speed`` in rad/s."""
    return float(speed) * 60 / (2 * math.pi)


def to_si(name, value):
    """``(SI name, SI value)`` of a CLI-unit parameter (:data:`ALIASES`); other names pass
    through unchanged. A non-number for an alias is a TypeError naming it."""
    if name not in ALIASES:
        return name, value
    si, factor = ALIASES[name]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{name} must be a number, got {value!r}")
    return si, float(value) * factor
