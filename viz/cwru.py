"""Figures of the CWRU validation: a measured record and its simulation side by side."""
from __future__ import annotations

import numpy as np
from bearing_cy.plumbing.output import atomic_path
from bearing_cy.signals.spectra import envelope_spectrum


def pair_png(rec, path, dpi=72):
    """Waveform (first 0.1 s), squared envelope spectrum (the kurtogram's band, up to 5 BPFI,
    the fault family's harmonics marked) and band energies of the measured record (left) and
    the simulated one (right). ``rec``: a record of :func:`studies.cwru.records_pair` with its
    ``_arrays``."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    arr = rec["_arrays"]
    fs, fq = arr["fs"], arr["freqs"]
    fam = {"outer": fq["bpfo"], "inner": fq["bpfi"], "ball": 2 * fq["bsf"]}.get(rec["fault"])
    fig, ax = plt.subplots(3, 2, figsize=(10, 7), squeeze=False)
    for j, side in enumerate(("measured", "simulated")):
        x, m = arr[side], rec.get(side)
        if x is None or m is None:
            for i in range(3):
                ax[i, j].text(0.5, 0.5, "not simulated", ha="center", va="center",
                              transform=ax[i, j].transAxes)
            continue
        x = np.asarray(x, float) - np.mean(x)
        n = int(0.1 * fs)
        ax[0, j].plot(np.arange(n) / fs * 1e3, x[:n], lw=0.6)
        ax[0, j].set(xlabel="t, ms", ylabel="acceleration, g",
                     title=f"{side}: RMS {m['rms']:.3g} g, kurtosis {m['kurtosis']:.3g}, "
                           f"verdict {m['verdict']['fault']}")
        f, A = envelope_spectrum(x, fs, band=tuple(m["band"]), squared=True)
        keep = f <= 5.2 * fq["bpfi"]
        ax[1, j].plot(f[keep], A[keep], lw=0.6)
        if fam:
            for k in range(1, 6):
                ax[1, j].axvline(k * fam, color="r", lw=0.5, ls=":")
        ax[1, j].set(xlabel="Hz", ylabel="SES, g^2",
                     title=f"squared envelope, band {m['band'][0]:.0f}-{m['band'][1]:.0f} Hz")
        be = m["band_energy"]
        ax[2, j].bar(list(be), list(be.values()))
        ax[2, j].set(ylabel="energy share", ylim=(0, 1), xlabel="band, Hz")
    fig.suptitle(f"{rec['file']} ({rec['fault']}, {rec['end']}): measured | simulated")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    return path
