"""Rerun recordings of a bearing_cy simulation: write a Result, stream a solve (the viewer
process is :mod:`viz.viewer`).

rerun-sdk (0.41, the ``viz`` extra) is imported inside the functions only; importing this module
costs numpy alone.

Entities and units
------------------
Timeline ``sim_time`` (a duration: the simulated time, stored by Rerun in integer ns; viz rounds
to the nearest ns) on every time-varying entity; the event entities also carry a sequence
timeline ``event`` (the index into Result.events) so that events at the same instant (two defects
half a turn apart, say) stay separate rows.

=============================  ==================  ===============================================
entity                         archetype           content
=============================  ==================  ===============================================
``ring/races``                 LineStrips2D static inner and outer race at the contact radii
                                                   (D - d)/2 and (D + d)/2, mm
``ring/balls``                 Points2D            ball centres, mm: angle theta_i from the cage
                                                   (Result.theta), radius D/2 + q_i * exaggeration;
                                                   point radius d/2; colour by contact load
                                                   max(f_in, f_out) (grey-blue 0 N, green, yellow,
                                                   red at ``load_scale``, default 4 x static Q_max)
``ring/load_key``              Points2D static     the ball-load colour key: five swatches
                                                   under the ring, 0 .. ``load_scale`` N
``ring/defects``               Points2D            defect centres on their race; an inner-race
                                                   defect turns with the shaft (angle + omega_s t):
                                                   time-varying then, static otherwise
``forces/inner/ball_<i>``      Scalars             inner-race contact force of ball i, N
``forces/outer/ball_<i>``      Scalars             outer-race contact force of ball i, N
``forces/<race>/events``       Scalars (points)    one point per entry/exit of a defect on that
                                                   race (inner or outer), in the output span, at
                                                   its exact time, on that race's force plot;
                                                   value: that ball's force on the race just
                                                   after the event, N (entry: the force
                                                   collapses; exit: the impact)
``events/log``                 TextLog             one line per entry (INFO) and exit (DEBUG):
                                                   ball, race, defect, t (ns), forces; every event
                                                   of Result.events, the settling ones included
                                                   (those on the ``event`` timeline only, so
                                                   that ``sim_time`` starts at the first kept
                                                   sample, where the viewer opens)
``housing/x``, ``shaft/x``     Scalars             displacement along X (+ up), um
``housing/v``, ``shaft/v``     Scalars             velocity, mm/s
``housing/a``, ``shaft/a``     Scalars             acceleration, m/s^2
``spectra/velocity``           BarChart static     housing velocity amplitude spectrum at the
                                                   instrument (Result.spectrum(fs=1000)), mm/s
``spectra/envelope``           BarChart static     envelope spectrum of the housing acceleration
                                                   at the output rate, m/s^2, 0 .. 500 Hz
``spectra/<kind>/<family>``    BarChart static     the fault-band lines on each spectrum: one thin
                                                   faint bar per carrier band (harmonics, no
                                                   sidebands) of the family, 0.15 of the band's
                                                   width, as tall as the spectrum; time series
                                                   aggregate min-max when zoomed out;
                                                   families: the defects' (BPFO
                                                   outer, BPFI inner; both when healthy) and
                                                   the shaft harmonics ``fr``
``spectra/peaks``              TextDocument        labelled peaks of both spectra (fault bands of
                                                   :func:`spectrum_bands`)
``info``                       TextDocument        the scenario, units and this legend
=============================  ==================  ===============================================

The ring is drawn as seen from the front with theta = 0 (the load-zone centre, +X) at the top and
theta increasing clockwise; screen y points down. Ball radial offsets q_i are micrometres, so they
are magnified by ``exaggeration`` (default :data:`DEFAULT_EXAGGERATION` = 200: 10 um shows as
2 mm on a ring of about 56 mm outer contact diameter).

The ring animation is logged at the full output rate by default, as partitioned Points2D
columns (one ``send_columns`` call per chunk); ``ring_every=k`` keeps every k-th output sample.

The stored blueprint opens the recording paused at its start (``TimePanel(play_state=
"paused")``: the time cursor starts at the first sample instead of following the end).
"""
from __future__ import annotations

import math
import os
import uuid
from pathlib import Path

import numpy as np
from bearing_cy.plumbing.output import AtomicTarget
from bearing_cy.signals.spectra import peak_table, DEFAULT_PROMINENCE_DB

DEFAULT_EXAGGERATION = 200.0
"""Default magnification of the ball radial displacement q_i in the ring view."""

