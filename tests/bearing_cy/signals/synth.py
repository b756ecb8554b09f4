"""Synthetic bearing records whose truth is known (independent of bearing_cy's code).

An impulse train at the fault's repetition rate rings a damped structural resonance; each
impact time carries a random jitter (1-2 % of the period, as rolling elements slip); inner-race
impacts are amplitude-modulated at the shaft speed, ball impacts at the cage speed (the
load zone); Gaussian noise and a strong discrete gear-mesh tone are the masks. SNR is the
power of the bearing signal over the power of the noise, dB, over the whole record.
"""
from __future__ import annotations

import math

import numpy as np

# SKF 6205 (CWRU drive end) at 1797 rpm, by hand from the catalogue geometry:
# d = 7.94 mm, D = 39.04 mm, N_b = 9, contact angle 0: gamma = d / D = 0.20338
FR = 1797.0 / 60.0
_G = 7.94 / 39.04
FREQS = {"fr": FR, "ftf": 0.5 * FR * (1 - _G), "bpfo": 4.5 * FR * (1 - _G),
         "bpfi": 4.5 * FR * (1 + _G), "bsf": 39.04 / (2 * 7.94) * FR * (1 - _G ** 2)}

FS = 12000.0
F_RES = 3000.0       # Hz, the resonance the impacts ring
ZETA = 0.05          # its damping ratio
GEAR_HZ = 27 * FR    # a 27-tooth gear on the shaft: mesh 808.65 Hz (and its 2nd harmonic)


def impulse_train(fault, duration=1.0, fs=FS, jitter=0.015, seed=0, f_res=F_RES, zeta=ZETA,
                  slip=0.0):
    """The noise-free bearing signal of a ``fault`` in outer, inner, ball, cage (unit peak
    impacts before modulation); ``slip``: the rolling elements lag by this fraction (the
    fault rate and the cage's modulation below nominal)."""
    rng = np.random.default_rng(seed)
    n = int(round(duration * fs))
    t = np.arange(n) / fs
    rate = {"outer": FREQS["bpfo"], "inner": FREQS["bpfi"], "ball": 2 * FREQS["bsf"],
            "cage": FREQS["ftf"]}[fault]
    if fault != "inner":
        rate *= 1.0 - slip               # the cage (and the balls) lag; the inner race turns
    else:                                # with the shaft: it passes the slipping balls faster
        rate = (FREQS["bpfi"] + slip * FREQS["bpfo"])
    ftf = FREQS["ftf"] * (1.0 - slip)
    T = 1.0 / rate
    tk = np.arange(0.0, duration, T)
    tk = tk + rng.normal(0.0, jitter * T, tk.size)
    amp = np.ones(tk.size)
    if fault == "inner":            # the defect turns through the load zone once a revolution
        amp = 1.0 + 0.8 * np.cos(2 * np.pi * FREQS["fr"] * tk)
    elif fault == "ball":           # the ball goes round with the cage; its two races alternate
        amp = (1.0 + 0.8 * np.cos(2 * np.pi * ftf * tk)) * np.where(
            np.arange(tk.size) % 2 == 0, 1.0, 0.6)
    sigma = zeta * 2 * np.pi * f_res
    wd = 2 * np.pi * f_res * math.sqrt(1 - zeta ** 2)
    span = int(10.0 / sigma * fs)
    x = np.zeros(n)
    for a, tq in zip(amp, tk):
        i0 = int(math.ceil(tq * fs))
        if i0 >= n or i0 < 0:
            continue
        s = t[i0:i0 + span] - tq
        x[i0:i0 + span] += a * np.exp(-sigma * s) * np.sin(wd * s)
    return x


def record(fault, snr_db, duration=1.0, fs=FS, seed=0, gear_db=None, jitter=0.015,
           ballpass_db=None, slip=0.0):
    """``impulse_train`` plus white Gaussian noise at ``snr_db``; ``gear_db``: a gear-mesh tone
    (and its 2nd harmonic at half the amplitude) whose power is ``gear_db`` above the bearing
    signal's; ``ballpass_db``: a healthy bearing's varying-compliance vibration, the lines at
    1 - 5 x BPFO (amplitudes 1 / k), ``ballpass_db`` above the bearing signal's power.
    ``fault="none"``: the masks alone, at the power an outer-race signal would have."""
    rng = np.random.default_rng(10_000 + seed)
    x = impulse_train("outer" if fault == "none" else fault, duration, fs, jitter, seed,
                      slip=slip)
    p = float(np.mean(x ** 2))
    if fault == "none":
        x = np.zeros_like(x)
    y = x + rng.normal(0.0, math.sqrt(p / 10 ** (snr_db / 10)), x.size)
    if gear_db is not None:
        t = np.arange(x.size) / fs
        a = math.sqrt(2 * p * 10 ** (gear_db / 10) / 1.25)
        y += a * np.sin(2 * np.pi * GEAR_HZ * t + 0.3) + 0.5 * a * np.sin(4 * np.pi * GEAR_HZ * t)
    if ballpass_db is not None:
        t = np.arange(x.size) / fs
        k = np.arange(1, 6)
        a = np.sqrt(2 * p * 10 ** (ballpass_db / 10) / np.sum(1.0 / k ** 2)) / k
        y += np.sum(a[:, None] * np.cos(2 * np.pi * np.outer(k, t) * FREQS["bpfo"]
                                        + 0.7 * k[:, None]), axis=0)
    return y
