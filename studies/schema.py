"""The sweep table's column types, fixed by name (not guessed from the values of one sweep).

Every row is validated before it is written, so a value of the wrong type is a bug, never a
reason to turn a whole column into strings: :func:`arrow_table` raises naming the column and
the value instead. :func:`check_table_schema` is what resuming checks: a Parquet table whose
columns have other types (written by an older version, or not a sweep table at all) is refused
with the columns named.

Types: ``string``, ``bool``, ``int64``, ``float64``. Rules, in order: the names of
:data:`TYPES`; ``rig.*`` and ``lubricant.*`` float64; ``amp_*`` float64; the solver counters
int64; anything else float64 for a number, string for text (a future column).
"""
from __future__ import annotations

import dataclasses
import json

from bearing_cy.scenario import Options

__all__ = ["TYPES", "column_type", "arrow_table", "check_table_schema", "check_row"]

_STR, _BOOL, _INT, _FLOAT = "string", "bool", "int64", "float64"
_KINDS = {str: _STR, bool: _BOOL, int: _INT, float: _FLOAT}     # an Options field's kind

TYPES = {
    # status
    "case_id": _STR, "ok": _BOOL, "status": _INT, "error_type": _STR, "message": _STR,
    "params_json": _STR,
    # scenario (studies.cases.scenario_columns)
    "bearing": _STR, "speed": _FLOAT, "rpm": _FLOAT, "load": _FLOAT, "load_kg": _FLOAT,
    "lubricated": _BOOL, "n_defects": _INT, "race": _STR, "width": _FLOAT, "width_mm": _FLOAT,
    "depth": _FLOAT, "depth_mm": _FLOAT, "angle": _FLOAT, "angle_deg": _FLOAT,
    "unbalance": _FLOAT, "ball": _INT,
    # every Options field, typed by its metadata (bearing_cy.scenario.option)
    **{f.name: _KINDS[f.metadata["kind"]] for f in dataclasses.fields(Options)},
    # run and solver options (solvers.options.OPTIONS); atol: JSON text (a scalar or an array)
    "solver": _STR, "duration": _FLOAT, "settle": _FLOAT, "output_rate": _FLOAT,
    "rtol": _FLOAT, "atol": _STR, "dt": _FLOAT, "method": _STR, "max_step": _FLOAT,
    "first_step": _FLOAT, "max_num_steps": _INT, "jacobian": _STR, "max_order": _INT,
    "linear_solver": _STR, "lsetup_frequency": _INT, "jac_eval_frequency": _INT,
    "dgmax_lsetup": _FLOAT, "fused_ops": _BOOL, "nonlinear_solver": _STR,
    "scenario_json": _STR, "options_json": _STR,
    # solver counters
    "wall_s": _FLOAT, "case_wall_s": _FLOAT, "worker": _STR,
    # metrics (studies.metrics)
    "fault": _STR, "fault_hz": _FLOAT, "shaft_hz": _FLOAT, "amp_shaft_mm_s": _FLOAT,
    "velocity_rms_mm_s": _FLOAT, "velocity_peak_mm_s": _FLOAT, "velocity_kurtosis": _FLOAT,
    "velocity_crest": _FLOAT, "accel_rms_m_s2": _FLOAT, "accel_peak_m_s2": _FLOAT,
    "accel_kurtosis": _FLOAT, "accel_crest": _FLOAT, "jitter": _FLOAT,
}
_COUNTERS = {"steps", "rhs_evals", "jac_evals", "root_evals", "events", "err_test_fails",
             "newton_fails", "newton_iters", "lin_setups", "reinits", "restarts"}


def column_type(name, value=None):
    """The type of column ``name`` (the module's rules; ``value`` only for unknown names)."""
    if name in TYPES:
        return TYPES[name]
    if name.startswith(("rig.", "lubricant.", "amp_")):
        return _FLOAT
    if name in _COUNTERS:
        return _INT
    if isinstance(value, bool):
        return _BOOL
    if isinstance(value, (int, float)):
        return _FLOAT
    return _STR


def _coerce(name, kind, v):
    """``v`` as a value of ``kind``; ValueError naming the column for a value of another type."""
    if v is None:
        return None
    if kind == _STR:
        if isinstance(v, str):
            return v
        if name in ("atol",) and isinstance(v, (int, float, list)):
            return json.dumps(v)
    elif kind == _BOOL:
        if isinstance(v, bool):
            return v
    elif kind == _INT:
        if isinstance(v, int) and not isinstance(v, bool):
            return v
        if isinstance(v, float) and v.is_integer():
            return int(v)
    elif kind == _FLOAT:
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return float(v)
    raise ValueError(f"column {name!r} is {kind}, got {v!r} ({type(v).__name__})")


def check_row(row, where="row"):
    """Every value of ``row`` fits its column's type (ValueError naming it otherwise); returns
    the row with ints in float columns made floats."""
    if not isinstance(row, dict) or not isinstance(row.get("case_id"), str):
        raise ValueError(f"{where} is not a row of a bearing-cy sweep table (no case_id)")
    out = {}
    for k, v in row.items():
        try:
            out[k] = _coerce(k, column_type(k, v), v)
        except ValueError as e:
            raise ValueError(f"{where}: {e}") from None
    return out


def arrow_table(rows, order):
    """A pyarrow Table of ``rows`` with the columns ``order`` in their fixed types."""
    import pyarrow as pa
    pa_type = {_STR: pa.string(), _BOOL: pa.bool_(), _INT: pa.int64(), _FLOAT: pa.float64()}
    cols = {}
    for k in order:
        sample = next((r[k] for r in rows if r.get(k) is not None), None)
        kind = column_type(k, sample)
        vals = [_coerce(k, kind, r.get(k)) for r in rows]
        cols[k] = pa.array(vals, type=pa_type[kind])
    if not cols:
        return pa.table({"case_id": pa.array([], pa.string())})
    return pa.table(cols)


def check_table_schema(schema, where):
    """Refuse a Parquet schema that is not a sweep table's, or whose columns have other types
    than :func:`column_type` gives (ValueError naming them)."""
    import pyarrow as pa
    names = list(schema.names)
    if "case_id" not in names:
        raise ValueError(f"{where} is not a bearing-cy sweep table (no case_id column; columns "
                         f"{', '.join(names[:6])}{', ...' if len(names) > 6 else ''}); give "
                         f"another --out")
    want = {_STR: (pa.types.is_string, pa.types.is_large_string), _BOOL: (pa.types.is_boolean,),
            _INT: (pa.types.is_integer,), _FLOAT: (pa.types.is_floating,)}
    bad = []
    for f in schema:
        kind = column_type(f.name)
        if f.name not in TYPES and not f.name.startswith(("rig.", "lubricant.", "amp_")) \
                and f.name not in _COUNTERS:
            continue                       # a column this version does not type
        if pa.types.is_null(f.type):
            continue                       # all null so far: any type
        if not any(test(f.type) for test in want[kind]):
            bad.append(f"{f.name} is {f.type}, expected {kind}")
    if bad:
        raise ValueError(f"{where}: column types differ from the sweep table's ({'; '.join(bad)});"
                         f" it was written by an older bearing-cy or by something else. Give "
                         f"another --out (the old table is left as it is)")
