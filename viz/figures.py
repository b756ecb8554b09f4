"""Static figures of a bearing_cy Result (matplotlib, PNG through the Agg canvas).

Nothing here touches pyplot or the global matplotlib backend: every figure is a
:class:`matplotlib.figure.Figure` drawn on its own Agg canvas, so these functions are safe in
scripts, servers and tests alike. matplotlib is imported inside the functions.

- :func:`velocity_spectrum_png`: the housing velocity amplitude spectrum (mm/s) at the paper's
  1 kHz instrument, 0-500 Hz, with the lines of the defect's family and the significant
  labelled lines (bands of bearing_cy.signals.spectra.spectrum_bands: BPFI +- 2 fr, BSF +- FTF).
- :func:`envelope_spectrum_png`: the envelope spectrum of the housing acceleration, same lines.
- :func:`housing_velocity_png`: a time window of the housing velocity, with every defect entry
  and exit marked, over the outer- and inner-race contact forces of the balls.
- :func:`ball_load_polar_png`: the static (Harris) ball-load distribution and the mean and
  peak dynamic outer-race contact loads against the ball angle, as a polar plot.
- :func:`diagnosis_png` / :func:`result_diagnosis_png`: the fast kurtogram beside the squared
  envelope spectrum of its band, the verdict of bearing_cy.signals.diagnosis in the title.
- :func:`write_figures`: all five into a folder (:data:`FIGURES`).

Only significant lines (bearing_cy.signals.spectra.peak_table) are labelled; vertical lines mark the
fault family in question only (the defect's, or the diagnosed fault's). Amplitudes are 0-pk.
Titles give the applied load as the user gave it (``load_unit="kg"`` or ``"N"``).
"""
from __future__ import annotations

import contextlib
import math
from pathlib import Path

import numpy as np
from bearing_cy.plumbing.output import atomic_path
from bearing_cy.signals.spectra import DEFAULT_PROMINENCE_DB, peak_table, default_envelope_band
from .rerun_log import spectrum_bands, ball_colour
from bearing_cy.plumbing.validate import check_choice
from bearing_cy.units import G
from solvers.result import ENVELOPE_MAX_SAMPLES, rows_of, DIAGNOSIS_MAX_SAMPLES
from solvers.npyfile import read_rows
from bearing_cy import hertz
from bearing_cy.static import load_distribution
from bearing_cy.signals.diagnosis import FAMILY_OF

FAMILY_COLOURS = {"fr": "#7f7f7f", "FTF": "#9467bd", "BSF": "#2ca02c", "BPFO": "#d62728",
                  "BPFI": "#1f77b4"}
FAMILY_NAMES = {"fr": "shaft harmonics", "FTF": "FTF (cage)", "BSF": "BSF (ball spin)",
                "BPFO": "BPFO (outer race)", "BPFI": "BPFI (inner race)"}


def new_figure(figsize, polar=False):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=120, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


#: the file formats of the figures (``--format``), and the resolution of raster output
FORMATS = ("png", "svg", "pdf")
_SAVE = {"dpi": None}


@contextlib.contextmanager
def save_options(dpi=None):
    """Within it, figures are saved at ``dpi`` (PNG; default 120, the figures' own)."""
    old = dict(_SAVE)
    if dpi is not None:
        from bearing_cy.plumbing.validate import check_real
        dpi = check_real("dpi", dpi, "dots per inch", 20.0, 1200.0)
    _SAVE["dpi"] = dpi
    try:
        yield
    finally:
        _SAVE.update(old)


def save_figure(fig, path):
    """Write ``fig`` to ``path`` in the format its suffix names (png, svg or pdf; another
    suffix: PNG), labels decluttered first (:func:`declutter`)."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    fmt = fmt if fmt in FORMATS else "png"
    declutter(fig)
    with atomic_path(path) as tmp:          # a whole file or none
        fig.savefig(tmp, format=fmt, dpi=_SAVE["dpi"] or fig.dpi)
    return path


#: the gid of the labels :func:`declutter` may move or drop
LABEL_GID = "bearing_cy.label"


def _label_box(t, renderer):
    """The window box of a label's text and its padding (not its arrow)."""
    from matplotlib.text import Annotation, Text
    if isinstance(t, Annotation):
        t.update_positions(renderer)
    bb = Text.get_window_extent(t, renderer)
    pad = 0.25 * t.get_fontsize() * t.figure.dpi / 72.0
    return bb.expanded(1.0, 1.0).padded(pad)


