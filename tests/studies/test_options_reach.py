"""Every Options field is defined once (its dataclass field and metadata) and reaches the
command line, the sweep table (typed) and ``describe --json``: a field added to Options without
its metadata, or missing from one of them, fails here."""
import argparse
import dataclasses
import json

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from bearing_cy.scenario import Options, Scenario
from studies import cases, schema
from studies.cli import build_parser, main, scenario_from_args

FIELDS = dataclasses.fields(Options)
PA_TYPES = {"string": pa.string(), "bool": pa.bool_(), "int64": pa.int64(),
            "float64": pa.float64()}


def _other_value(f):
    """A valid value of field ``f`` that is not its default."""
    m = f.metadata
    if m["choices"]:
        return next(c for c in m["choices"] if c != f.default)
    return {bool: not f.default, int: 7, float: 0.03 if f.default is None else f.default / 2}[
        m["kind"]]


def test_every_field_has_its_metadata():
    for f in FIELDS:
        m = f.metadata
        assert m.get("kind") in (str, bool, int, float), f.name
        assert m.get("help"), f.name
        if m["kind"] is str:
            assert m["choices"] and f.default in m["choices"], f.name


def test_every_field_has_a_typed_sweep_column():
    kinds = {str: "string", bool: "bool", int: "int64", float: "float64"}
    row = cases.scenario_columns(Scenario())
    assert cases.OPTION_FIELDS == tuple(f.name for f in FIELDS)
    for f in FIELDS:
        assert schema.TYPES.get(f.name) == kinds[f.metadata["kind"]], f.name
        assert f.name in row, f.name


@pytest.mark.parametrize("cmd", ["describe", "simulate", "sweep"])
def test_every_field_has_a_cli_flag_that_reaches_the_scenario(cmd):
    ap = build_parser()
    sub = next(x for x in ap._actions if isinstance(x, argparse._SubParsersAction))
    dests = {a.dest: a for a in sub.choices[cmd]._actions if a.option_strings}
    for f in FIELDS:
        assert f.name in dests, (cmd, f.name)
        v = _other_value(f)
        flag = dests[f.name].option_strings[0]
        argv = ([flag] if v is True else [f"--no-{flag[2:]}"] if v is False else [flag, str(v)])
        if f.name == "zeta":
            argv += ["--rig-damping", "modal"]
        if f.name == "dry_damping_value":
            argv += ["--dry-damping", "sqrt"]
        s = scenario_from_args(ap.parse_args([cmd, *argv]))
        assert getattr(s.options, f.name) == v, (cmd, f.name, argv)


def test_every_field_reaches_describe_json(capsys):
    assert main(["describe", "--json", "--hanger", "rigid", "--balls", "quasistatic"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d["options"]) == {f.name for f in FIELDS}
    assert (d["options"]["hanger"], d["options"]["balls"]) == ("rigid", "quasistatic")
    assert d["options"]["seed"] == Options().seed


def test_a_sweep_varying_hanger_and_rig_damping_writes_typed_columns(tmp_path):
    out = tmp_path / "sw"
    assert main(["sweep", "--vary", "hanger=force,rigid", "--vary", "rig_damping=paper,modal",
                 "--loads-kg", "22", "--widths-mm", "0.5", "--contacts", "dry", "--balls",
                 "quasistatic", "--duration", "0.02", "--settle", "0.01", "--workers", "1",
                 "--out", str(out), "--no-progress"]) == 0
    t = pq.read_table(out / "sweep.parquet")
    assert t.num_rows == 4
    for f in FIELDS:
        assert t.schema.field(f.name).type == PA_TYPES[schema.TYPES[f.name]], f.name
    rows = t.to_pylist()
    assert {(r["hanger"], r["rig_damping"]) for r in rows} == {
        ("force", "paper"), ("force", "modal"), ("rigid", "paper"), ("rigid", "modal")}
