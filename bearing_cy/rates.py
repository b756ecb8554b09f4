"""The output-rate floor: the slowest output rate whose samples do not alias.

The solvers' outputs are point samples of the continuous state, taken at ``output_rate``. A
component of the state at a frequency ``f`` above ``output_rate / 2`` is not lost: it reappears
at ``|f - k output_rate|``; once folded there, no filter can tell it from a real line. The
instrument (1 kHz by default) is computed from those samples through
:func:`bearing_cy.signals.spectra.decimate_to`, whose anti-alias filter only removes what is above the
*instrument's* Nyquist frequency in the samples it is given. Aliasing is therefore impossible
only if the samples themselves carry (next to) nothing above ``output_rate / 2``:

    output_rate >= 2 f_c

where ``f_c`` is the highest frequency the outputs carry. ``f_c`` comes from the model, not from
a trial run: the right-hand side is linearised at the static equilibrium the run starts from
(the kernel's Jacobian ``J``), and the transfer functions from a force on each ball to the
housing and shaft velocities, ``H(f) = C (2 pi i f - J)^-1 B``, are evaluated on a log grid.
Defect impacts are short (tens of microseconds), so their force spectrum is flat over the
frequencies that matter here, and the response the outputs carry has the shape of ``|H|``.
``f_c`` is the highest frequency at which ``|H|`` (of any ball, to housing or shaft) is still
``FLOOR_LEVEL`` = 0.2 % of its peak. The other two conditions are the instrument's: the rate is
at least the instrument's own (``decimate_to`` only downsamples) and at least twice the highest
fault frequency the spectra are labelled with (``solvers.api.highest_fault_frequency``).

Measured with RK4 at 1 us (every rate then samples the same trajectory, so the difference is
aliasing alone): the relative L2 difference of the 1 kHz amplitude spectrum against the one from
200 kHz samples, 1 s after 0.2 s settling.

==================  =======  =======  =======  =======  ========
case                5 kHz    8 kHz    10 kHz   20 kHz   floor
==================  =======  =======  =======  =======  ========
default (1500 rpm)  5.2 %    1.5 %    0.53 %   0.14 %   12.9 kHz
skf6205             7.4 %    2.4 %    1.7 %    0.31 %   14.8 kHz
lubricated          3.1 %    0.98 %   0.19 %   0.07 %   15.3 kHz
300 rpm             -        0.38 %   0.14 %   0.03 %   22.7 kHz
grounded housing    14000 %  13000 %  9000 %   4800 %   255 kHz
==================  =======  =======  =======  =======  ========

The level 0.2 % keeps the spectrum within 1 % of the 20 kHz one from the floor up on the hanging
cases (``tests/solvers/test_output_rate_floor.py``; 0.3 % put skf6205 at 0.99 %, 1 % let 5 kHz
through on the default case). The flat-force assumption is conservative at low speed, where the
impacts are gentler: at 300 rpm the floor asks for 22.7 kHz while 8 kHz is already within 0.4 %.
A grounded housing (the printed model) carries its contact ringing up to ~100 kHz: at the
default 20 kHz its 1 kHz spectrum is wrong by a factor of 48.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from .static import equilibrium

__all__ = ["FLOOR_LEVEL", "AUTO_RATES", "OutputRateFloor", "output_rate_floor", "auto_output_rate",
           "carried_frequency"]

#: relative level of |H| that counts as "carried" (see the module docstring)
FLOOR_LEVEL = 2e-3
_F_GRID = np.geomspace(1.0, 5e6, 3000)        # Hz: up to half the largest accepted rate
_RIGID = 2 * math.pi * 1.0                    # rad/s: slower modes are the rigid-body drift
#: the rates ``output_rate="auto"`` picks from, Hz: 20 kHz (the long-standing default) and round
#: multiples, each an integer multiple of a 1 kHz instrument (an exact decimation ratio)
AUTO_RATES = (20e3, 25e3, 40e3, 50e3, 80e3, 100e3, 200e3, 250e3, 400e3, 500e3, 1e6)


class OutputRateFloor(NamedTuple):
    """``floor`` (Hz) and why: ``f_carried`` (Hz, the highest frequency the outputs carry),
    ``f_fault`` (Hz, the highest labelled fault frequency), ``fs_instrument`` (Hz), and
    ``reason``, the condition that sets the floor."""

    floor: float
    f_carried: float
    f_fault: float
    fs_instrument: float
    reason: str


def carried_frequency(kernel, y0, t=0.0, level=FLOOR_LEVEL):
    """Highest frequency (Hz) at which a force on any ball still reaches the housing or shaft
    velocity at ``level`` of the peak response (linearised at ``y0``, time ``t``).

    Returns 0.0 when the linearisation has no elastic mode (no ball in contact).
    """
    n, nb = kernel.n, kernel.nb
    J = np.asarray(kernel.jac(float(t), np.asarray(y0, float))).reshape(n, n)
    if not np.all(np.isfinite(J)):
        return float("nan")
    lam, V = np.linalg.eig(J)
    elastic = np.abs(lam) > _RIGID
    if not elastic.any():
        return 0.0
    # the left factor of the modal expansion (pseudo-inverse: robust to a defective rigid-body
    # block, which is left out with its drift)
    W = np.linalg.pinv(V)[elastic]
    lam, V = lam[elastic], V[:, elastic]
    if getattr(kernel, "quasistatic", False):
        # the reduced model (no ball states): a force on a ball reaches the rings through its
        # contacts; the inputs are forces on the shaft and on the housing
        B = np.zeros((n, 2))
        B[2, 0] = 1.0 / kernel.spec.Ms
        B[3, 1] = 1.0 / kernel.spec.Mh
        outs = (3, 2)
    else:
        B = np.zeros((n, nb))
        B[4 + nb:4 + 2 * nb, :] = np.eye(nb)        # a force on ball i drives its velocity
        outs = (3 + nb, 2 + nb)
    WB = W @ B
    inv = 1.0 / (2j * math.pi * _F_GRID[:, None] - lam[None, :])
    f_c = 0.0
    for out in outs:                                # housing and shaft velocity
        H = np.abs(np.einsum("k,wk,kb->wb", V[out], inv, WB)).max(axis=1)
        peak = H.max()
        if not peak > 0:
            continue
        above = np.flatnonzero(H >= level * peak)
        f_c = max(f_c, float(_F_GRID[above[-1]]))
    return f_c


def output_rate_floor(scenario, fs_instrument=1000.0, *, kernel=None, y0=None):
    """The slowest alias-free output rate of a scenario (module docstring), Hz.

    Parameters
    ----------
    scenario : bearing_cy.scenario.Scenario
    fs_instrument : float
        The instrument's sample rate, Hz (the paper's: 1 kHz).
    kernel, y0 : optional
        The scenario's kernel and the state the run starts from (default: its static
        equilibrium), when the caller has them already.

    Returns
    -------
    OutputRateFloor

    Examples
    --------
    >>> from bearing_cy import Scenario
    >>> from bearing_cy.rates import output_rate_floor
    >>> fl = output_rate_floor(Scenario())
    >>> 10e3 < fl.floor < 20e3, fl.reason
    (True, 'carried')
    """
    f = scenario.frequencies()
    f_fault = 3.0 * max(f["bpfo"], f["bpfi"], 2.0 * f["bsf"]) + f["fr"]
    if kernel is None:
        kernel = scenario.kernel()
    if y0 is None:
        y0 = equilibrium(scenario, 0.0, kernel)
    f_c = carried_frequency(kernel, y0)
    if not math.isfinite(f_c):
        f_c = 0.0
    cands = {"carried": 2.0 * f_c, "fault": 2.0 * f_fault, "instrument": float(fs_instrument)}
    reason = max(cands, key=cands.get)
    return OutputRateFloor(cands[reason], f_c, f_fault, float(fs_instrument), reason)


def auto_output_rate(scenario, fs_instrument=1000.0, *, kernel=None, y0=None) -> float:
    """The output rate ``output_rate="auto"`` stands for, Hz: the first of :data:`AUTO_RATES`
    at or above the scenario's alias-free floor (:func:`output_rate_floor`).

    20 kHz for most hanging-housing cases; more where the outputs carry faster dynamics
    (without the centrifugal force, ``Options(centrifugal=False)``, the unloaded balls fly
    across the clearance and ring on their contacts: a lubricated 1.5 mm inner-race defect
    then needs 100 kHz; the grounded housing 400 kHz). Only rates the instrument can be decimated to
    from count (an integer ratio of at most 1000, :func:`bearing_cy.signals.spectra.decimation_factors`);
    a floor above them all (e.g. a shaft at 1e-6 rpm) gives the largest, and
    :func:`solvers.api.check_output_rate` then says why it is not enough.

    Examples
    --------
    >>> from bearing_cy import Scenario
    >>> auto_output_rate(Scenario())
    20000.0
    """
    fl = output_rate_floor(scenario, fs_instrument, kernel=kernel, y0=y0)
    ok = [r for r in AUTO_RATES if (r / fs_instrument).is_integer() and 1 <= r / fs_instrument <= 1000]
    if not ok:
        return float(AUTO_RATES[0])
    return float(next((r for r in ok if r >= fl.floor), ok[-1]))