def declutter(fig):
    """No two labels overlap: in each axes the labels (gid :data:`LABEL_GID`; strongest or
    earliest first, their ``_bcy_rank``) keep their place if it is free, else move to the first
    free one of their alternative heights (``_bcy_rows``, axes fraction), else are removed
    (their marker stays). Runs on the laid-out figure; returns the labels removed."""
    if not hasattr(fig.canvas, "get_renderer"):     # a bare Figure(): draw it with Agg
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        FigureCanvasAgg(fig)
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    dropped = []
    for ax in fig.axes:
        labs = [t for t in ax.texts if t.get_gid() == LABEL_GID]
        labs.sort(key=lambda t: getattr(t, "_bcy_rank", 0))
        kept = []
        for t in labs:
            rows = list(getattr(t, "_bcy_rows", ())) or [None]
            home = t.xyann if hasattr(t, "xyann") else t.get_position()
            placed = False
            for row in [None] + rows:
                if row is not None:
                    xy = (home[0], row)
                    if hasattr(t, "xyann"):
                        t.xyann = xy
                    else:
                        t.set_position(xy)
                bb = _label_box(t, r)
                if not any(bb.overlaps(k) for k in kept):
                    kept.append(bb)
                    placed = True
                    break
            if not placed:
                dropped.append(t.get_text())
                t.remove()
    return dropped


def _is_sideband(label):
    return "+" in label or ("-" in label and "x" in label.split("-", 1)[1])


def families_in_question(result):
    """The fault families a Result is about: BPFO for an outer-race defect, BPFI for an
    inner-race one (none for a healthy bearing)."""
    fam = {"outer": "BPFO", "inner": "BPFI"}
    out = []
    for d in result.scenario.defects:
        if fam[d.race] not in out:
            out.append(fam[d.race])
    return tuple(out)


