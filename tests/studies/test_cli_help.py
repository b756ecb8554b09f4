"""The help texts say what the code does: every default stated is the one used, the
subcommand list is the parser's, one record length (4.096 s: 4096 samples at 1 kHz)."""
import argparse
import inspect
import re

import pytest

import studies.cli as cli
from bearing_cy import Scenario
from solvers import simulate
from solvers.options import DEFAULT_RTOL, DRY_RK4_DT, LUBRICATED_RK4_DT


def _subparsers():
    ap = cli.build_parser()
    sub = next(x for x in ap._actions if isinstance(x, argparse._SubParsersAction))
    return ap, sub.choices


def _help(parser, dest):
    """The rendered help text of the option ``dest`` (argparse's %(default)s expanded)."""
    action = next(a for a in parser._actions if a.dest == dest and a.option_strings)
    return parser._get_formatter()._expand_help(action)


def test_the_subcommand_list_is_the_parsers():
    ap, subs = _subparsers()
    line = cli.__doc__.splitlines()[0]
    listed = re.search(r"``bearing-cy ([a-z |]+)``", line).group(1).split(" | ")
    assert listed == list(subs)
    assert ap.description == line
    assert set(subs) >= {"describe", "simulate", "analyze", "sweep", "reproduce", "view"}


def test_every_stated_default_is_the_one_used():
    _, subs = _subparsers()
    checked = 0
    for name, p in subs.items():
        for a in p._actions:
            if not a.option_strings or a.help is None or a.default in (None, False, True):
                continue
            if isinstance(a.default, (list, tuple)) or a.dest == "help":
                continue
            text = _help(p, a.dest)
            if "default" not in text:
                continue
            shown = f"{a.default:g}" if isinstance(a.default, float) else str(a.default)
            assert f"default {shown}" in text, (name, a.dest, text)
            checked += 1
    assert checked >= 20


def test_the_defaults_are_the_librarys():
    ap, subs = _subparsers()
    a = ap.parse_args(["simulate"])
    sig = inspect.signature(simulate).parameters
    for k in ("solver", "duration", "settle", "output_rate"):
        assert getattr(a, k) == sig[k].default, k
    # the scenario flags' defaults build the library's default Scenario
    assert cli.scenario_from_args(a) == Scenario()
    assert cli.scenario_from_args(ap.parse_args(["sweep"])) == Scenario()


@pytest.mark.parametrize("cmd", ["simulate", "sweep"])
def test_defaults_given_elsewhere_are_stated_from_there(cmd):
    _, subs = _subparsers()
    p = subs[cmd]
    assert f"default {DEFAULT_RTOL:g}" in _help(p, "rtol")
    assert f"{DRY_RK4_DT:g} dry, {LUBRICATED_RK4_DT:g}" in _help(p, "dt")
    assert "default 22)" in _help(p, "load_kg")
    assert "default 1)" in _help(p, "duration") or "default 1;" in _help(p, "duration")
    assert "default 0.2)" in _help(p, "settle")


def test_one_record_length_everywhere():
    from studies.shah2019.report import DURATION_S
    assert cli.RECORD_S == 4.096
    _, subs = _subparsers()
    texts = [_help(p, a.dest) for p in subs.values() for a in p._actions
             if a.option_strings and a.help]
    assert any("4.096 gives the paper's record of 4096 samples" in t for t in texts)
    assert any(f"default {DURATION_S['full']:g}: the paper's record of 4.096 s" in t
               for t in texts)
    for t in texts:        # no other record length (the old help said 4.1 and 4.2)
        assert not re.search(r"\b4\.1\b", t), t
    with open(cli.__file__.replace("studies/cli.py", "README.md")) as fh:
        readme = fh.read()
    assert "4.096 s" in readme and not re.search(r"\b4\.1 s\b", readme)
