"""One case vocabulary for the command line, the TOML sweeps and the reproduction, and one
Scenario builder.

A *case* is a flat dict of parameters laid over a base :class:`~bearing_cy.scenario.Scenario`.
Parameter names (SI unless the name says otherwise):

============================  =================================================================
scenario                      ``bearing`` (preset name), ``speed`` (rad/s), ``load`` (N),
                              ``lubricated``, ``unbalance`` (kg m), ``unbalance_phase`` (rad),
                              ``theta0`` (rad)
first defect                  ``race`` ("outer", "inner" or "none": healthy; alias
                              ``defect``, the command line's ``--defect``), ``width`` (m),
                              ``depth`` (m), ``angle`` (rad)
modelling options             every field of :class:`~bearing_cy.scenario.Options` by its name
                              (``housing``, ``weights``, ``dry_damping``, ...; also as
                              ``options.X``)
rig, lubricant                ``rig.K_s``, ``rig.M_h``, ... ``lubricant.eta0``, ... (SI)
run                           ``solver``, ``duration`` (s), ``settle`` (s), ``output_rate`` (Hz)
solver options                every option of :data:`solvers.options.OPTIONS` (``rtol``,
                              ``atol``, ``dt`` (s), ``method``, ``max_step`` (s), ...,
                              ``lsetup_frequency``, ``fused_ops``)
CLI-unit aliases              ``rpm``, ``speed_rad_s``, ``load_kg``, ``load_n``, ``width_mm``, ``depth_mm``,
                              ``angle_deg``, ``unbalance_gmm`` (:data:`bearing_cy.units.ALIASES`)
============================  =================================================================

The *case id* is the first 16 hex digits of the SHA-256 of the canonical case: the complete
scenario (``Scenario.to_dict()``), the run and solver options given and the metric settings, as
sorted JSON. Two specs of the same physical case share an id.
"""
from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import math

import numpy as np

from bearing_cy.plumbing.validate import close_matches_hint
from bearing_cy.scenario import DEFECT_FIELDS, Lubricant, Options, Rig, Scenario, flat_si
from bearing_cy.units import ALIASES, G, rpm_of
from solvers import resolve_output_rate
from solvers.api import simulate
from solvers.options import option_names

SCENARIO_FIELDS = ("bearing", "speed", "load", "lubricated", "unbalance", "unbalance_phase",
                   "theta0")
OPTION_FIELDS = tuple(f.name for f in dataclasses.fields(Options))   # the one definition
RUN_FIELDS = ("solver", "duration", "settle", "output_rate")
SOLVER_OPTION_FIELDS = option_names()        # every solver's, from the one options table
#: a case's SI speed and load go to Scenario.from_units by their unit-carrying names
SI_NAMED = {"speed": "speed_rad_s", "load": "load_n"}


def _run_defaults():
    """The run fields' defaults: those of :func:`solvers.simulate` (stated once there)."""
    sig = inspect.signature(simulate).parameters
    return {k: sig[k].default for k in RUN_FIELDS}


RUN_DEFAULTS = _run_defaults()


def _sub_fields(prefix):
    cls = {"rig": Rig, "lubricant": Lubricant, "options": Options}[prefix]
    return tuple(f.name for f in dataclasses.fields(cls))


def accepted_names():
    """Every parameter name a case may use."""
    return (SCENARIO_FIELDS + DEFECT_FIELDS + ("defect",) + OPTION_FIELDS + RUN_FIELDS
            + SOLVER_OPTION_FIELDS + tuple(ALIASES) + tuple(f"rig.{n}" for n in _sub_fields("rig"))
            + tuple(f"lubricant.{n}" for n in _sub_fields("lubricant"))
            + tuple(f"options.{n}" for n in _sub_fields("options")))


def _unknown(name, _accepted):
    names = accepted_names()
    # an unknown name is TypeError, as everywhere in the API (README, Errors)
    return (f"sweep parameter {name!r} is not known{close_matches_hint(name, names)} "
            f"Accepted: {', '.join(names)}")


def canonical_params(params):
    """A case's parameters with CLI-unit aliases converted to their SI names, checked: the
    scenario's by :func:`bearing_cy.scenario.flat_si` (the parser of
    :meth:`~bearing_cy.scenario.Scenario.from_units`), the run and solver options passed on.

    Examples
    --------
    >>> p = canonical_params({"rpm": 1500, "load_kg": 10, "race": "inner"})
    >>> round(p["speed"], 4), round(p["load"], 4), p["race"]
    (157.0796, 98.0665, 'inner')
    >>> canonical_params({"lsetup_frequency": 10})
    {'lsetup_frequency': 10}
    """
    try:
        si, _ = flat_si(dict(params), extra=RUN_FIELDS + SOLVER_OPTION_FIELDS + tuple(SI_NAMED),
                        unknown=_unknown)
    except ValueError as e:
        raise ValueError(f"sweep parameter {str(e).split(': ', 1)[-1]}") from None
    except TypeError as e:
        msg = str(e)
        raise TypeError(msg if msg.startswith("sweep parameter") else f"sweep parameter {msg}") \
            from None
    return si