def _fault_lines(ax, bands, fmax, peaks, n_labels, unit, families=(), prominence_db=None):
    """Vertical lines of the fault ``families`` in question only (carriers dashed, sidebands
    dotted), a marker on every significant labelled line (``peaks``, from
    bearing_cy.signals.spectra.peak_table), and the ``n_labels`` strongest of them annotated in up to
    three rows, each label placed where it does not overlap its neighbours (a label that
    finds no room is left out: its marker stays)."""
    from matplotlib.lines import Line2D

    for b in bands:
        if b.centre > fmax or b.family not in families:
            continue
        col = FAMILY_COLOURS.get(b.family, "k")
        side = _is_sideband(b.label)
        ax.axvline(b.centre, color=col, lw=0.6 if side else 0.9, ls=":" if side else "--",
                   alpha=0.4 if side else 0.6, zorder=1)
    shown = [p for p in peaks if p["freq_hz"] <= fmax]
    for p in shown:
        ax.plot(p["freq_hz"], p["amplitude"], "o", ms=4, mfc="none",
                mec=FAMILY_COLOURS.get(p.get("family"), "k"), mew=1.0, zorder=4)
    # labels: strongest first, three rows near the top, at least 12 % of the axis apart in a row
    rows = [0.95, 0.80, 0.65]
    placed = {r: [] for r in rows}
    gap = 0.12 * fmax
    for p in sorted(shown, key=lambda p: -p["amplitude"])[:n_labels]:
        x = p["freq_hz"]
        row = next((r for r in rows if all(abs(x - q) >= gap for q in placed[r])), None)
        if row is None:
            continue
        placed[row].append(x)
        col = FAMILY_COLOURS.get(p.get("family"), "k")
        lab = ax.annotate(f"{p['label']}\n{x:.1f} Hz, {p['snr_db']:.0f} dB",
                    xy=(x, p["amplitude"]), xycoords="data",
                    xytext=(x, row), textcoords=("data", "axes fraction"),
                    ha="center", va="top", fontsize=6.5, color=col, zorder=5,
                    arrowprops=dict(arrowstyle="-", lw=0.5, color=col, alpha=0.7),
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec=col, lw=0.5,
                              alpha=0.9), gid=LABEL_GID)
        lab.set_in_layout(False)
        lab._bcy_rank, lab._bcy_rows = len(ax.texts), [q for q in rows if q != row]
    fams = [f for f in ("fr", "FTF", "BSF", "BPFO", "BPFI")
            if f in families or any(p.get("family") == f for p in shown)]
    handles = []
    for f in fams:
        if f in families:
            handles.append(Line2D([], [], color=FAMILY_COLOURS[f], ls="--", lw=1.0,
                                  label=f"{FAMILY_NAMES[f]}: harmonics"))
        if any(p.get("family") == f for p in shown):
            handles.append(Line2D([], [], color=FAMILY_COLOURS[f], ls="none", marker="o",
                                  mfc="none", ms=4, label=f"{FAMILY_NAMES[f]}: significant line"))
    if any(f in families for f in ("BPFI", "BSF")):
        handles.append(Line2D([], [], color="0.4", ls=":", lw=0.8, label="its sidebands"))
    prom = DEFAULT_PROMINENCE_DB if prominence_db is None else prominence_db
    if not shown:
        handles.append(Line2D([], [], ls="none", label="no significant line"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7,
              title=f"labels: band, f, SNR\n(lines >= {prom:g} dB over\nthe local median floor)",
              title_fontsize=7)


def fault_lines_bands(result, fmax, fs=None, n_harmonics=None, n_sidebands=None):
    """The fault bands searched (see :func:`viz.rerun_log.spectrum_bands`)."""
    return spectrum_bands(result, fmax, fs, n_harmonics, n_sidebands)


LOAD_UNITS = ("N", "kg")


def load_text(scenario, load_unit="N"):
    """The applied load as the user gave it: ``"22 kg load"`` (a hanging mass) or
    ``"215.7 N load"``.

    Examples
    --------
    >>> from bearing_cy import Scenario
    >>> s = Scenario.from_units(load_kg=22)
    >>> load_text(s, "kg"), load_text(s, "N")
    ('22 kg load', '215.7 N load')
    """
    check_choice("load_unit", load_unit, LOAD_UNITS)
    if load_unit == "kg":
        return f"{scenario.load / G:.4g} kg load"
    return f"{scenario.load:.4g} N load"


def _title(result, what, load_unit="N"):
    s = result.scenario
    d = ", ".join(f"{x.race} {x.width * 1e3:g} mm" for x in s.defects) or "no defect"
    return (f"{what} — {s.bearing.name}, {s.speed * 30 / math.pi:.0f} rpm, "
            f"{load_text(s, load_unit)}, {'lubricated' if s.lubricated else 'dry'}, {d} "
            f"({result.solver}, {result.t[-1] - result.t[0] + 1 / result.fs:.3g} s)")


def plot_velocity_spectrum(result, ax=None, *, fs=1000.0, fmax=None, n=None, n_labels=6,
                           n_harmonics=None, n_sidebands=None, prominence_db=None,
                           load_unit="N"):
    """Housing velocity amplitude spectrum (mm/s, 0-pk) at the instrument rate ``fs`` (default
    the paper's 1 kHz: ``Result.spectrum(fs=1000)``, through the anti-alias filter), 0 ..
    ``fmax`` (default fs/2 = 500 Hz), with the lines of the defect's family and the
    significant lines labelled. ``n``: keep the last n instrument samples (the paper's 4096).
    ``load_unit``: the title's load in ``"N"`` or ``"kg"`` (as the user gave it). Drawn into
    ``ax`` (a matplotlib Axes) or a new figure; returns the :class:`matplotlib.figure.Figure`."""
    f, A = result.spectrum(fs=fs, n=n)
    fmax = fs / 2 if fmax is None else fmax
    keep = f <= fmax
    bands = fault_lines_bands(result, fmax, fs, n_harmonics, n_sidebands)
    peaks = peak_table(f[keep], A[keep], bands, prominence_db)

    title = _title(result, f"Housing velocity spectrum at {fs:g} Hz (Δf = {f[1] - f[0]:.3g} Hz)",
                   load_unit)
    return _labelled_spectrum(f, A, bands, peaks, title=title, fmax=fmax,
                              ylabel="Velocity amplitude, 0-pk (mm/s)", unit="mm/s",
                              n_labels=n_labels, color="#1f3b73", lw=1.0, floor=1e-12,
                              families=families_in_question(result),
                              prominence_db=prominence_db, ax=ax)


def velocity_spectrum_png(result, path, **kw):
    """:func:`plot_velocity_spectrum` written to ``path`` (png, svg or pdf by its suffix);
    returns the path."""
    return save_figure(plot_velocity_spectrum(result, **kw), path)


def plot_envelope_spectrum(result, ax=None, *, quantity="acceleration", band=None,
                           fmax=500.0, n_labels=6, n_harmonics=None, n_sidebands=None,
                           prominence_db=None, load_unit="N"):
    """Envelope spectrum of the housing ``quantity`` (default acceleration, at the output rate;
    band-pass ``band`` or analysis' default) up to ``fmax`` Hz, with the lines of the defect's
    family and the significant lines labelled; into ``ax`` or a new figure (returned)."""
    # the last ENVELOPE_MAX_SAMPLES output samples (6.55 s at 20 kHz): bounded memory
    f, A = result.envelope_spectrum(quantity=quantity, band=band, n=ENVELOPE_MAX_SAMPLES)
    keep = f <= fmax
    bands = fault_lines_bands(result, fmax, result.fs, n_harmonics, n_sidebands)
    peaks = peak_table(f[keep], A[keep], bands, prominence_db)
    lo, hi = band if band is not None else default_envelope_band(result.fs)
    unit = {"acceleration": "m/s²", "velocity": "m/s", "displacement": "m"}[quantity]
    return plot_measured_envelope(
        f, A, bands, peaks, ax=ax, fmax=fmax, unit=unit, n_labels=n_labels,
        families=families_in_question(result), prominence_db=prominence_db,
        title=_title(result, f"Envelope spectrum of housing {quantity}, band {lo:g}-{hi:g} Hz",
                     load_unit))


def envelope_spectrum_png(result, path, **kw):
    """:func:`plot_envelope_spectrum` written to ``path``; returns the path."""
    return save_figure(plot_envelope_spectrum(result, **kw), path)


def _default_window(result):
    """About four impact periods from the first defect event of the output span."""
    t0, t1 = float(result.t[0]), float(result.t[-1])
    fr = result.scenario.frequencies()
    races = {d.race for d in result.scenario.defects}
    f_imp = max([fr["bpfo"] if r == "outer" else fr["bpfi"] for r in races] or [fr["fr"]])
    span = min(4.0 / f_imp, t1 - t0)
    ev = result.events.t[(result.events.t >= t0) & (result.events.t <= t1)]
    start = float(ev[0]) - 0.1 / f_imp if len(ev) else t0
    start = min(max(t0, start), t1 - span)
    return start, start + span


def housing_velocity_png(result, path, **kw):
    """:func:`plot_housing_velocity` written to ``path``; returns the path."""
    return save_figure(plot_housing_velocity(result, **kw), path)


def plot_housing_velocity(result, axes=None, *, window=None, load_unit="N"):
    """Housing velocity (mm/s) over a time ``window`` (s, default: about four impact periods from
    the first defect event) with every defect entry (dashed) and impact (solid: the strike on
    the trailing edge on the ball path, the exit on the rectangle) marked and labelled with the
    ball, and on the path the exits (dotted); below it the balls' outer-race and inner-race
    contact forces, each race in its own panel, one colour a ball (the key beside them).
    ``axes``: three matplotlib Axes (velocity, outer, inner) or None (a new figure); returns
    the Figure."""
    t0, t1 = _default_window(result) if window is None else map(float, window)
    # the window's rows only (t is sorted): a long streamed run is not read whole
    i0 = int(np.searchsorted(result.t, t0, side="left"))
    i1 = int(np.searchsorted(result.t, t1, side="right"))
    sel = slice(i0, i1)
    if i1 - i0 < 2:
        raise ValueError(f"window ({t0:g}, {t1:g}) s holds fewer than 2 samples of the record "
                         f"{result.t[0]:g} .. {result.t[-1]:g} s")
    t_ms = rows_of(result.t, None, i0, i1) * 1e3
    ev = result.events
    in_win = (ev.t >= t0) & (ev.t <= t1)

    if axes is None:
        fig = new_figure((10, 7.4))
        ax, axo, axi = fig.subplots(3, 1, sharex=True, height_ratios=[3, 2, 2])
    else:
        ax, axo, axi = axes
        fig = ax.figure
    ax.plot(t_ms, rows_of(result.y, 3 + result.nb, i0, i1) * 1e3, color="#1f3b73", lw=0.9, zorder=3)
    ax.set_ylabel("Housing velocity (mm/s)")
    ax.grid(alpha=0.25)
    # one panel a race (an inner force drawn under an outer one was hidden by it); the
    # colour is the ball's, as in the Rerun ring view, the key beside the panels
    from matplotlib.lines import Line2D
    for axr, F, race in ((axo, result.f_out, "outer"), (axi, result.f_in, "inner")):
        for i in range(result.nb):
            axr.plot(t_ms, rows_of(F, i, i0, i1), color=_ball_rgb(i), lw=0.8)
        axr.set_ylabel(f"{race}-race\ncontact force (N)")
        axr.grid(alpha=0.25)
    axi.set_xlabel("Time (ms)")
    axo.legend(handles=[Line2D([], [], color=_ball_rgb(i), lw=1.5, label=f"ball {i}")
                        for i in range(result.nb)], loc="upper left",
               bbox_to_anchor=(1.005, 1.0), fontsize=7, title="ball colour", title_fontsize=7)
    axf = axo
    ytop = ax.get_ylim()[1]
    # the impact: on the ball path the strike on the trailing edge (kind 0), on the paper's
    # rectangle the exit (kind -1)
    ball_path = result.scenario.options.defect_profile == "path"
    impact_kind = 0 if ball_path else -1
    style = {1: ("#2ca02c", "--"), impact_kind: ("#d62728", "-")}
    for j in np.nonzero(in_win)[0]:
        k = int(ev.kind[j])
        col, ls = style.get(k, ("#7f7f7f", ":"))
        x = ev.t[j] * 1e3
        for a in (ax, axo, axi):
            a.axvline(x, color=col, lw=0.8, ls=ls, alpha=0.8, zorder=2)
        if k == impact_kind:
            lab = ax.annotate(f"ball {ev.ball[j]}", xy=(x, 0.98), xytext=(x, 0.98),
                              xycoords=("data", "axes fraction"),
                              textcoords=("data", "axes fraction"), fontsize=7, va="top",
                              ha="left", color="#d62728", gid=LABEL_GID)
            lab.set_in_layout(False)
            lab._bcy_rank, lab._bcy_rows = len(ax.texts), [0.88, 0.78]
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], color="#1f3b73", lw=1, label="housing velocity"),
               Line2D([], [], color="#2ca02c", ls="--", label="ball enters defect")]
    if ball_path:
        handles += [Line2D([], [], color="#d62728", label="ball strikes the trailing edge "
                                                          "(impact)"),
                    Line2D([], [], color="#7f7f7f", ls=":", label="ball leaves defect")]
    else:
        handles += [Line2D([], [], color="#d62728", label="ball leaves defect (impact)")]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7)
    ax.set_xlim(t_ms[0], t_ms[-1])
    ax.set_title(_title(result, "Housing velocity and defect impacts", load_unit), fontsize=9)
    declutter(fig)
    return fig


