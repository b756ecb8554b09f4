"""Shared fixtures. Tests mirror the packages: tests/bearing_cy, tests/solvers, tests/viz."""
import os
import sys

import numpy as np
import signal

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)


@pytest.fixture(autouse=True, scope="session")
def _no_analytics(tmp_path_factory):
    # Rerun collects usage analytics by default: keep test runs out of the user's settings
    base = tmp_path_factory.mktemp("xdg")
    os.environ.setdefault("XDG_CONFIG_HOME", str(base / "config"))
    os.environ.setdefault("XDG_DATA_HOME", str(base / "data"))
    os.environ.setdefault("MPLBACKEND", "Agg")
    yield


@pytest.fixture(scope="session")
def default_scenario():
    from bearing_cy.scenario import Scenario
    return Scenario()


def energy(Y, p, t):
    """Total mechanical energy of the undamped model, J (independent numpy implementation of
    MODEL.md §9: kinetic + shaft spring + Hertz strain (2/5) K delta^5/2 + load and gravity
    potentials)."""
    nb = p["nb"]
    Xs, Xh, q = Y[:, 0], Y[:, 1], Y[:, 2:2 + nb]
    Vs, Vh, v = Y[:, 2 + nb], Y[:, 3 + nb], Y[:, 4 + nb:]
    th = p["theta0"] + p["omega_c"] * t[:, None] + 2 * np.pi * np.arange(nb) / nb
    c = np.cos(th)
    din = Xs[:, None] * c - q - 0.5 * p["Pd"] * (1 - c)
    dout = q - Xh[:, None] * c
    strain = np.sum(0.4 * p["K_in"] * np.clip(din, 0, None) ** 2.5
                    + 0.4 * p["K_out"] * np.clip(dout, 0, None) ** 2.5, axis=1)
    pot = (0.5 * p["Ks"] * Xs ** 2 + p["Fr"] * Xh + p["g_shaft"] * Xs
           + np.sum(p["g_ball"] * c * q - p["f_centrifugal"] * q, axis=1))
    kin = 0.5 * p["Ms"] * Vs ** 2 + 0.5 * p["Mh"] * Vh ** 2 + 0.5 * p["Mb"] * np.sum(v ** 2, axis=1)
    return kin + pot + strain, kin + strain + 0.5 * p["Ks"] * Xs ** 2


# Hypothesis profiles (tests/test_properties.py): "ci" (default) is bounded and deterministic;
# "long" is run by hand: HYPOTHESIS_PROFILE=long python -m pytest tests/test_properties.py
try:
    from datetime import timedelta

    from hypothesis import HealthCheck, settings

    settings.register_profile("ci", max_examples=24, deadline=timedelta(seconds=30),
                              derandomize=True, database=None, print_blob=True,
                              suppress_health_check=[HealthCheck.too_slow])
    settings.register_profile("long", max_examples=400, deadline=timedelta(seconds=120),
                              print_blob=True, suppress_health_check=[HealthCheck.too_slow])
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
except ImportError:        # hypothesis is a test dependency (scripts/install.sh)
    pass


@pytest.fixture
def sigint_raises():
    """SIGINT raises KeyboardInterrupt during the test even when the runner was started with
    SIGINT ignored (a background job of a non-interactive shell): interrupt_main and
    pthread_kill would otherwise do nothing and an interrupt test would run to its end."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)
