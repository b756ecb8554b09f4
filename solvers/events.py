"""The event log: every defect entry and exit of a run, one row per event.

Every integrator reports its events as an :class:`EventLog` (the compiled CVODE driver's dict is
converted by :func:`solvers.integrators.make_integrator`).
"""
from __future__ import annotations

import numpy as np

EVENT_FIELDS = ("t", "ball", "defect", "race", "kind", "f_in_before", "f_in_after",
                "f_out_before", "f_out_after")
_INT_FIELDS = ("ball", "defect", "race", "kind")


class EventLog:
    """Defect entries and exits: equal-length arrays, one row per event, sorted by time.

    Fields: ``t`` (s), ``ball``, ``defect`` (index into the scenario's defects), ``race``
    (0 inner, 1 outer), ``kind`` (+1 entry, -1 exit), and that ball's contact forces (N)
    ``f_in_before``, ``f_in_after``, ``f_out_before``, ``f_out_after``.

    Examples
    --------
    >>> from solvers.events import EventLog
    >>> ev = EventLog.from_rows([(0.1, 0, 0, 1, 1, 10.0, 0.0, 10.0, 0.0)])
    >>> len(ev), float(ev.t[0]), ev.label(0)
    (1, 0.1, 'ball 0 enters outer-race defect 0')
    """

    def __init__(self, **arrays):
        n = None
        for f in EVENT_FIELDS:
            a = np.asarray(arrays.get(f, ()), dtype=int if f in _INT_FIELDS else float)
            a = a.reshape(-1).copy()
            if n is None:
                n = a.shape[0]
            elif a.shape[0] != n:
                raise ValueError(f"EventLog: field {f} has {a.shape[0]} rows, expected {n}")
            setattr(self, f, a)

    @classmethod
    def from_rows(cls, rows):
        rows = list(rows)
        if not rows:
            return cls()
        cols = list(zip(*rows))
        return cls(**{f: cols[i] for i, f in enumerate(EVENT_FIELDS)})

    @classmethod
    def from_dict(cls, d):
        return cls(**{f: d[f] for f in EVENT_FIELDS if f in d})

    @classmethod
    def concat(cls, logs):
        logs = [lg for lg in logs if len(lg)]
        if not logs:
            return cls()
        return cls(**{f: np.concatenate([getattr(lg, f) for lg in logs]) for f in EVENT_FIELDS})

    def __len__(self):
        return self.t.shape[0]

    def select(self, mask):
        return EventLog(**{f: getattr(self, f)[mask] for f in EVENT_FIELDS})

    def as_dict(self):
        return {f: getattr(self, f).copy() for f in EVENT_FIELDS}

    def label(self, i):
        race = "inner" if self.race[i] == 0 else "outer"
        verb = "enters" if self.kind[i] > 0 else "leaves"
        return f"ball {self.ball[i]} {verb} {race}-race defect {self.defect[i]}"

    def __repr__(self):
        return f"EventLog({len(self)} events)"
