"""Peak contact forces of a run, resolved finer than the output grid (issue 11).

Output samples at 20 kHz are 50 us apart; a defect impact builds and decays in tens to hundreds
of microseconds. :func:`simulate` therefore adds a fine local grid (every
:data:`FINE_DT` s) from each defect entry to :data:`TAIL` s after the exit, known in closed
form from the kinematics (:func:`bearing_cy.defects.crossing_times`), and hands those extra
rows, together with the output rows and the event log, to a :class:`PeakTracker`; the extra rows
are not kept. On the ball path the largest force on the defective ball builds over about 0.3 ms
after the strike, up to ~0.6 ms after the exit (the contact re-forms as the trailing edge lifts
the ball); on the rectangle it
is the force jump at the exit itself, which the event log records exactly (``f_*_after``). The
peak of the fine samples is refined by the parabola through the three samples around it.
"""
from __future__ import annotations

import numpy as np
from bearing_cy.defects import crossing_times
from bearing_cy.kinematics import crossings, spin_ratio
from bearing_cy import hertz

FINE_DT = 2e-6     # s: 17 samples per period of the balls' ~30 kHz contact modes
TAIL = 1e-3        # s after each exit: the strike's response peaks up to ~0.6 ms after the
#                    exit (1 mm outer, 22 kg, the balls held on the outer race by their
#                    centrifugal force: the ball re-forms its contact as the trailing edge
#                    lifts it)


def fine_times(scenario, t0, t1, dt=FINE_DT, tail=TAIL):
    """Times (s) of the fine grid in (t0, t1]: every ``dt`` from each defect entry to ``tail``
    after its exit (sorted, unique). With slip or a ball defect the crossings come from the
    root solve on the ball angles (:func:`bearing_cy.kinematics.crossings`), else in closed
    form."""
    if not scenario.defects or t1 <= t0:
        return np.zeros(0)
    b = scenario.bearing
    lead = 2.0 * max(d.half_angle(b) for d in scenario.defects)
    w = min((spin_ratio(b) * scenario.omega_c if d.race == "ball" else
             abs(scenario.omega_c - (scenario.speed if d.race == "inner" else 0.0)))
            for d in scenario.defects)
    if scenario.options.slip > 0.0:
        w *= 1.0 - 2.0 * scenario.options.slip      # the wander's slower passages
    span = lead / w + tail                       # longest passage plus the tail
    if scenario.options.slip > 0.0 or any(d.race == "ball" for d in scenario.defects):
        ct = crossings(scenario, max(0.0, t0 - span), t1, profile="step")
    else:
        ct = crossing_times(scenario.defects, b, scenario.speed, scenario.omega_c,
                            max(0.0, t0 - span), t1, scenario.theta0, profile="step")
        ct["race"] = np.array([0 if scenario.defects[k].race == "inner" else 1
                               for k in ct["defect"]], dtype=int)
    windows = []
    open_ = {}
    for t, bl, k, rc, kind in zip(ct["t"], ct["ball"], ct["defect"], ct["race"], ct["kind"]):
        if kind > 0:
            open_[(bl, k, rc)] = t
        else:
            windows.append((open_.pop((bl, k, rc), t - lead / w), t + tail))
    windows += [(t, t1) for t in open_.values()]
    out = []
    for a, bb in windows:
        a, bb = max(a, t0), min(bb, t1)
        if bb > a:
            out.append(np.arange(np.ceil(a / dt), np.floor(bb / dt) + 1) * dt)
    if not out:
        return np.zeros(0)
    ft = np.unique(np.concatenate(out))
    return ft[(ft > t0) & (ft <= t1)]


def merge(t_out, fine):
    """Merged increasing times and the mask of the output rows in them (fine times within
    1e-12 s of an output time are dropped)."""
    if not len(fine):
        return t_out, np.ones(len(t_out), dtype=bool)
    idx = np.searchsorted(t_out, fine)
    near = np.zeros(len(fine), dtype=bool)
    for off in (-1, 0):
        j = np.clip(idx + off, 0, len(t_out) - 1)
        near |= np.abs(t_out[j] - fine) <= 1e-12
    fine = fine[~near]
    tt = np.concatenate([t_out, fine])
    order = np.argsort(tt, kind="stable")
    is_out = np.concatenate([np.ones(len(t_out), bool), np.zeros(len(fine), bool)])[order]
    return tt[order], is_out