def _ball_rgb(i):
    return tuple(c / 255 for c in ball_colour(i))


def _load_bins(result, bins, offset=0.0, rows=8192):
    """Count, mean and peak outer-race contact load of every ball in ``bins`` bins of the angle
    ``theta + offset`` mod 2 pi over the record, accumulated over blocks of ``rows`` output rows
    (a streamed run's files are read block by block, not mapped whole)."""
    s, nb, m = result.scenario, result.nb, len(result.t)
    cnt = np.zeros(bins, dtype=np.int64)
    tot = np.zeros(bins)
    peak = np.zeros(bins)
    kin = s.kinematics()
    f_out_file = getattr(result.f_out, "filename", None) \
        if isinstance(result.f_out, np.memmap) else None
    t_file = getattr(result.t, "filename", None) if isinstance(result.t, np.memmap) else None
    for a in range(0, m, rows):
        b = min(m, a + rows)
        t = read_rows(t_file, a, b) if t_file else np.asarray(result.t[a:b])
        F = (read_rows(f_out_file, a, b) if f_out_file else np.asarray(result.f_out[a:b]))
        ang = np.mod(kin.ball_angles(t) + offset, 2 * np.pi).ravel()    # with slip (D13)
        k = np.minimum((ang / (2 * np.pi) * bins).astype(int), bins - 1)
        F = F.ravel()
        cnt += np.bincount(k, minlength=bins)
        tot += np.bincount(k, weights=F, minlength=bins)
        np.maximum.at(peak, k, F)
    return cnt, tot / np.maximum(cnt, 1), peak