INSTRUMENT_FS = 1000.0
"""Sample rate of the paper's instrument, Hz (the velocity spectrum is taken there)."""

TIMELINE = "sim_time"
EVENT_TIMELINE = "event"

BODY_SIGNALS = {  # entity -> (body, quantity, scale to the logged unit, unit)
    "housing/x": ("housing", "displacement", 1e6, "um"),
    "housing/v": ("housing", "velocity", 1e3, "mm/s"),
    "housing/a": ("housing", "acceleration", 1.0, "m/s^2"),
    "shaft/x": ("shaft", "displacement", 1e6, "um"),
    "shaft/v": ("shaft", "velocity", 1e3, "mm/s"),
    "shaft/a": ("shaft", "acceleration", 1.0, "m/s^2"),
}


def to_ns(t):
    """Simulated times (s) as the ``sim_time`` values Rerun stores: integer nanoseconds, rounded
    to the nearest (Rerun's own float conversion truncates, which would put 0.05005 s at
    50049999 ns)."""
    return np.rint(np.asarray(t, float) * 1e9).astype(np.int64).astype("timedelta64[ns]")


RACES = ("inner", "outer")
SPECTRA = ("velocity", "envelope")
DEFECT_FAMILY = {"outer": "BPFO", "inner": "BPFI"}
# the fault-band families' colours, those of the figures (viz.figures.FAMILY_COLOURS)
BAND_RGB = {"fr": (127, 127, 127), "FTF": (148, 103, 189), "BSF": (44, 160, 44),
            "BPFO": (214, 39, 40), "BPFI": (31, 119, 180)}


def band_families(scenario):
    """The fault-band families drawn on the spectra: the shaft harmonics and the families of
    the scenario's defects (BPFO outer race, BPFI inner race; both for a healthy bearing)."""
    races = {d.race for d in scenario.defects} or set(RACES)
    return ["fr"] + [DEFECT_FAMILY[r] for r in ("outer", "inner") if r in races]


def ENTITIES(nb, defects=True, spectra=True, families=()):
    """The entity paths a recording of ``nb`` balls holds (without the leading slash);
    ``families``: the fault-band lines on the spectra (:func:`band_families`)."""
    out = ["ring/races", "ring/balls", "ring/load_key"]
    if defects:
        out.append("ring/defects")
    out += [f"forces/{race}/ball_{i}" for race in RACES for i in range(nb)]
    out += [f"forces/{race}/events" for race in RACES]
    out += ["events/log", *BODY_SIGNALS, "info"]
    if spectra:
        out += ["spectra/velocity", "spectra/envelope", "spectra/peaks"]
        out += [f"spectra/{kind}/{fam}" for kind in SPECTRA for fam in families]
    return out


# ------------------------------------------------------------------------------- fault bands

def spectrum_bands(result, fmax, fs=None, n_harmonics=None, n_sidebands=None):
    """The fault bands to label a spectrum with, up to ``fmax`` Hz
    (:meth:`solvers.result.Result.spectrum_bands`)."""
    return result.spectrum_bands(fmax, n_harmonics=n_harmonics, n_sidebands=n_sidebands)


# ------------------------------------------------------------------------------- colours

_BALL_PALETTE = np.array([
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
    (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207),
], dtype=np.uint8)

BODY_COLOURS = {"housing": (90, 170, 255), "shaft": (255, 170, 60)}
#: the fault-band markers' width on the spectra, a share of the band's width
BAND_MARKER_WIDTH = 0.15
#: how the time series are drawn when zoomed out: the min and the max of each pixel's samples,
#: so that peaks show at any zoom (Rerun's default averages them away)
AGGREGATION = "MinMax"

# load colour map: unloaded grey-blue -> green -> yellow -> red
_LOAD_ANCHORS = np.array([0.0, 0.35, 0.7, 1.0])
_LOAD_RGB = np.array([(150, 170, 200), (60, 200, 120), (250, 200, 40), (230, 30, 30)], float)


def ball_colour(i):
    """RGB of ball i in the force plots."""
    return tuple(int(c) for c in _BALL_PALETTE[i % len(_BALL_PALETTE)])


def load_colours(load, scale):
    """Packed RGBA (uint32, 0xRRGGBBAA) for contact loads ``load`` (N) on a 0 .. ``scale`` map."""
    x = np.clip(np.asarray(load, float).ravel() / scale, 0.0, 1.0)
    rgb = np.stack([np.interp(x, _LOAD_ANCHORS, _LOAD_RGB[:, k]) for k in range(3)], axis=1)
    rgb = np.rint(rgb).astype(np.uint32)
    return (rgb[:, 0] << 24) | (rgb[:, 1] << 16) | (rgb[:, 2] << 8) | np.uint32(255)


