"""One run as a file: ``simulate --config run.toml`` and the ``run.toml`` that ``--out`` writes.

The file is a sweep case (:mod:`studies.cases`: the same names, the same units), either flat::

    rpm = 1500
    load_kg = 22
    race = "inner"
    width_mm = 0.5
    duration = 1.0

or as a sweep file of one case (``[base]`` and at most one ``[[case]]``, laid over it; a
``[grid]`` only if it makes one case). Dotted names are quoted (``"rig.K_s" = 1e7``), as in a
sweep file. The ``run.toml`` written next to a run's outputs holds the complete case that ran
(every scenario and option field, the run and the solver options given), so that
``bearing-cy simulate --config out/run.toml`` repeats it.

Also here: :func:`check_out_free`, the refusal of an ``--out`` folder that holds another run's
files.
"""
from __future__ import annotations

import dataclasses
import errno
import math
import os

from bearing_cy.units import GMM, MM, DEG
from .sweep import load_config
from bearing_cy.geometry import preset
from bearing_cy.scenario import Scenario
from .cases import OPTION_FIELDS, RUN_FIELDS, SOLVER_OPTION_FIELDS
from bearing_cy.plumbing.output import atomic_write, OutputExistsError

#: the files of a ``simulate --out`` folder (besides the figures, viz.figures.FIGURES)
RUN_OUTPUTS = ("summary.json", "signal.npz", "signal.csv", "result.npz", "run.toml")


def read_run_config(path):
    """The case parameters (a flat dict, names of :mod:`studies.cases`) of a run file.

    Raises ValueError naming the file: not TOML, unknown tables, or more than one case."""
    import tomllib
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"--config {path}: not a valid TOML file ({e})") from None
    tables = {k for k, v in doc.items() if isinstance(v, (dict, list)) and k in
              ("base", "grid", "case")}
    if not tables:
        nested = [k for k, v in doc.items() if isinstance(v, dict)]
        if nested:
            raise ValueError(f"--config {path}: table(s) {nested} are not a case's; give dotted "
                             f"names quoted (\"rig.K_s\" = 1e7) or a sweep file's [base] and "
                             f"one [[case]]")
        return dict(doc)
    cases = load_config(path)
    if len(cases) != 1:
        raise ValueError(f"--config {path}: makes {len(cases)} cases; simulate runs one (give "
                         f"[base] and at most one [[case]], or run it as a sweep: bearing-cy "
                         f"sweep --config {path})")
    return dict(cases[0])


def _num(x):
    """A float as TOML writes it back exactly (repr), 12 significant digits when that is the
    same number (0.5, not 0.49999999999999994)."""
    x = float(x)
    short = float(f"{x:.12g}")
    return short if short == x or abs(short - x) <= 4 * math.ulp(x) else x


def case_of_run(scenario, run):
    """The complete case (flat parameters, :mod:`studies.cases` names, unit-carrying names for
    speed and load) of a scenario and its run settings. Returns (params, notes): notes are
    what a case cannot hold (a second defect, a bearing that is not a preset)."""

    s, notes = scenario, []
    try:
        bearing_ok = preset(s.bearing.name) == s.bearing
    except (ValueError, TypeError, KeyError):
        bearing_ok = False
    p = {}
    if bearing_ok:
        p["bearing"] = s.bearing.name
    else:
        notes.append(f"the bearing {s.bearing.name!r} is not a preset: not in this file")
    p["speed_rad_s"] = float(s.speed)
    p["load_n"] = float(s.load)
    p["lubricated"] = bool(s.lubricated)
    if s.defects:
        d = s.defects[0]
        p.update(race=d.race, width_mm=_num(d.width / MM), depth_mm=_num(d.depth / MM),
                 angle_deg=_num(d.angle / DEG))
        for k, extra in enumerate(s.defects[1:], 1):
            notes.append(f"defect {k} ({extra!r}) is not in this file: a case holds one defect")
    else:
        p["race"] = "none"
    p["unbalance_gmm"] = _num(s.unbalance / GMM)
    base = Scenario()
    for name in ("unbalance_phase", "theta0"):
        if getattr(s, name) != getattr(base, name):
            p[name] = float(getattr(s, name))
    for f in dataclasses.fields(s.options):
        v = getattr(s.options, f.name)
        if v is None:
            continue
        key = f.name if f.name in OPTION_FIELDS else f"options.{f.name}"
        p[key] = v
    for sub in ("rig", "lubricant"):
        mine, dflt = getattr(s, sub), getattr(base, sub)
        for f in dataclasses.fields(mine):
            v = getattr(mine, f.name)
            if v != getattr(dflt, f.name):
                p[f"{sub}.{f.name}"] = v
    for k in RUN_FIELDS + tuple(SOLVER_OPTION_FIELDS):
        v = (run or {}).get(k)
        if v is not None:
            p[k] = v.tolist() if hasattr(v, "tolist") else v
    return p, notes


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return "nan" if v != v else ("inf" if v > 0 else "-inf")
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"run.toml: cannot write {v!r}")


def run_toml_text(params, notes=(), header=()):
    """The text of a run file: comment lines, then one ``name = value`` a line."""
    lines = [f"# {h}" for h in header]
    lines += [f"# note: {n}" for n in notes]
    for k, v in params.items():
        key = f'"{k}"' if "." in k else k
        lines.append(f"{key} = {_toml_value(v)}")
    return "\n".join(lines) + "\n"


def write_run_toml(path, scenario, run, provenance=None):
    """Write ``run.toml``: the case that ran, with a header saying what made it."""
    params, notes = case_of_run(scenario, run)
    pv = provenance or {}
    header = ["the run of these outputs, as a sweep case: repeat it with",
              "  bearing-cy simulate --config run.toml --out NEW_FOLDER",
              f"bearing_cy {pv.get('version', '?')}"
              + (f", git {pv['git_commit'][:12]}" if pv.get("git_commit") else "")
              + f", {pv.get('created_utc', '')}",
              f"command: {pv.get('command', '')}"]
    with atomic_write(path) as fh:
        fh.write(run_toml_text(params, notes, header))
    return params


def check_out_free(path, overwrite=False, flag="--out"):
    """Refuse an output folder that holds another run's files (``simulate --out``) unless
    ``overwrite``: OutputExistsError (exit 2) naming them; they would otherwise be replaced
    one by one, and a folder would mix two runs."""
    if overwrite or not path or not os.path.isdir(path):
        return
    try:
        from viz.figures import FIGURES, FORMATS
        figures = tuple(n.rsplit(".", 1)[0] + "." + x for n, _ in FIGURES for x in FORMATS)
    except ImportError:                 # matplotlib absent: the figures are not written either
        figures = ()
    names = set(RUN_OUTPUTS) | set(figures)
    found = sorted(e for e in os.listdir(path) if e in names)
    if found:
        raise OutputExistsError(
            errno.EEXIST, f"{flag} {path!r} holds another run's files ({', '.join(found[:4])}"
            f"{', ...' if len(found) > 4 else ''}); nothing was written. Give a new or empty "
            f"folder, or --overwrite to replace them", path)
