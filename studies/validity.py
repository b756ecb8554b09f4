"""Where the reduced model (``balls="quasistatic"``) stands in for the full one: the validity map.

The map (``validity_map.json`` beside this module, written by ``bench/validity.py --map``) holds,
for each case of the paper's grid (Shah & Patel 2019: 0/12/22/32 kg x healthy and 0.3/0.5/1/
1.5 mm outer and inner race x dry and lubricated, 1500 rpm, the current defaults), the largest
|relative error| of the reduced model against the full one over the 1x-3x fault lines and the
velocity RMS (docs/performance.md). :func:`note` turns it into the console's one-line warning
when the reduced model is asked for a case where the map says it is more than 1 % off.

A case between grid points takes the worst of the grid points around it (load and defect
width); a case outside the map's domain (another bearing, a speed more than 10 % from 1500 rpm,
a ball defect or several defects) gets no note: the map does not know it.

Examples
--------
>>> from bearing_cy import Scenario
>>> from bearing_cy.scenario import Options
>>> note(Scenario()) is None          # the full model: nothing to say
True
>>> n = note(Scenario(options=Options(balls="quasistatic")))
>>> n is None or n.startswith("note: --balls quasistatic")
True
"""
from __future__ import annotations

import json
import math
import os

from bearing_cy.units import G

MAP_PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "validity_map.json")
_cache = {}


def load_map(path=MAP_PATH):
    """The map as a dict (None when the file is missing)."""
    if path not in _cache:
        try:
            with open(path) as fh:
                _cache[path] = json.load(fh)
        except (OSError, ValueError):
            _cache[path] = None
    return _cache[path]


def _bracket(grid, x):
    """The grid values around x (one when x is on or beyond the grid's ends)."""
    g = sorted(grid)
    if x <= g[0]:
        return [g[0]]
    if x >= g[-1]:
        return [g[-1]]
    for a, b in zip(g, g[1:]):
        if math.isclose(x, a, rel_tol=1e-6, abs_tol=1e-9):
            return [a]
        if a < x < b:
            return [a, b]
    return [g[-1]]


def mapped_error(scenario, vmap=None):
    """(worst |error| %, the grid cases it comes from) of the reduced model near ``scenario``,
    or None when the map does not cover it."""
    m = vmap or load_map()
    if not m:
        return None
    b = scenario.bearing
    if getattr(b, "name", b) != m.get("bearing", "shah2019"):
        return None
    rpm = scenario.speed * 60.0 / (2.0 * math.pi)
    if abs(rpm - m.get("rpm", 1500.0)) > 0.1 * m.get("rpm", 1500.0):
        return None
    d = scenario.defects
    if len(d) > 1 or (d and d[0].race not in ("outer", "inner")):
        return None
    race, width_mm = ("none", 0.0) if not d else (d[0].race, d[0].width * 1e3)
    load_kg = scenario.load / G
    lub = bool(scenario.lubricated)
    cases = [c for c in m["cases"] if c["race"] == race and bool(c["lubricated"]) == lub]
    if not cases:
        return None
    widths = _bracket({c["width_mm"] for c in cases}, width_mm)
    loads = _bracket({c["load_kg"] for c in cases}, load_kg)
    near = [c for c in cases if c["width_mm"] in widths and c["load_kg"] in loads]
    if not near:
        return None
    worst = max(near, key=lambda c: c["worst_pct"])
    return worst["worst_pct"], near


def note(scenario, threshold_pct=None, vmap=None):
    """The console's one-line note when ``scenario`` asks for the reduced model where the map
    says it is more than ``threshold_pct`` (the map's, 1 %) off the full one; else None."""
    if getattr(scenario.options, "balls", "dynamic") != "quasistatic":
        return None
    m = vmap or load_map()
    got = mapped_error(scenario, m)
    if got is None:
        return None
    worst, near = got
    thr = m.get("threshold_pct", 1.0) if threshold_pct is None else threshold_pct
    if worst <= thr:
        return None
    c = max(near, key=lambda c: c["worst_pct"])
    where = ("healthy" if c["race"] == "none" else f"{c['race']} {c['width_mm']:g} mm") + \
        f", {c['load_kg']:g} kg, {'lubricated' if c['lubricated'] else 'dry'}"
    return (f"note: --balls quasistatic: near this case the reduced model is up to "
            f"{worst:.2g} % off the full model on the 1x-3x fault lines or the velocity RMS "
            f"(validity map, {where}; docs/performance.md): use --balls dynamic where that "
            f"matters")


def notes_for_cases(cases, base=None):
    """The distinct notes of a sweep's cases (params dicts on ``base``), for its console."""
    from .cases import scenario_of
    out = []
    for c in cases:
        try:
            n = note(scenario_of(c, base))
        except Exception:          # a bad case is the sweep's to report, not the note's
            n = None
        if n and n not in out:
            out.append(n)
    return out