def _circle(radius, n=361):
    a = np.linspace(0.0, 2 * np.pi, n)
    return np.stack([radius * np.sin(a), -radius * np.cos(a)], axis=1)


def ring_xy(radius, angle):
    """Screen position (mm) of a point at ``radius`` (mm) and ``angle`` (rad, from +X, the top,
    clockwise on screen)."""
    return np.stack([radius * np.sin(angle), -radius * np.cos(angle)], axis=-1)


# ------------------------------------------------------------------------------- blueprint

def blueprint(exaggeration=DEFAULT_EXAGGERATION):
    """The default layout: ring view and event log | force plots and housing/shaft signals |
    spectra (with their fault-band lines) and peak table. ``sim_time`` is the selected
    timeline, paused at the start of the recording."""
    import rerun.blueprint as rrb

    signals = rrb.Tabs(
        rrb.TimeSeriesView(origin="/housing/v", name="Housing velocity (mm/s)"),
        rrb.TimeSeriesView(origin="/housing/a", name="Housing acceleration (m/s²)"),
        rrb.TimeSeriesView(origin="/housing/x", name="Housing displacement (µm)"),
        rrb.TimeSeriesView(origin="/shaft/v", name="Shaft velocity (mm/s)"),
        rrb.TimeSeriesView(origin="/shaft/a", name="Shaft acceleration (m/s²)"),
        rrb.TimeSeriesView(origin="/shaft/x", name="Shaft displacement (µm)"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(origin="/ring",
                                  name=f"Ring (ball offsets ×{exaggeration:g}, mm)"),
                rrb.TextLogView(origin="/events", name="Defect entries and exits"),
                row_shares=[3, 1],
            ),
            rrb.Vertical(
                # each race's plot holds its own defects' events (forces/<race>/events)
                rrb.TimeSeriesView(origin="/forces/outer", name="Outer-race contact forces (N)",
                                   plot_legend=rrb.PlotLegend(visible=False)),
                rrb.TimeSeriesView(origin="/forces/inner", name="Inner-race contact forces (N)",
                                   plot_legend=rrb.PlotLegend(visible=False)),
                signals,
            ),
            rrb.Vertical(
                rrb.BarChartView(origin="/spectra/velocity",
                                 name="Velocity spectrum, 1 kHz instrument (mm/s)"),
                rrb.BarChartView(origin="/spectra/envelope",
                                 name="Envelope spectrum of acceleration (m/s²)"),
                rrb.Tabs(rrb.TextDocumentView(origin="/spectra/peaks", name="Fault peaks"),
                         rrb.TextDocumentView(origin="/info", name="Scenario")),
            ),
            column_shares=[2, 3, 2],
        ),
        # paused: the viewer opens at the first sample, not following the end of the data
        rrb.TimePanel(timeline=TIMELINE, play_state="paused"),
        collapse_panels=True,
    )


# ------------------------------------------------------------------------------- observer

def _write_error(exc, path):
    """An OSError naming ``path`` for rerun's RuntimeError of a failed file write (its errno
    when rerun says it: ``(os error 28)``; a writer thread that died: the disk is full or a
    file-size limit was hit)."""
    import errno
    import re
    msg = str(exc)
    m = re.search(r"os error (\d+)", msg)
    code = int(m.group(1)) if m else errno.EIO
    why = os.strerror(code) if m else ("the disk is full or a file-size limit (ulimit -f) "
                                       "was reached")
    return OSError(code, f"the recording could not be written: {why} (rerun: {msg})",
                   str(path))