class PeakTracker:
    """The largest contact force seen after ``t_from``: over sample rows (output and fine) and
    over the event log's forces just before and after each flip."""

    def __init__(self, t_from=0.0):
        self.t_from = float(t_from)
        self.f = 0.0
        self.t = float("nan")
        self.ball = -1
        self.race = -1
        self.source = None

    def _take(self, f, t, ball, race, source):
        if f > self.f:
            self.f, self.t, self.ball, self.race, self.source = (float(f), float(t), int(ball),
                                                               int(race), source)

    def rows(self, t, f_in, f_out, source="samples"):
        """Sample rows: times (m,), forces (m, nb) inner and outer (N)."""
        t = np.asarray(t)
        keep = t > self.t_from
        if not np.any(keep):
            return
        t = t[keep]
        for race, F in ((0, np.asarray(f_in)[keep]), (1, np.asarray(f_out)[keep])):
            if not F.size:
                continue
            i, b = np.unravel_index(int(np.argmax(F)), F.shape)
            f = F[i, b]
            if 0 < i < len(t) - 1 and F[i - 1, b] < f and F[i + 1, b] < f:
                f, tp = _parabola(t[i - 1:i + 2], F[i - 1:i + 2, b])
            else:
                tp = t[i]
            self._take(f, tp, b, race, source)

    def events(self, ev):
        """An :class:`~solvers.result.EventLog` (the forces at each flip, N)."""
        if not len(ev):
            return
        sel = ev.t > self.t_from
        for race, names in ((0, ("f_in_before", "f_in_after")), (1, ("f_out_before",
                                                                      "f_out_after"))):
            for nm in names:
                v = getattr(ev, nm)[sel]
                if v.size:
                    j = int(np.argmax(v))
                    self._take(v[j], ev.t[sel][j], ev.ball[sel][j], race, "events")

    def as_dict(self):
        return {"f": self.f, "t": self.t, "ball": self.ball, "race": self.race,
                "source": self.source, "t_from": self.t_from, "fine_dt": FINE_DT}


def _parabola(t, f):
    """Vertex of the parabola through three samples (the peak between them)."""
    t0, t1, t2 = t
    f0, f1, f2 = f
    d = (t0 - t1) * (t0 - t2) * (t1 - t2)
    a = (t2 * (f1 - f0) + t1 * (f0 - f2) + t0 * (f2 - f1)) / d
    b = (t2 * t2 * (f0 - f1) + t1 * t1 * (f2 - f0) + t0 * t0 * (f1 - f2)) / d
    if a >= 0:
        return f1, t1
    tv = -b / (2 * a)
    if not t0 <= tv <= t2:
        return f1, t1
    c = f1 - a * t1 * t1 - b * t1
    return max(f1, a * tv * tv + b * tv + c), tv


def impacts(result):
    """``peak_force_n`` (N), the largest contact force after settling, ``peak_stress_pa``
    (Pa), its Hertz maximum pressure 3 Q / (2 pi a b) on the contact ellipse of its race
    (:func:`bearing_cy.hertz.max_pressure`), and where: ``t`` (s), ``ball``, ``race``
    ("inner" / "outer")."""
    pk = result.peak if result.peak else None
    if pk is None:
        tr = PeakTracker(result.options.get("settle", 0.0) if result.options else 0.0)
        if len(result.t):
            tr.rows(result.t, result.f_in, result.f_out)
        tr.events(result.events)
        pk = tr.as_dict()
    s = result.scenario
    race = "inner" if pk["race"] == 0 else "outer"
    f = float(pk["f"])
    stress = float(hertz.max_pressure(hertz.contact(s.bearing, race), f, s.bearing.e_prime)) \
        if f > 0 else 0.0
    out = {"peak_force_n": f, "peak_stress_pa": stress, "t": pk["t"], "ball": pk["ball"],
           "race": race if pk["ball"] >= 0 else None}
    settle = result.options.get("settle", 0.0) if result.options else 0.0
    out.update(strike_jitter(result.events, settle, len(s.defects)))
    return out


def strike_jitter(events, t_from=0.0, n_defects=None):
    """The impact-spacing jitter of an event log (MODEL.md D13): std / mean of the intervals
    between successive strikes after ``t_from`` (s).

    A strike is a centre event (kind 0: the ball strikes the trailing edge on the ball path);
    on the rectangle (no centre events) the entries stand for them. The intervals are taken per
    defect, over its strikes by every ball and at every race in time order (a race defect: the
    balls passing it one after another; a ball defect: its pit meeting the outer and the inner
    race in turn), each divided by that defect's mean interval; ``jitter`` pools these
    normalised intervals of all defects (one defect: its std / mean). A defect with fewer than
    3 strikes has no jitter (None). Values are rounded to 1e-9, the resolution the event
    times give (located to about 1e-12 s, intervals of about 1e-2 s).

    Returns
    -------
    dict
        ``jitter`` (fraction or None), ``jitter_by_defect`` (list, fraction or None),
        ``strikes`` (count after ``t_from``), ``strike_interval_s`` (list: each defect's mean
        interval, s, or None).
    """
    ev = events
    nd = n_defects if n_defects is not None else (int(ev.defect.max()) + 1 if len(ev) else 0)
    if not len(ev):
        return {"jitter": None, "jitter_by_defect": [None] * nd, "strikes": 0,
                "strike_interval_s": [None] * nd}
    late = ev.t >= t_from
    kind = 0 if np.any(ev.kind == 0) else 1
    pooled, per, means, count = [], [], [], 0
    for k in range(nd):
        t = np.sort(ev.t[late & (ev.kind == kind) & (ev.defect == k)])
        count += len(t)
        if len(t) < 3:
            per.append(None)
            means.append(None)
            continue
        d = np.diff(t)
        m = float(np.mean(d))
        per.append(float(np.std(d) / m))
        means.append(m)
        pooled.append(d / m)
    jit = float(np.std(np.concatenate(pooled))) if pooled else None
    # event times are located to ~1e-12 s against intervals of ~1e-2 s: below 1e-9 the
    # spread is the root finder's, not the kinematics' (slip 0 reads 0)
    per = [None if v is None else round(v, 9) for v in per]
    jit = None if jit is None else round(jit, 9)
    return {"jitter": jit, "jitter_by_defect": per, "strikes": int(count),
            "strike_interval_s": means}