def scenario_of(params, base=None):
    """The Scenario of a case: ``params`` (names of the module docstring) laid over ``base``
    (default ``Scenario()``). The case's names are checked here (run and solver options
    included); the Scenario is built by :meth:`bearing_cy.scenario.Scenario.from_units`, the
    one builder. Raises ValueError / TypeError for a bad value.

    Examples
    --------
    >>> s = scenario_of({"rpm": 1500, "load_kg": 12, "race": "inner", "width_mm": 0.3})
    >>> s.defects[0].race, round(s.defects[0].width, 6), round(s.load / 9.80665, 6)
    ('inner', 0.0003, 12.0)
    """
    return _scenario(canonical_params(params), base)


def _scenario(p, base):
    """The Scenario of the canonical parameters ``p``."""
    run = set(RUN_FIELDS) | set(SOLVER_OPTION_FIELDS)
    return Scenario.from_units(base, **{SI_NAMED.get(k, k): v for k, v in p.items()
                                        if k not in run})


def run_of(params):
    """The run and solver options of a case (``RUN_DEFAULTS`` where not given)."""
    return _run(canonical_params(params))


def _run(p):
    """The run and solver options of the canonical parameters ``p``."""
    run = dict(RUN_DEFAULTS)
    run.update({k: p[k] for k in RUN_FIELDS if k in p})
    run.update({k: p[k] for k in SOLVER_OPTION_FIELDS if k in p})
    return run


def build_case(params, base=None, canonical=None):
    """(Scenario, run options) of one case: ``params`` laid over ``base`` (``canonical``: the
    case's :func:`canonical_params`, when the caller has them already: a case is parsed once).
    An ``output_rate`` of "auto" (the default) is made the scenario's number here, so the
    case's id and its row hold the rate it runs at (:func:`solvers.resolve_output_rate`)."""
    p = canonical_params(params) if canonical is None else canonical
    s, run = _scenario(p, base), _run(p)
    run["output_rate"] = resolve_output_rate(s, run["output_rate"])
    return s, run


def jsonable(v):
    """A numpy value as plain Python (JSON, Parquet)."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    return v


def case_id(scenario, run, metrics=None):
    """Stable id of a case: 16 hex digits of the SHA-256 of its canonical JSON."""
    doc = {"scenario": scenario.to_dict(), "run": {k: jsonable(v) for k, v in run.items()},
           "metrics": metrics or {}}
    txt = json.dumps(doc, sort_keys=True, default=jsonable)
    return hashlib.sha256(txt.encode()).hexdigest()[:16]


def bad_case_id(params):
    """The id of a case whose parameters do not build (from the parameters as given)."""
    txt = json.dumps({"invalid": {k: jsonable(v) for k, v in params.items()}}, sort_keys=True,
                     default=repr)
    return hashlib.sha256(txt.encode()).hexdigest()[:16]


def scenario_columns(s):
    """The table's parameter columns of a scenario (SI, plus rpm / kg / mm / degrees)."""
    d = s.defects[0] if s.defects else None
    nan = float("nan")
    o = s.options
    return {"bearing": s.bearing.name, "speed": float(s.speed),
            "rpm": rpm_of(s.speed), "load": float(s.load),
            "load_kg": float(s.load) / G, "lubricated": bool(s.lubricated),
            "n_defects": len(s.defects), "race": d.race if d else "none",
            "width": float(d.width) if d else nan, "width_mm": float(d.width) * 1e3 if d else nan,
            "depth": float(d.depth) if d else nan, "depth_mm": float(d.depth) * 1e3 if d else nan,
            "angle": float(d.angle) if d else nan,
            "angle_deg": math.degrees(d.angle) if d else nan,
            "unbalance": float(s.unbalance),
            **{f.name: option_value(f, getattr(o, f.name)) for f in dataclasses.fields(o)},
            "ball": int(d.ball) if d is not None and d.race == "ball" else -1}


def option_value(f, v):
    """The table value of an Options field ``f`` (its metadata's kind; None is NaN)."""
    kind = f.metadata["kind"]
    if v is None:
        return float("nan") if kind is float else None
    return kind(v)


def param_columns(params, scenario, run, canonical=None):
    """A table row's parameter columns: the scenario's, the rig/lubricant fields given, the run
    (``canonical``: the case's :func:`canonical_params`, when the caller has them)."""
    row = scenario_columns(scenario)
    for k, v in (canonical_params(params) if canonical is None else canonical).items():
        if k.startswith(("rig.", "lubricant.")):
            row[k] = float(v)
    for k, v in run.items():
        if k == "atol" and not np.isscalar(v):
            v = json.dumps(jsonable(v))
        row[k] = float(v) if k in ("duration", "settle", "output_rate") else jsonable(v)
    return row