def ball_load_polar_png(result, path, **kw):
    """:func:`plot_ball_load_polar` written to ``path``; returns the path."""
    return save_figure(plot_ball_load_polar(result, **kw), path)


def plot_ball_load_polar(result, ax=None, *, bins=72, load_unit="N"):
    """Ball-load distribution against the ball angle (theta = 0, the load-zone centre, at the
    top, clockwise as in the ring view): the static Harris distribution (curve, and the balls at
    t = 0), and over the record the mean and the peak outer-race contact load in ``bins`` angle
    bins; each outer-race defect is the labelled radial line at its angle.

    The radial scale (N, labelled) fits the largest load drawn, and the angles shown are the
    loaded sector with a margin (the whole circle when the balls are loaded all round).
    ``ax``: a polar Axes (``projection="polar"``) or None; returns the Figure."""
    from matplotlib.lines import Line2D


    s = result.scenario
    ld = load_distribution(s)
    ci, co = s.contacts()
    K = hertz.combined_stiffness(ci.K, co.K)
    th = np.linspace(-np.pi, np.pi, 1441)
    q_static = K * np.clip(ld["delta_r"] * np.cos(th) - 0.5 * s.bearing.clearance, 0, None) ** 1.5

    # angles in (-pi, pi], the load-zone centre at 0, so that the loaded sector is contiguous
    cnt, mean, peak = _load_bins(result, bins, offset=np.pi)         # 0 .. 2 pi from -pi
    centres = (np.arange(bins) + 0.5) * 2 * np.pi / bins - np.pi
    ok = cnt > 0
    theta_b = np.mod(np.asarray(ld["theta"]) + np.pi, 2 * np.pi) - np.pi

    # the scale: the largest load drawn; the sector: where the balls carry the load (static
    # zone, mean dynamic load above 2 % or peak above 5 % of the largest; a ball carries its
    # own weight all round, a few N, which would open the sector to the whole circle)
    r_top = max(float(q_static.max()), float(np.max(ld["ball_loads"], initial=0.0)),
                float(peak[ok].max()) if ok.any() else 0.0)
    r_top = 1.08 * r_top if r_top > 0 else 1.0
    loaded = np.concatenate([th[q_static > 0.0], centres[ok & (mean > 0.02 * r_top)],
                             centres[ok & (peak > 0.05 * r_top)]])
    half = np.degrees(np.max(np.abs(loaded), initial=0.0)) + 20.0
    full = half >= 160.0

    if ax is None:
        fig = new_figure((7.2, 7.2) if full else (9.6, 4.4 + 3.0 * max(0.0, half - 90) / 70))
        ax = fig.add_subplot(projection="polar")
    fig = ax.figure
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    ax.plot(th, q_static, color="k", lw=1.4, label="static (Harris), combined K")
    ax.plot(theta_b, ld["ball_loads"], "ko", ms=5, mfc="white",
            label="static ball loads at t = 0")
    if ok.any():
        sel = np.nonzero(ok)[0]
        ax.plot(centres[sel], mean[sel], color="#1f77b4", lw=1.4,
                label=f"mean dynamic outer-race load ({360 / bins:g}° bins)")
        ax.plot(centres[sel], peak[sel], color="#d62728", lw=0.8, ls=":",
                label="peak dynamic outer-race load")
    handles, _ = ax.get_legend_handles_labels()
    for j, d in enumerate(s.defects):
        if d.race == "outer":
            a = (d.angle + np.pi) % (2 * np.pi) - np.pi
            ax.plot([a, a], [0, r_top], color="#e377c2", lw=2, alpha=0.7)
            if j == next(i for i, x in enumerate(s.defects) if x.race == "outer"):
                handles.append(Line2D([], [], color="#e377c2", lw=2, alpha=0.7,
                                      label=f"outer-race defect {d.width * 1e3:g} mm at "
                                            f"{math.degrees(d.angle):g}° (radial line)"))
    ax.set_rlim(0, r_top)
    if not full:
        ax.set_thetamin(-half)
        ax.set_thetamax(half)
    ax.set_rlabel_position(-half if not full else 135)
    # the radial axis is the load: a few round ticks, the outermost says its unit
    from matplotlib.ticker import MaxNLocator
    ticks = [v for v in MaxNLocator(nbins=4).tick_values(0, r_top) if 0 < v <= r_top]
    ax.set_rticks(ticks)
    ax.set_yticklabels([f"{v:g}" + (" N" if i == len(ticks) - 1 else "")
                        for i, v in enumerate(ticks)], fontsize=8)
    ax.set_title(_title(result, "Ball load distribution (N)", load_unit).replace(" — ", "\n"),
                 fontsize=8.5)
    if full:
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.04),
                  fontsize=7.5, ncol=2)
    else:                       # a sector: the legend beside it, where the circle would be
        ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=7.5)
    return fig


