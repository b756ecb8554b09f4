"""bearing_cy: vibration of dry and lubricated deep-groove ball bearings with local race defects.

The model is Shah & Patel, Measurement 137 (2019), as cleaned up in docs/model.md. SI units.

>>> from bearing_cy import Scenario, Defect
>>> s = Scenario(defects=(Defect("inner", width=1.0e-3),))
>>> round(s.bearing.frequencies(s.speed)["bpfi"], 2)     # kinematic
122.72
>>> round(s.frequencies()["bpfi"], 2)     # the model's, with the cage's mean slip (D13)
122.95
"""
from .defects import Defect
from .geometry import Bearing, preset, preset_names
from .scenario import Lubricant, Options, Rig, Scenario
from .units import G
from . import rigs  # noqa: E402  (registers the rig presets of Scenario.from_units(rig=...))

__version__ = "0.1.0"
__all__ = ["Bearing", "Defect", "Lubricant", "Options", "Rig", "Scenario", "preset",
           "preset_names", "G"]
