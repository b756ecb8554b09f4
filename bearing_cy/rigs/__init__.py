"""Test rigs: presets of real machines (bearings, operating points, faults) and the path from a
bearing's force to the rig's accelerometers (MODEL.md D15).

``cwru``: the Case Western Reserve University bearing rig (:mod:`bearing_cy.rigs.cwru`).
"""
from ..scenario import RIG_PRESETS
from . import cwru
from .sensor import Background, Mode, SensorPath

RIGS = ("cwru",)
#: the names a rig preset takes in ``Scenario.from_units(rig=...)``
RIG_PARAMS = ("end", "hp", "fault", "size_in", "clock")


def rig_scenario(name, **params):
    """The base Scenario of rig ``name`` (``cwru``: :func:`bearing_cy.rigs.cwru.scenario`)."""
    if name not in RIGS:
        raise ValueError(f"rig = {name!r}: unknown rig preset; accepted: {', '.join(RIGS)}")
    return cwru.scenario(**params)


RIG_PRESETS["cwru"] = (cwru.scenario, RIG_PARAMS)

__all__ = ["Background", "Mode", "SensorPath", "RIGS", "RIG_PARAMS", "cwru", "rig_scenario"]
