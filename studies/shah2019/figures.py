"""Figures of the paper reproduction (:mod:`studies.shah2019`), matplotlib PNG on Agg canvases.

- ``fig8_spectra.png``, ``fig9_spectra.png``, ``fig21_spectra.png``: the velocity spectra of the
  paper's Figs. 8, 9 and 21, dry and lubricated, on a linear scale (0-500 Hz, as the paper) and
  a logarithmic one (0-250 Hz, where the small lines are), with the kinematic lines marked.
- ``amplitude_vs_load.png`` and ``amplitude_vs_size.png``: the amplitude at the defect frequency,
  dry beside lubricated, outer and inner race (the paper's Figs. 10, 14-20, 25-31).
- ``sensitivity.png``: the lubricated amplitudes under the film and loss-factor variants.
- ``amplitude_vs_speed.png``: amplitude and velocity RMS against shaft speed.
"""
from __future__ import annotations

import numpy as np

from viz.figures import FAMILY_COLOURS, new_figure, save_figure

from .study import SPEED_CASE, select_cases
from .tables import figure_cases

_MARK = {"1xfr": ("f_s", "fr"), "2xfr": ("2f_s", "fr"), "3xfr": ("3f_s", "fr"),
         "fr-FTF": ("f_s-f_c", "FTF"),
         "1xBPFO": ("BPFO", "BPFO"), "2xBPFO": ("2BPFO", "BPFO"), "3xBPFO": ("3BPFO", "BPFO"),
         "1xBPFI": ("BPFI", "BPFI"), "2xBPFI": ("2BPFI", "BPFI"),
         "1xBPFI-1xfr": ("BPFI-f_s", "BPFI"), "1xBPFI+1xfr": ("BPFI+f_s", "BPFI")}
_RACE_LINES = {"none": ("1xfr", "2xfr", "3xfr", "1xBPFO"),
               "outer": ("1xfr", "1xBPFO", "2xBPFO", "3xBPFO"),
               "inner": ("fr-FTF", "1xfr", "1xBPFI-1xfr", "1xBPFI", "1xBPFI+1xfr", "2xBPFI")}


def _spectrum(spectra, row):
    A = spectra.get(f"A_{row['id']}")
    if A is None:
        return None, None
    return spectra[f"f_{len(A)}"], np.asarray(A, dtype=float)


def spectra_png(rows, spectra, path, title):
    """One paper figure: rows = {"dry": case row, "lubricated": case row}."""
    fig = new_figure((12, 3.2 * max(1, len(rows))))
    n = len(rows)
    for k, (contact, r) in enumerate(rows.items()):
        f, A = _spectrum(spectra, r)
        if f is None:
            continue
        for j, (fmax, log) in enumerate(((500.0, False), (250.0, True))):
            ax = fig.add_subplot(n, 2, 2 * k + j + 1)
            sel = (f >= (1.0 if log else 0.0)) & (f <= fmax)
            ax.plot(f[sel], A[sel], lw=0.7, color="k")
            if log:
                ax.set_yscale("log")
                ax.axhline(r["floor_mm_s"] * 10, color="0.6", lw=0.6, ls=":",
                           label="10 x floor")
                ax.legend(fontsize=7, loc="upper right")
            top = A[sel].max() if sel.any() else 1.0
            for name in _RACE_LINES[r["race"]]:
                ln = r["lines"].get(name)
                if ln is None or ln["hz"] > fmax:
                    continue
                lab, fam = _MARK[name]
                ax.axvline(ln["hz"], color=FAMILY_COLOURS.get(fam, "k"), lw=0.8, ls="--",
                           alpha=0.6)
                y = top * (0.6 if log else 0.95)
                ax.text(ln["hz"], y, " " + lab, rotation=90, va="top", ha="center", fontsize=7,
                        color=FAMILY_COLOURS.get(fam, "k"),
                        bbox=dict(boxstyle="square,pad=0.05", fc="white", ec="none", alpha=0.7))
            ax.set_xlim(0 if not log else 1.0, fmax)
            ax.set_xlabel("frequency (Hz)")
            ax.set_ylabel("velocity amplitude (mm/s)")
            ax.set_title(f"{contact}, {'log scale, 0-250 Hz' if log else 'linear, 0-500 Hz'}"
                         f" (RMS {r['velocity_rms_mm_s']:.3g} mm/s)", fontsize=9)
            ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    return save_figure(fig, path)