def result_diagnosis_png(result, path, *, fs=12000.0, load_unit="N", **kw):
    """:func:`diagnosis_png` of the housing acceleration as an accelerometer at ``fs`` Hz
    records it (:meth:`solvers.result.Result.diagnose`; ``fs`` falls back to the output rate
    when that is lower). ``kw``: ``band``, ``prewhiten``, ``prominence_db``."""
    fs = fs if result.fs >= fs * (1 - 1e-9) else None
    kw.setdefault("n", DIAGNOSIS_MAX_SAMPLES)      # the summary's samples: bounded memory
    d = result.diagnose(fs=fs, **kw)
    rate = fs or result.fs
    return diagnosis_png(d, path, unit="m/s²", title=_title(
        result, f"Diagnosis of the housing acceleration at {rate:g} Hz", load_unit))


FIGURES = (("velocity_spectrum.png", velocity_spectrum_png),
           ("envelope_spectrum.png", envelope_spectrum_png),
           ("housing_velocity.png", housing_velocity_png),
           ("ball_load_polar.png", ball_load_polar_png),
           ("diagnosis.png", result_diagnosis_png))
"""The figures of a run: (file name, function(result, path, *, load_unit)), in order."""
FIGURE_NAMES = tuple(name for name, _ in FIGURES)


