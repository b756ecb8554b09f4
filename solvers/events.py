"""The event log: every defect entry and exit of a run, one row per event.

Every integrator reports its events as an :class:`EventLog` (the compiled CVODE driver's dict is
converted by :func:`solvers.integrators.make_integrator`).

A run's log starts at t = 0, so it holds the events of the settling time too (a ball inside a
defect at the first output sample entered it then, and the dataset labels need that entry);
:attr:`EventLog.settling` marks them, against the log's :attr:`~EventLog.settle` time, which
:class:`solvers.result.Result` sets from the run (``Result.t`` starts after it).
"""
from __future__ import annotations

import numpy as np

EVENT_FIELDS = ("t", "ball", "defect", "race", "kind", "f_in_before", "f_in_after",
                "f_out_before", "f_out_after")
_INT_FIELDS = ("ball", "defect", "race", "kind")
EVENT_UNITS = {"t": "s", "ball": "", "defect": "", "race": "0 inner, 1 outer",
               "kind": "+1 entry, 0 centre pass (the strike on the trailing edge), -1 exit", "f_in_before": "N", "f_in_after": "N",
               "f_out_before": "N", "f_out_after": "N", "settling": "t < settle"}
#: the names of the race codes (0, 1) and of the kind codes (-1, 0, +1) in ``to_pandas``
RACE_NAMES = ("inner", "outer")
KIND_NAMES = ("exit", "strike", "entry")


class EventLog:
    """Defect entries and exits: equal-length arrays, one row per event, sorted by time.

    Fields: ``t`` (s), ``ball``, ``defect`` (index into the scenario's defects), ``race``
    (0 inner, 1 outer), ``kind`` (+1 entry, 0 the pass of the defect centre, where on the ball
    path the ball strikes the trailing edge, -1 exit), and that ball's contact forces (N)
    ``f_in_before``, ``f_in_after``, ``f_out_before``, ``f_out_after``.

    ``settle`` (s, default 0) is the end of the run's settling time: the events before it
    (:attr:`settling`) happened before the first output sample. A Result's log has it set.

    Examples
    --------
    >>> from solvers.events import EventLog
    >>> ev = EventLog.from_rows([(0.1, 0, 0, 1, 1, 10.0, 0.0, 10.0, 0.0),
    ...                          (0.3, 0, 0, 1, -1, 0.0, 12.0, 0.0, 12.0)], settle=0.2)
    >>> len(ev), float(ev.t[0]), ev.label(0)
    (2, 0.1, 'ball 0 enters outer-race defect 0')
    >>> ev.settling.tolist()
    [True, False]
    >>> ev.to_pandas()[["t", "ball", "race", "kind", "settling"]]   # doctest: +NORMALIZE_WHITESPACE
             t  ball   race   kind  settling
    event
    0      0.1     0  outer  entry      True
    1      0.3     0  outer   exit     False
    """

    def __init__(self, settle=0.0, **arrays):
        self.settle = float(settle)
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
    def from_rows(cls, rows, settle=0.0):
        rows = list(rows)
        if not rows:
            return cls(settle)
        cols = list(zip(*rows))
        return cls(settle, **{f: cols[i] for i, f in enumerate(EVENT_FIELDS)})

    @classmethod
    def from_dict(cls, d, settle=0.0):
        return cls(settle, **{f: d[f] for f in EVENT_FIELDS if f in d})

    @classmethod
    def concat(cls, logs):
        logs = list(logs)
        settle = logs[0].settle if logs else 0.0
        logs = [lg for lg in logs if len(lg)]
        if not logs:
            return cls(settle)
        return cls(settle, **{f: np.concatenate([getattr(lg, f) for lg in logs])
                              for f in EVENT_FIELDS})

    def __len__(self):
        return self.t.shape[0]

    @property
    def settling(self):
        """Boolean mask of the events during settling (``t < settle``), before the first
        output sample of the run."""
        return self.t < self.settle

    def select(self, mask):
        return EventLog(self.settle, **{f: getattr(self, f)[mask] for f in EVENT_FIELDS})

    def to_pandas(self):
        """The log as a :class:`pandas.DataFrame`, one row per event, indexed by ``event``
        (the sequence number, as the Rerun recordings' ``event`` timeline), with the fields as
        columns and ``settling`` (bool, see :attr:`settling`); units in ``df.attrs["units"]``
        and the settling time (s) in ``df.attrs["settle"]``."""
        import pandas as pd
        cols = {f: getattr(self, f) for f in EVENT_FIELDS}
        # race and kind by name (categorical); the codes stay on the log (self.race, self.kind)
        cols["race"] = pd.Categorical.from_codes(np.asarray(self.race, dtype=np.int64),
                                                 categories=list(RACE_NAMES))
        cols["kind"] = pd.Categorical.from_codes(np.asarray(self.kind, dtype=np.int64) + 1,
                                                 categories=list(KIND_NAMES))
        df = pd.DataFrame({**cols, "settling": self.settling},
                          index=pd.RangeIndex(len(self), name="event"))
        df.attrs["units"] = {**EVENT_UNITS, "race": "category", "kind": "category"}
        df.attrs["settle"] = self.settle
        return df

    def as_dict(self):
        return {f: getattr(self, f).copy() for f in EVENT_FIELDS}

    def label(self, i):
        race = "inner" if self.race[i] == 0 else "outer"
        k = self.kind[i]
        verb = "enters" if k > 0 else ("strikes the trailing edge of" if k == 0 else "leaves")
        return f"ball {self.ball[i]} {verb} {race}-race defect {self.defect[i]}"

    def __repr__(self):
        n_set = int(self.settling.sum())
        return f"EventLog({len(self)} events, {n_set} during settling)"
