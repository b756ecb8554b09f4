"""Fixtures of the viz tests.

Rerun collects anonymous usage analytics by default, in the SDK as well as in the viewer. These
tests never touch the user's setting: for the whole session XDG_CONFIG_HOME and XDG_DATA_HOME
point at a temporary folder (rerun's config and any pending analytics event land there), and
analytics are disabled in that private config. rerun is imported inside fixtures and tests only,
after this fixture has run.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the _chromium helper


@pytest.fixture(scope="session", autouse=True)
def private_rerun_home(tmp_path_factory):
    base = tmp_path_factory.mktemp("xdg")
    names = ("XDG_CONFIG_HOME", "XDG_DATA_HOME")
    old = {k: os.environ.get(k) for k in names}
    for k, sub in zip(names, ("config", "data")):
        (base / sub).mkdir()
        os.environ[k] = str(base / sub)
    exe = _rerun_exe()
    if exe:
        subprocess.run([exe, "analytics", "disable"], capture_output=True, timeout=60,
                       stdin=subprocess.DEVNULL)
    yield base
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _rerun_exe():
    p = Path(sys.executable).parent / "rerun"
    return str(p) if p.is_file() else shutil.which("rerun")


@pytest.fixture(scope="session")
def rr(private_rerun_home):
    return pytest.importorskip("rerun")


@pytest.fixture(scope="session")
def result():
    from solvers import simulate
    return simulate(solver="rk4", duration=0.1, settle=0.05, output_rate=20000.0)


@pytest.fixture(scope="session")
def rrd_path(rr, result, tmp_path_factory):
    import viz
    return viz.write_rrd(result, tmp_path_factory.mktemp("rrd") / "default.rrd")


@pytest.fixture(scope="session")
def store(rr, rrd_path):
    return rr.chunk.RrdReader(rrd_path).stream().collect()