def write_figures(result, outdir, *, prefix="", load_unit="N", progress=None):
    """Write the five figures into ``outdir`` (created if needed); return their paths:
    velocity spectrum, envelope spectrum, housing velocity, ball-load polar plot, diagnosis
    (kurtogram and squared envelope spectrum at 12 kHz). ``load_unit``: the titles give the
    load in ``"N"`` or ``"kg"``; ``progress``: a :class:`solvers.progress.Progress` stepped
    once per figure, named.

    Examples
    --------
    >>> import tempfile
    >>> from solvers import simulate
    >>> from viz.figures import write_figures
    >>> paths = write_figures(simulate(duration=0.1, settle=0.0), tempfile.mkdtemp())
    >>> [p.name for p in paths]           # doctest: +NORMALIZE_WHITESPACE
    ['velocity_spectrum.png', 'envelope_spectrum.png', 'housing_velocity.png',
     'ball_load_polar.png', 'diagnosis.png']"""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fn in FIGURES:
        if progress is not None:
            progress.stage(f"writing {prefix}{name}")
        paths.append(fn(result, outdir / f"{prefix}{name}", load_unit=load_unit))
        if progress is not None:
            progress.step()
    return paths


def sweep_png(rows, path):
    """:func:`plot_sweep` written to ``path``; returns the path."""
    return save_figure(plot_sweep(rows), path)


def plot_sweep(rows, axes=None):
    """Amplitude at the fault frequency against defect width, one line per load, dry solid and
    lubricated dashed (the paper's Figs. 14-20 in one picture), and the velocity RMS.

    ``rows`` are the table rows of ``bearing-cy sweep`` (dicts with ``load_kg``, ``width_mm``,
    ``lubricated``, ``fault``, ``1x<fault>_mm_s``, ``velocity_rms_mm_s``).
    """
    name = rows[0].get("fault", "BPFO")
    key = f"1x{name}_mm_s"
    if axes is None:
        fig = new_figure((12, 4.8))
        axes = [fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)]
    fig = axes[0].figure
    loads = sorted({r["load_kg"] for r in rows})
    for j, load in enumerate(loads):
        colour = f"C{j}"
        for lub, style in ((False, "-o"), (True, "--s")):
            sel = sorted((r for r in rows if r["load_kg"] == load and r["lubricated"] == lub
                          and key in r), key=lambda r: r["width_mm"])
            if not sel:
                continue
            w = [r["width_mm"] for r in sel]
            lab = f"{load:g} kg, {'lubricated' if lub else 'dry'}"
            axes[0].plot(w, [r[key] for r in sel], style, color=colour, label=lab, ms=4)
            axes[1].plot(w, [r["velocity_rms_mm_s"] for r in sel], style, color=colour, ms=4)
    axes[0].set_ylabel(f"velocity amplitude at 1x{name} (mm/s)")
    axes[1].set_ylabel("velocity RMS, 1 kHz instrument (mm/s)")
    for ax in axes:
        ax.set_xlabel("defect width (mm)")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, ncol=2)
    # each panel its own title (one figure title over both read as the left panel's only)
    axes[0].set_title(f"Velocity amplitude at 1x{name}", fontsize=10)
    axes[1].set_title("Velocity RMS", fontsize=10)
    fig.suptitle("Sweep: against defect width, by load; dry solid, lubricated dashed",
                 fontsize=10)
    return fig


def measured_envelope_png(f, A, bands, peaks, path, **kw):
    """:func:`plot_measured_envelope` written to ``path``; returns the path."""
    return save_figure(plot_measured_envelope(f, A, bands, peaks, **kw), path)


def plot_measured_envelope(f, A, bands, peaks, ax=None, *, title="", fmax=None,
                           unit="signal units", n_labels=6, families=(), prominence_db=None,
                           squared=False):
    """An envelope spectrum (a measured signal's, or a Result's through
    :func:`envelope_spectrum_png`) with the lines of the fault ``families`` in question and the
    significant lines of ``peaks`` (:func:`bearing_cy.signals.spectra.peak_table`) labelled.
    ``squared``: the spectrum is the squared envelope's (unit squared)."""
    f = np.asarray(f)
    fmax = float(f[-1]) if fmax is None else float(fmax)
    what = "Squared envelope" if squared else "Envelope"
    u = f"({unit})²" if squared else unit
    return _labelled_spectrum(f, A, bands, peaks, title=title, fmax=fmax,
                              ylabel=f"{what} amplitude, 0-pk ({u})", unit=u,
                              n_labels=n_labels, color="#7a3b00", lw=0.9, floor=1e-30,
                              families=families, prominence_db=prominence_db, ax=ax)


def _labelled_spectrum(f, A, bands, peaks, *, title, fmax, ylabel, unit, n_labels,
                       color, lw, floor, families=(), prominence_db=None, ax=None):
    """The one spectrum layout of the figures: 0 .. fmax, fault lines and labelled peaks, into
    ``ax`` or a new figure; returns the Figure (labels decluttered)."""
    f, A = np.asarray(f), np.asarray(A)
    if ax is None:
        fig = new_figure((11, 4.8))
        ax = fig.add_subplot()
    fig = ax.figure
    _spectrum_axes(ax, f, A, bands, peaks, fmax=fmax, ylabel=ylabel, unit=unit,
                   n_labels=n_labels, color=color, lw=lw, floor=floor, families=families,
                   prominence_db=prominence_db)
    ax.set_title(title, fontsize=9)
    declutter(fig)
    return fig