class RerunObserver:
    """Stream a simulation into an ``.rrd`` file while it runs (the :func:`solvers.simulate`
    observer protocol), or, through :func:`write_rrd`, a finished Result.

    Every ``chunk`` call goes straight out with ``send_columns`` (one call per entity); nothing
    of a chunk is kept, so memory stays bounded however long the run. The spectra, which need the
    whole signal, are logged by ``finish(result)``.

    Parameters
    ----------
    path : str or Path
        The ``.rrd`` file to write (replaced if it exists).
    exaggeration : float, optional
        Magnification of the ball radial offsets q_i in the ring view (default
        :data:`DEFAULT_EXAGGERATION` = 200).
    app_id : str
        Rerun application id.
    recording_id : str, optional
        Rerun recording id (default: a new UUID).
    ring_every : int
        Log the ring (ball and rotating-defect points) every ``ring_every``-th output sample
        (default 1: every sample, e.g. 20 kHz).
    load_scale : float, optional
        Contact load (N) that maps to red; default 4 x the static Q_max of the scenario.
    instrument_fs : float
        Rate of the instrument the velocity spectrum is taken at (default 1 kHz, the paper's).
    envelope_fmax : float
        Upper frequency of the logged envelope spectrum, Hz.
    spectra : bool
        Log the spectra and the peak table in ``finish``.
    with_blueprint : bool
        Store :func:`blueprint` in the file as its default layout.

    Examples
    --------
    >>> from solvers import simulate                                   # doctest: +SKIP
    >>> with RerunObserver("run.rrd") as obs:                          # doctest: +SKIP
    ...     r = simulate(duration=1.0, observer=obs)
    """

    def __init__(self, path, *, exaggeration=None, app_id="bearing_cy", recording_id=None,
                 ring_every=1, load_scale=None, instrument_fs=INSTRUMENT_FS, envelope_fmax=500.0,
                 spectra=True, with_blueprint=True):
        self.path = Path(path)
        self.exaggeration = float(DEFAULT_EXAGGERATION if exaggeration is None else exaggeration)
        if not (math.isfinite(self.exaggeration) and self.exaggeration >= 0):
            raise ValueError(f"exaggeration must be a finite number >= 0, got {exaggeration!r}")
        if not isinstance(ring_every, int) or ring_every < 1:
            raise ValueError(f"ring_every (samples) must be a positive integer, got {ring_every!r}")
        self.app_id = app_id
        self.recording_id = recording_id or str(uuid.uuid4())
        self.ring_every = ring_every
        self.load_scale = load_scale
        self.instrument_fs = float(instrument_fs)
        self.envelope_fmax = float(envelope_fmax)
        self.spectra = bool(spectra)
        self.with_blueprint = bool(with_blueprint)
        self._rec = None
        self._tmp = None
        self._n_samples = 0
        self._n_events = 0
        self._t_first = None

    # ----- protocol --------------------------------------------------------------------------
    def start(self, scenario, nb):
        import rerun as rr

        self.close()
        self.scenario, self.nb = scenario, int(nb)
        b = scenario.bearing
        self._r_pitch = 0.5 * b.D * 1e3                      # mm
        self._r_in, self._r_out = 0.5 * b.d_inner * 1e3, 0.5 * b.d_outer * 1e3
        self._r_ball = 0.5 * b.d * 1e3
        if self.load_scale is None:
            from bearing_cy.static import load_distribution
            qmax = load_distribution(scenario)["q_max"]
            self.load_scale = 4.0 * qmax if qmax > 0 else 100.0
        self._defects = list(scenario.defects)
        self._rotating = any(d.race == "inner" for d in self._defects)
        self._n_samples = 0
        self._n_events = 0
        self._t_first = None

        rec = rr.RecordingStream(self.app_id, recording_id=self.recording_id)
        # the recording goes to a temporary file next to the target, renamed onto it by
        # close(); abort() (an interrupted or failed run) removes it: no half-written .rrd. A
        # device or FIFO is written in place, a symbolic link followed (bearing_cy.plumbing.output)
        self._target = AtomicTarget(self.path)
        self._tmp = self._target.write_path
        try:
            rec.save(str(self._tmp), default_blueprint=blueprint(self.exaggeration)
                     if self.with_blueprint else None)
        except RuntimeError as e:
            self._drop_tmp()
            raise _write_error(e, self.path) from None
        self._rec = rec
        self._log_static()

    def chunk(self, t, y, f_in, f_out, acc_s, acc_h, events):
        import rerun as rr

        rec = self._rec
        if rec is None:
            raise RuntimeError("RerunObserver.chunk called before start (or after finish)")
        t = np.asarray(t, float)
        m, nb = t.shape[0], self.nb
        if m:
            y = np.asarray(y, float)
            f_in = np.asarray(f_in, float)
            f_out = np.asarray(f_out, float)
            idx = [rr.TimeColumn(TIMELINE, duration=to_ns(t))]
            for race, F in (("inner", f_in), ("outer", f_out)):
                for i in range(nb):
                    rec.send_columns(f"forces/{race}/ball_{i}", indexes=idx,
                                     columns=rr.Scalars.columns(scalars=F[:, i]))
            raw = {("housing", "displacement"): y[:, 1], ("shaft", "displacement"): y[:, 0],
                   ("housing", "velocity"): y[:, 3 + nb], ("shaft", "velocity"): y[:, 2 + nb],
                   ("housing", "acceleration"): np.asarray(acc_h, float),
                   ("shaft", "acceleration"): np.asarray(acc_s, float)}
            for ent, (body, qty, scale, _unit) in BODY_SIGNALS.items():
                rec.send_columns(ent, indexes=idx,
                                 columns=rr.Scalars.columns(scalars=raw[body, qty] * scale))
            self._log_ring(t, y[:, 2:2 + nb], np.maximum(f_in, f_out))
            self._n_samples += m
            if self._t_first is None:
                self._t_first = float(t[0])
        if events is not None and len(events):
            self._log_events(events)

    def finish(self, result):
        if self._rec is None:
            return
        # events the chunks did not carry (none from simulate; a safety net for other callers)
        if len(result.events) > self._n_events:
            self._log_events(result.events.select(np.arange(len(result.events)) >= self._n_events))
        if self.spectra:
            self._log_spectra(result)
        self._log_provenance(result)
        self.close()

    def _log_provenance(self, result):
        """``info/provenance``: what made the recording (bearing_cy.plumbing.provenance), as
        JSON text."""
        import json

        import rerun as rr
        doc = json.dumps(result.provenance(), indent=1, default=float)
        self._rec.log("info/provenance", rr.TextDocument(doc, media_type="text/plain"),
                      static=True)

    # ----- context manager -------------------------------------------------------------------
    def flush(self):
        """Write everything sent so far to the file (blocks until it is written)."""
        if self._rec is not None:
            self._rec.flush()

    def close(self):
        """Flush and close the file and move it onto ``path`` (idempotent). ``finish`` calls
        it."""
        rec, self._rec = self._rec, None
        if rec is not None:
            try:
                rec.flush()
                rec.disconnect()
            except RuntimeError as e:        # rerun's file writer failed (disk full, ulimit -f)
                self._drop_tmp()
                raise _write_error(e, self.path) from None
            except BaseException:
                self._drop_tmp()
                raise
            self._tmp = None
            target, self._target = getattr(self, "_target", None), None
            if target is not None:
                target.commit()

    def abort(self, exc=None):
        """Drop the recording: close it and delete the temporary file; ``path`` is untouched
        (:func:`solvers.simulate` calls it when the run raises, e.g. on Ctrl-C)."""
        rec, self._rec = self._rec, None
        try:
            if rec is not None:
                rec.disconnect()
        finally:
            self._drop_tmp()

    def _drop_tmp(self):
        self._tmp = None
        target, self._target = getattr(self, "_target", None), None
        if target is not None:
            target.discard()                 # a device written in place is left alone

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self.abort(exc)
        return False

    # ----- pieces ----------------------------------------------------------------------------
    def _log_band_lines(self, entity, bands, top, fmax):
        """The fault-band lines of a spectrum: per family a BarChart child of the spectrum's
        entity (so the spectrum's view shows it), one thin marker per band centre
        (:data:`BAND_MARKER_WIDTH` of the band's width, the band itself in the peak table), as
        tall as the spectrum's largest value and faint in the family's colour, so that the
        spectrum stays readable over it."""
        import rerun as rr
        height = top if top > 0 else 1.0
        for fam, (centres, widths) in band_lines(bands, band_families(self.scenario),
                                                 fmax).items():
            self._rec.log(f"{entity}/{fam}",
                          rr.BarChart(np.full(centres.size, height), abscissa=centres,
                                      widths=(widths * BAND_MARKER_WIDTH).astype(np.float32),
                                      color=(*BAND_RGB[fam], 90)), static=True)

    def _log_static(self):
        import rerun as rr

        rec, s, b = self._rec, self.scenario, self.scenario.bearing
        rec.log("ring/races", rr.LineStrips2D(
            [_circle(self._r_in), _circle(self._r_out)], radii=[0.15, 0.15],
            colors=[(200, 200, 200), (200, 200, 200)]), static=True)
        rec.log("ring/balls", rr.Points2D.from_fields(
            radii=np.full(self.nb, self._r_ball, np.float32),
            labels=[str(i) for i in range(self.nb)], show_labels=False), static=True)
        if self._defects:
            radii = [self._r_in if d.race == "inner" else self._r_out for d in self._defects]
            kw = dict(colors=[(255, 40, 200)] * len(self._defects), radii=[-6.0] * len(radii),
                      labels=[f"{d.race}-race defect {k}" for k, d in enumerate(self._defects)])
            if self._rotating:
                rec.log("ring/defects", rr.Points2D.from_fields(**kw), static=True)
            else:
                pos = ring_xy(np.asarray(radii), np.array([d.angle for d in self._defects]))
                rec.log("ring/defects", rr.Points2D(pos, **kw), static=True)
        for race in ("inner", "outer"):
            for i in range(self.nb):
                rec.log(f"forces/{race}/ball_{i}",
                        rr.SeriesLines(names=f"ball {i} {race} (N)", colors=ball_colour(i),
                                       widths=1.0, aggregation_policy=AGGREGATION),
                        static=True)
        for race in RACES:
            rec.log(f"forces/{race}/events",
                    rr.SeriesPoints(names=f"{race}-race defect entry/exit", colors=(255, 40, 200),
                                    markers="cross", marker_sizes=4.0), static=True)
        for ent, (body, qty, _scale, unit) in BODY_SIGNALS.items():
            rec.log(ent, rr.SeriesLines(names=f"{body} {qty} ({unit})", widths=1.0,
                                        colors=BODY_COLOURS[body],
                                        aggregation_policy=AGGREGATION), static=True)
        # the ball-load colour key under the ring: five swatches, labelled in N
        keys = np.linspace(0.0, 1.0, 5)
        y_key = self._r_out + 4.0 * self._r_ball               # a row under the ring
        pos = np.stack([-self._r_out + 2 * self._r_out * keys, np.full(keys.size, y_key)],
                       axis=1)
        rec.log("ring/load_key", rr.Points2D(
            pos.astype(np.float32), radii=np.full(keys.size, self._r_ball, np.float32),
            colors=load_colours(keys * self.load_scale, self.load_scale),
            labels=[f"{k * self.load_scale:.0f} N" for k in keys], show_labels=True),
            static=True)
        fr = s.frequencies()
        lines = [
            "### bearing_cy recording", "",
            f"- bearing **{b.name}**: {b.n_balls} balls, d = {b.d * 1e3:g} mm, "
            f"D = {b.D * 1e3:g} mm, clearance {b.clearance * 1e6:g} µm",
            f"- shaft speed {s.speed * 30 / math.pi:g} rpm, radial load {s.radial_load:.1f} N, "
            f"{'lubricated' if s.lubricated else 'dry'}",
            "- defects: " + (", ".join(f"{d.race} {d.width * 1e3:g} mm wide, "
                                       f"{d.depth * 1e3:g} mm deep at {math.degrees(d.angle):g}°"
                                       for d in s.defects) or "none"),
            "- characteristic frequencies (Hz): " +
            ", ".join(f"{k} {v:.2f}" for k, v in fr.items()), "",
            "#### Ring view", "",
            f"Ball centres at angle θ_i (cage) and radius D/2 + q_i × **{self.exaggeration:g}** "
            f"(radial offsets exaggerated); θ = 0 (+X, load-zone centre) at the top, clockwise. "
            f"Colour: contact load max(F_in, F_out), grey-blue 0 N → green → yellow → red at "
            f"{self.load_scale:.0f} N. Magenta: defects (an inner-race defect turns with the "
            f"shaft).", "",
            "#### Units", "",
            "forces N; x µm; v mm/s; a m/s²; velocity spectrum mm/s (1 kHz instrument); "
            "envelope spectrum m/s² (housing acceleration at the output rate).",
        ]
        rec.log("info", rr.TextDocument("\n".join(lines), media_type="text/markdown"), static=True)

    def _log_ring(self, t, q, load):
        import rerun as rr

        nb, k = self.nb, self.ring_every
        n0 = self._n_samples
        sel = np.nonzero((n0 + np.arange(t.shape[0])) % k == 0)[0]
        if sel.size == 0:
            return
        ts = t[sel]
        s = self.scenario
        theta = s.kinematics().ball_angles(ts)      # with slip (MODEL.md D13)
        r = self._r_pitch + q[sel] * (self.exaggeration * 1e3)
        pos = ring_xy(r, theta).reshape(-1, 2).astype(np.float32)
        cols = load_colours(load[sel], self.load_scale)
        idx = [rr.TimeColumn(TIMELINE, duration=to_ns(ts))]
        self._rec.send_columns("ring/balls", indexes=idx, columns=rr.Points2D.columns(
            positions=pos, colors=cols).partition(np.full(sel.size, nb)))
        if self._rotating:
            nd = len(self._defects)
            ang = np.empty((sel.size, nd))
            rad = np.empty(nd)
            for j, d in enumerate(self._defects):
                ang[:, j] = d.angle + (s.speed * ts if d.race == "inner" else 0.0)
                rad[j] = self._r_in if d.race == "inner" else self._r_out
            dpos = ring_xy(rad[None, :], ang).reshape(-1, 2).astype(np.float32)
            self._rec.send_columns("ring/defects", indexes=idx, columns=rr.Points2D.columns(
                positions=dpos).partition(np.full(sel.size, nd)))

    def _log_events(self, ev):
        """All events go to ``events/log``; those inside the output span (not the settling,
        which has no force trace) also go to ``forces/<race>/events``, the force plot of the
        race whose defect it is. Both carry the ``event`` sequence number (the index into
        Result.events)."""
        import rerun as rr

        n = len(ev)
        seq = self._n_events + np.arange(n)
        t_first = self._t_first
        inner = ev.race == 0
        before = np.where(inner, ev.f_in_before, ev.f_out_before)
        after = np.where(inner, ev.f_in_after, ev.f_out_after)
        texts = [f"{ev.label(j)} at t = {ev.t[j]:.9f} s "
                 f"({'F_in' if inner[j] else 'F_out'} {before[j]:.1f} -> {after[j]:.1f} N)"
                 + (" (settling)" if t_first is None or ev.t[j] < t_first else "")
                 for j in range(n)]
        # entries INFO, the strike on the trailing edge (ball path) WARN, exits DEBUG
        levels = np.array(["INFO" if k > 0 else ("WARN" if k == 0 else "DEBUG")
                           for k in ev.kind])
        texts = np.array(texts, dtype=object)
        in_span = np.zeros(n, bool) if t_first is None else ev.t >= t_first
        # the settling's events on the event timeline only (their time is in their text):
        # on sim_time they would start the timeline before the first sample, where the viewer
        # opens with an empty ring
        if (~in_span).any():
            self._rec.send_columns(
                "events/log", indexes=[rr.TimeColumn(EVENT_TIMELINE, sequence=seq[~in_span])],
                columns=rr.TextLog.columns(text=list(texts[~in_span]),
                                           level=list(levels[~in_span])))
        if in_span.any():
            self._rec.send_columns(
                "events/log",
                indexes=[rr.TimeColumn(TIMELINE, duration=to_ns(ev.t[in_span])),
                         rr.TimeColumn(EVENT_TIMELINE, sequence=seq[in_span])],
                columns=rr.TextLog.columns(text=list(texts[in_span]),
                                           level=list(levels[in_span])))
        for code, race in enumerate(RACES):               # race 0 inner, 1 outer
            keep = in_span & (ev.race == code)
            if keep.any():
                self._rec.send_columns(
                    f"forces/{race}/events",
                    indexes=[rr.TimeColumn(TIMELINE, duration=to_ns(ev.t[keep])),
                             rr.TimeColumn(EVENT_TIMELINE, sequence=seq[keep])],
                    columns=rr.Scalars.columns(scalars=after[keep]))
        self._n_events += n

    def _log_spectra(self, result):
        import rerun as rr

        rec = self._rec
        md = ["### Fault peaks", "",
              f"Significant lines only (bearing_cy.signals.spectra.peak_table: at least "
              f"{DEFAULT_PROMINENCE_DB:g} dB over the local median floor, not the leakage of a "
              f"stronger line), labelled with the bands of viz.rerun_log.spectrum_bands "
              f"(BPFI ± 2 fr, BSF ± FTF). Amplitudes 0-pk.", ""]
        fsi = self.instrument_fs
        try:
            f, A = result.spectrum(fs=fsi)
            rec.log("spectra/velocity", rr.BarChart(A, abscissa=f, color=(90, 170, 255)),
                    static=True)
            bands = spectrum_bands(result, fsi / 2, fsi)
            self._log_band_lines("spectra/velocity", bands, float(A.max()), fsi / 2)
            md += _peak_md(f"Velocity spectrum at {fsi:g} Hz (mm/s), df = {f[1] - f[0]:.3g} Hz",
                           peak_table(f, A, bands))
        except Exception as exc:  # too short a record, failed run: say so, keep the file
            md += [f"velocity spectrum unavailable: {exc}", ""]
        try:
            f, A = result.envelope_spectrum()
            keep = f <= self.envelope_fmax
            rec.log("spectra/envelope", rr.BarChart(A[keep], abscissa=f[keep],
                                                    color=(255, 170, 60)), static=True)
            bands = spectrum_bands(result, self.envelope_fmax, result.fs)
            self._log_band_lines("spectra/envelope", bands, float(A[keep].max()),
                                 self.envelope_fmax)
            md += _peak_md(f"Envelope spectrum of housing acceleration (m/s²), "
                           f"df = {f[1] - f[0]:.3g} Hz",
                           peak_table(f[keep], A[keep], bands))
        except Exception as exc:
            md += [f"envelope spectrum unavailable: {exc}", ""]
        try:
            d = result.diagnose(fs=12000.0 if result.fs >= 12000.0 else None)
            md += ["#### Diagnosis (housing acceleration, bearing_cy.signals.diagnosis)", "",
                   "```", d.summary(), "```", ""]
        except Exception as exc:
            md += [f"diagnosis unavailable: {exc}", ""]
        fr = result.scenario.frequencies()
        md += ["Characteristic frequencies (Hz): " +
               ", ".join(f"{k} {v:.2f}" for k, v in fr.items())]
        rec.log("spectra/peaks", rr.TextDocument("\n".join(md), media_type="text/markdown"),
                static=True)


