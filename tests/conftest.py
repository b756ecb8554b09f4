"""Shared fixtures. Tests mirror the packages: tests/bearing_cy, tests/solvers, tests/viz,
tests/studies.

Every test runs in its own temporary folder (:func:`_in_tmp_folder`), and the session fails if
the repository tree changed while it ran (:func:`_repository_unchanged`): a test cannot litter
the checkout. Child processes import this checkout (PYTHONPATH), whatever their folder.
"""
import os
import shutil
import signal
import stat
import subprocess
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)
# tests run in temporary folders: children (python -m studies.cli, workers) must still import
# this checkout, not whatever else is installed
os.environ["PYTHONPATH"] = os.pathsep.join(
    [ROOT] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and p != ROOT])


def _git_status():
    """``git status --porcelain`` of the checkout (untracked files included), or None when this
    is not a git checkout (an unpacked sdist, no git)."""
    if shutil.which("git") is None:
        return None
    try:
        p = subprocess.run(["git", "-C", ROOT, "status", "--porcelain", "--untracked-files=all"],
                           capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return None
    return p.stdout if p.returncode == 0 else None


@pytest.fixture(autouse=True, scope="session")
def _repository_unchanged():
    """Fail the session if the repository tree changed during it (files written into the
    checkout, e.g. by a test that ran in it, or an old ``Result.save`` that turned a BytesIO
    into a file name)."""
    before = _git_status()
    yield
    after = _git_status()
    if before is not None and after is not None and after != before:
        new = sorted(set(after.splitlines()) - set(before.splitlines()))
        gone = sorted(set(before.splitlines()) - set(after.splitlines()))
        pytest.fail(f"the test session changed the repository tree: new or changed {new}, "
                    f"no longer so {gone}", pytrace=False)


@pytest.fixture(autouse=True)
def _in_tmp_folder(tmp_path, monkeypatch):
    """Run every test in its own temporary folder: relative paths land there, never in the
    checkout."""
    monkeypatch.chdir(tmp_path)
    yield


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


def char_device(path, minor):
    """A private character device (1, minor) at path: 3 a null device, 7 a full one (ENOSPC).
    Skips the test without the privilege to mknod."""
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, minor))
    except PermissionError:
        pytest.skip("mknod needs privileges here")
    return path


def energy(Y, p, t, theta=None):
    """Total mechanical energy of the undamped model, J (independent numpy implementation of
    MODEL.md §9: kinetic + shaft spring + Hertz strain (2/5) K delta^5/2 + load and gravity
    potentials). ``theta`` (m, nb): the ball angles (default the paper's theta0 + omega_c t +
    2 pi i / nb; with slip give them, MODEL.md D13)."""
    nb = p["nb"]
    Xs, Xh, q = Y[:, 0], Y[:, 1], Y[:, 2:2 + nb]
    Vs, Vh, v = Y[:, 2 + nb], Y[:, 3 + nb], Y[:, 4 + nb:]
    th = (p["theta0"] + p["omega_c"] * t[:, None] + 2 * np.pi * np.arange(nb) / nb
          if theta is None else theta)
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
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def hamrock_dowson_central(scenario, race, Q):
    """Hamrock & Dowson's (1977) central film thickness h_c (m) of one contact at load Q (N),
    computed by hand from the scenario's geometry and lubricant (MODEL.md §3, §5; contact angle
    0): H_c = h_c / R_x = 2.69 U^0.67 G^0.53 W^-0.067 (1 - 0.61 exp(-0.73 k)), U = eta0 u /
    (E' R_x), G = alpha E', W = Q / (E' R_x^2), k = 1.0339 (R_y / R_x)^0.636, u = (D^2 - d^2)
    omega_s / (4 D). Independent of bearing_cy.lubrication."""
    b, lub = scenario.bearing, scenario.lubricant
    d, D = b.d, b.D
    Rx = d * (D - d) / (2 * D) if race == "inner" else d * (D + d) / (2 * D)
    r = b.r_i if race == "inner" else b.r_o
    Ry = r * d / (2 * r - d)
    E = b.e_prime
    u = (D ** 2 - d ** 2) * scenario.speed / (4 * D)
    U = lub.eta0 * u / (E * Rx)
    Gp = lub.alpha_p * E
    W = np.asarray(Q, dtype=float) / (E * Rx ** 2)
    k = 1.0339 * (Ry / Rx) ** 0.636
    return Rx * 2.69 * U ** 0.67 * Gp ** 0.53 * W ** -0.067 * (1 - 0.61 * np.exp(-0.73 * k))
