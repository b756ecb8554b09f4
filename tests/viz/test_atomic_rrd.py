"""A Rerun recording is written atomically: a temporary .rrd next to the target, renamed onto
it when the run finishes; an interrupted run leaves the old file (or none) and no temporary."""
import os
import signal
import threading

import pytest

from bearing_cy import Scenario
from solvers import simulate


@pytest.fixture(autouse=True)
def _sigint_raises(sigint_raises):
    """Every test here sends SIGINT (tests/conftest.py)."""


def test_interrupted_streaming_run_leaves_the_old_recording(tmp_path):
    from viz import RerunObserver
    p = tmp_path / "run.rrd"
    simulate(Scenario(), duration=0.01, settle=0.0, observer=RerunObserver(p))
    old = p.read_bytes()
    assert len(old) > 0 and os.listdir(tmp_path) == ["run.rrd"]
    main = threading.main_thread().ident
    th = threading.Timer(0.5, signal.pthread_kill, (main, signal.SIGINT))
    th.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            simulate(Scenario(), duration=100.0, settle=0.0, output_rate=2e3,
                     observer=RerunObserver(p, spectra=False), progress=False)
    finally:
        th.cancel()
        th.join()
    assert p.read_bytes() == old and os.listdir(tmp_path) == ["run.rrd"]


def test_context_manager_drops_the_file_on_error(tmp_path):
    from viz import RerunObserver
    p = tmp_path / "x.rrd"
    with pytest.raises(RuntimeError):
        with RerunObserver(p) as obs:
            obs.start(Scenario(), 8)
            assert len(os.listdir(tmp_path)) == 1 and not p.exists()    # only the temporary
            raise RuntimeError("boom")
    assert os.listdir(tmp_path) == []