def _amp_grid(doc, path, x_key, line_key, x_label, line_fmt, title):
    fig = new_figure((12, 7.5))
    grid = select_cases(doc, group="grid")
    for i, (race, name) in enumerate((("outer", "BPFO"), ("inner", "BPFI"))):
        rows = [r for r in grid if r["race"] == race]
        vals = sorted({r[line_key] for r in rows})
        axes = [fig.add_subplot(2, 2, 2 * i + j + 1) for j in range(2)]
        amps = [r["fault_mm_s"] for r in rows if r["fault_mm_s"] > 0] or [1e-6, 1.0]
        ymin, ymax = min(amps), max(amps)
        for j, lub in enumerate((False, True)):
            ax = axes[j]
            for c, v in enumerate(vals):
                sel = sorted((r for r in rows if r[line_key] == v and r["lubricated"] == lub),
                             key=lambda r: r[x_key])
                ax.plot([r[x_key] for r in sel], [r["fault_mm_s"] for r in sel], "-o", ms=4,
                        color=f"C{c}", label=line_fmt(v))
            # log scale: the widths span two decades of amplitude
            ax.set_yscale("log")
            ax.set_ylim(ymin / 1.5, ymax * 1.5)
            ax.set_title(f"{race} race, {'lubricated' if lub else 'dry'}", fontsize=10)
            ax.set_xlabel(x_label)
            ax.set_ylabel(f"amplitude at 1x{name} (mm/s)")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
    fig.suptitle(title)
    return save_figure(fig, path)


def sensitivity_png(doc, path):
    fig = new_figure((14, 5.5))
    rows = doc["sensitivity"]
    names = [r["variant"] for r in rows]
    x = np.arange(len(rows))
    for j, (key, lab) in enumerate((("lub_over_dry", "lubricated / dry at the fault line"),
                                    ("ratio_to_baseline", "lubricated line / default model"))):
        ax = fig.add_subplot(1, 2, j + 1)
        for k, race in enumerate(("outer", "inner")):
            ax.bar(x + (k - 0.5) * 0.38, [r[f"{key}_{race}"] for r in rows], 0.38,
                   label=f"{race} race", color=f"C{k}")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_ylim(bottom=0)
        ax.set_xticks(x)
        ax.set_xticklabels(names, rotation=30, ha="right", fontsize=8)
        ax.set_ylabel(lab + " (median)")
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Sensitivity of the lubricated results to the film coefficients, the loss "
                 "factor and the model's decisions")
    return save_figure(fig, path)


def speed_png(doc, path):
    fig = new_figure((12, 4.5))
    rows = doc["speed"]
    for j, (key, lab) in enumerate((("fault_mm_s", "amplitude at 1x the defect frequency"),
                                    ("velocity_rms_mm_s", "velocity RMS, 1 kHz instrument"))):
        ax = fig.add_subplot(1, 2, j + 1)
        for k, race in enumerate(("outer", "inner")):
            for lub, st in ((False, "-o"), (True, "--s")):
                sel = sorted((r for r in rows if r["race"] == race and r["lubricated"] == lub),
                             key=lambda r: r["rpm"])
                ax.plot([r["rpm"] for r in sel], [r[key] for r in sel], st, ms=4, color=f"C{k}",
                        label=f"{race} ({'BPFO' if race == 'outer' else 'BPFI'}), "
                              f"{'lubricated' if lub else 'dry'}")
        ax.set_xlabel("shaft speed (rpm)")
        ax.set_ylabel(lab + " (mm/s)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Amplitude against speed: {SPEED_CASE['width_mm']:g} mm defect, "
                 f"{SPEED_CASE['load_kg']:g} kg")
    return save_figure(fig, path)


def report_figures(doc, spectra, out, progress=None):
    """Every figure of the reproduction report into ``out``; returns the paths. ``progress``: a
    :class:`solvers.progress.Progress` stepped once per figure."""
    from pathlib import Path
    out = Path(out)
    paths = []

    def add(path):                # each figure written moves the bar on, named
        paths.append(path)
        if progress is not None:
            progress.step(f"wrote {Path(path).name}")

    titles = {"8": "Paper's Fig. 8: healthy bearing, 1500 rpm, 12 kg",
              "9": "Paper's Fig. 9: inner race defect 0.3 mm, 1500 rpm, 12 kg",
              "21": "Paper's Fig. 21: outer race defect 0.3 mm, 1500 rpm, 22 kg"}
    for fig, rows in figure_cases(doc).items():
        if rows:
            add(spectra_png(rows, spectra, out / f"fig{fig}_spectra.png", titles[fig]))
    add(_amp_grid(doc, out / "amplitude_vs_load.png", "load_kg", "width_mm",
                  "applied radial load (kg)", lambda v: f"{v:g} mm",
                  "Amplitude at the defect frequency against load (paper's Figs. 10, 14-16, "
                  "25-28)"))
    add(_amp_grid(doc, out / "amplitude_vs_size.png", "width_mm", "load_kg",
                  "defect width (mm)", lambda v: f"{v:g} kg",
                  "Amplitude at the defect frequency against defect size (paper's Figs. 17-20, "
                  "29-31)"))
    if doc.get("sensitivity"):
        add(sensitivity_png(doc, out / "sensitivity.png"))
    if doc.get("speed"):
        add(speed_png(doc, out / "amplitude_vs_speed.png"))
    return paths
