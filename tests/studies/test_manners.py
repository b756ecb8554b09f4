"""Notebook and command-line manners (issue 23): short reprs, named event codes, peaks as a
table, spectra that say their unit, units in describe --json, every option's default in its
help, a closed pipe that ends quietly, and the output rate said with its reason."""
import argparse
import json
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest

import studies.cli as cli
from bearing_cy import Scenario
from bearing_cy.rates import output_rate_floor
from solvers import simulate

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(scope="module")
def run():
    return simulate(Scenario.from_units(race="inner", width_mm=1.0), duration=0.3, settle=0.05)


def test_reprs_are_short(run):
    d = run.diagnose(fs=12000.0)
    for obj in (d, run, run.scenario, run.events, run.spectrum()):
        text = repr(obj)
        assert 0 < len(text.splitlines()) < 20, (type(obj).__name__, len(text.splitlines()))
        assert "array(" not in text
    assert repr(d).splitlines()[1].startswith(f"diagnosis: {d.fault}")


def test_event_table_names_race_and_kind(run):
    ev = run.events
    df = ev.to_pandas()
    assert str(df["race"].dtype) == "category" and str(df["kind"].dtype) == "category"
    # the names stand for the log's codes: 0 inner, 1 outer; -1 exit, 0 strike, +1 entry
    np.testing.assert_array_equal(df["race"].to_numpy(),
                                  np.where(ev.race == 0, "inner", "outer"))
    names = {-1: "exit", 0: "strike", 1: "entry"}
    assert list(df["kind"]) == [names[int(k)] for k in ev.kind]
    assert set(df["race"]) == {"inner"}                  # one inner-race defect
    assert (df["kind"] == "entry").sum() == (ev.kind == 1).sum() > 0


def test_peaks_as_frame_and_spectrum_unit(run):
    rows = run.peaks()
    assert rows                                   # an inner-race defect has its lines
    df = run.peaks(as_frame=True)
    assert list(df["label"]) == [r["label"] for r in rows]
    np.testing.assert_array_equal(df["freq_hz"].to_numpy(), [r["freq_hz"] for r in rows])
    assert df.attrs["units"]["amplitude"] == "mm/s 0-pk"
    sp = run.spectrum(fs=1000.0)
    f, A = sp                                              # still unpacks as a pair
    assert sp.unit == "mm/s" and sp.f is f and sp.amplitude is A
    # mm/s: 1e3 times the spectrum of the SI velocity (m/s) through the same instrument
    from bearing_cy.signals.spectra import amplitude_spectrum
    _, v = run.sensor("velocity", fs=1000.0)
    # (to rounding: the same FFT of a signal scaled before or after)
    np.testing.assert_allclose(A, amplitude_spectrum(v, 1000.0)[1] * 1e3, rtol=1e-9,
                               atol=1e-12 * A.max())
    back = pickle.loads(pickle.dumps(sp))
    assert back.unit == "mm/s" and np.array_equal(back[1], A)


def test_describe_json_has_units(capsys):
    assert cli.main(["describe", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    u = d["units"]
    assert u["frequencies"] == "Hz" and u["operating"]["applied_load"] == "N"
    assert u["operating"]["speed_rad_s"] == "rad/s" and u["static"]["q_max"] == "N"
    for section in ("bearing", "operating", "static", "defects"):
        assert set(u[section]) <= set(d[section] if section != "defects" else d["defects"][0])


def test_every_option_and_positional_says_its_default():
    ap = cli.build_parser()
    sub = next(x for x in ap._actions if isinstance(x, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        fmt = p._get_formatter()
        for a in p._actions:
            if a.dest == "help":
                continue
            assert a.help, (name, a.dest)
            text = fmt._expand_help(a)
            if not a.option_strings:
                assert "required" in text or a.choices, (name, a.dest, text)
            elif a.nargs != 0:
                assert "default" in text, (name, a.option_strings, text)


def test_a_closed_pipe_ends_quietly(tmp_path):
    env = {**os.environ, "PYTHONPATH": ROOT}
    p = subprocess.Popen([sys.executable, "-m", "studies.cli", "describe"], cwd=tmp_path,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    p.stdout.close()                       # the reader is gone before the first line
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) == 141
    assert "Traceback" not in err and "Broken pipe" not in err and err == ""


def test_the_console_says_the_output_rate_and_why(capsys):
    s = Scenario()
    fl = output_rate_floor(s, 1000.0)
    assert cli.main(["simulate", "--duration", "0.02", "--settle", "0.02", "--no-progress",
                     "--output-rate", "auto"]) == 0
    out = capsys.readouterr().out
    assert "output rate 20000 Hz (auto: the first round rate at or above the floor" in out
    assert f"floor of this scenario is {fl.floor:.4g} Hz" in out
    assert cli.main(["simulate", "--duration", "0.02", "--settle", "0.02", "--no-progress",
                     "--output-rate", "50000"]) == 0
    assert "output rate 50000 Hz (--output-rate;" in capsys.readouterr().out