def band_lines(bands, families, fmax):
    """{family: (centres, widths)} of the carrier bands (harmonics; sidebands left out) of
    ``families`` up to ``fmax`` Hz: the fault-band lines of a spectrum, Hz."""
    out = {}
    for fam in families:
        sel = [b for b in bands if b.family == fam and b.centre <= fmax
               and "+" not in b.label and "-" not in b.label]
        if sel:
            out[fam] = (np.array([b.centre for b in sel]), np.array([b.hi - b.lo for b in sel]))
    return out


def _peak_md(title, table, top=12):
    rows = [f"#### {title}", "", "| band | f (Hz) | amplitude (0-pk) | SNR (dB) |",
            "|---|---:|---:|---:|"]
    rows += [f"| {p['label']} | {p['freq_hz']:.1f} | {p['amplitude']:.4g} | {p['snr_db']:.1f} |"
             for p in table[:top]]
    if not table:
        rows.append("| (no significant line) | | | |")
    return rows + [""]


# ------------------------------------------------------------------------------- write_rrd

def write_rrd(result, path, *, exaggeration=None, app_id="bearing_cy", chunk=4096, **options):
    """Write a finished :class:`~solvers.result.Result` to an ``.rrd`` file.

    It goes through the same code as streaming (:class:`RerunObserver`), in chunks of ``chunk``
    samples, so a streamed recording and a written one hold the same data.

    Parameters
    ----------
    result : solvers.result.Result
    path : str or Path
    exaggeration : float, optional
        Magnification of the ball radial offsets (default 200).
    app_id : str
    chunk : int
        Samples per ``send_columns`` call.
    **options
        More :class:`RerunObserver` options (``ring_every``, ``load_scale``, ``recording_id``,
        ``instrument_fs``, ``envelope_fmax``, ``spectra``, ``with_blueprint``).

    Returns
    -------
    Path

    Examples
    --------
    >>> import os, tempfile
    >>> from solvers import simulate
    >>> from viz import write_rrd
    >>> r = simulate(duration=0.01, settle=0.0)
    >>> p = write_rrd(r, os.path.join(tempfile.mkdtemp(), "run.rrd"))
    >>> p.stat().st_size > 0
    True
    """
    if not isinstance(chunk, int) or chunk < 1:
        raise ValueError(f"chunk (samples) must be a positive integer, got {chunk!r}")
    obs = RerunObserver(path, exaggeration=exaggeration, app_id=app_id, **options)
    with obs:
        obs.start(result.scenario, result.nb)
        m = len(result.t)
        ev = result.events
        done = 0
        for a in range(0, m, chunk):
            b = min(a + chunk, m)
            upto = len(ev) if b == m else int(np.searchsorted(ev.t, result.t[b - 1], "right"))
            upto = max(upto, done)
            new = ev.select((np.arange(len(ev)) >= done) & (np.arange(len(ev)) < upto))
            done = upto
            obs.chunk(result.t[a:b], result.y[a:b], result.f_in[a:b], result.f_out[a:b],
                      result.acc[a:b, 0], result.acc[a:b, 1], new)
        obs.finish(result)
    return Path(path)