def _spectrum_axes(ax, f, A, bands, peaks, *, fmax, ylabel, unit, n_labels, color, lw, floor,
                   families=(), prominence_db=None):
    keep = f <= fmax
    ax.plot(f[keep], A[keep], color=color, lw=lw, zorder=3)
    ax.set_xlim(0, fmax)
    # head room for three rows of labels above the strongest line
    ax.set_ylim(0, 1.8 * max(float(A[keep].max()), floor))
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.25)
    _fault_lines(ax, bands, fmax, peaks, n_labels, unit, families, prominence_db)


def diagnosis_png(diag, path, **kw):
    """:func:`plot_diagnosis` written to ``path``; returns the path."""
    return save_figure(plot_diagnosis(diag, **kw), path)


def plot_diagnosis(diag, axes=None, *, title="", unit="m/s²", n_labels=8):
    """The kurtogram beside the squared envelope spectrum of its chosen band: the band marked
    on the kurtogram, the verdict in the title, the diagnosed family's lines and the
    significant lines labelled (``diag``: a :class:`bearing_cy.signals.diagnosis.Diagnosis`).
    ``axes``: two Axes (kurtogram, spectrum) or None; returns the Figure."""
    from matplotlib.patches import Rectangle

    if axes is None:
        fig = new_figure((13, 4.9))
        gs = fig.add_gridspec(1, 2, width_ratios=[1, 2.1])
        axk = fig.add_subplot(gs[0])
        axs = fig.add_subplot(gs[1])
    else:
        axk, axs = axes
        fig = axk.figure
    kg = diag.kurtogram
    if kg is not None:
        img = kg.matrix()
        nyq = kg.fs / 2.0
        im = axk.imshow(img, aspect="auto", origin="upper", cmap="viridis",
                        extent=(0, nyq, len(kg.levels) - 0.5, -0.5), interpolation="nearest")
        axk.set_yticks(range(len(kg.levels)))
        axk.set_yticklabels([f"{v:.1f}" for v in kg.levels], fontsize=7)
        # the bands the method excludes (narrower than the fault's sidebands need, or at the
        # ends of a level, where the short filters see the mirror image) are masked: the box
        # sits on the brightest cell that was allowed
        for li, ok in enumerate(kg.allowed()):
            bw = nyq / ok.size
            for j in np.flatnonzero(~ok):
                axk.add_patch(Rectangle((j * bw, li - 0.5), bw, 1.0, fill=True, fc="0.55",
                                        ec="none", alpha=0.75, hatch="///", zorder=2))
        i, _ = kg.index
        axk.add_patch(Rectangle((kg.band[0], i - 0.5), kg.bandwidth, 1.0, fill=False,
                                ec="red", lw=1.6, zorder=3))
        axk.set_xlabel("Frequency (Hz)")
        axk.set_ylabel("Level (band = fs / 2^(level+1))")
        cb = fig.colorbar(im, ax=axk, fraction=0.05, pad=0.02)
        cb.set_label("spectral kurtosis (clipped at 0)", fontsize=7)
        axk.set_title(f"Fast kurtogram: K = {kg.kurtosis:.3g} at level {kg.level:.1f},\n"
                      f"band {kg.band[0]:.0f}-{kg.band[1]:.0f} Hz (impulsive above "
                      f"{kg.threshold:.2g})", fontsize=8)
    else:
        axk.axis("off")
        axk.text(0.5, 0.5, f"band given:\n{diag.band[0]:.0f}-{diag.band[1]:.0f} Hz\n"
                           f"spectral kurtosis {diag.kurtosis:.3g}\n(impulsive above "
                           f"{diag.kurtosis_threshold:.2g})", ha="center", va="center",
                 fontsize=9, transform=axk.transAxes)
    fam = FAMILY_OF.get(diag.fault)
    u = f"({unit})²"
    _spectrum_axes(axs, diag.f, diag.A, diag.bands, diag.lines, fmax=float(diag.f[-1]),
                   ylabel=f"Squared envelope amplitude, 0-pk ({u})", unit=u, n_labels=n_labels,
                   color="#7a3b00", lw=0.8, floor=1e-30, families=(fam,) if fam else (),
                   prominence_db=diag.prominence_db)
    axs.set_title(f"Verdict: {diag.fault} ({diag.confidence}) — SES of "
                  f"{diag.band[0]:.0f}-{diag.band[1]:.0f} Hz"
                  f"{', pre-whitened' if diag.prewhitened else ''}", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=9)
    declutter(fig)
    return fig
