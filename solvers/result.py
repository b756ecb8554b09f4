"""The one result type every solver returns."""
from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np

from .events import EventLog


def _column(a, j):
    """Column ``j`` of a 2-D array; of a streamed file's memory map it is read block by block
    (:func:`solvers.npyfile.read_column`), never through the map: a mapped page the process
    touched counts in its memory, so a long run would grow it."""
    if isinstance(a, np.memmap) and getattr(a, "filename", None) and a.ndim == 2:
        from .npyfile import read_column
        return read_column(a.filename, j)
    return a[:, j]


def _whole(a):
    """A 1-D array; a streamed file's memory map read block by block (see :func:`_column`)."""
    if isinstance(a, np.memmap) and getattr(a, "filename", None) and a.ndim == 1:
        from .npyfile import read_column
        return read_column(a.filename)
    return a


@dataclass
class Result:
    """Outcome of :func:`solvers.simulate`, whatever the solver (like SciPy's OdeResult).

    Attributes
    ----------
    t : ndarray (m,)
        Output times, s: ``settle + k / output_rate``, k = 1 .. m (the settling time is not
        in it).
    y : ndarray (m, n)
        States ``[X_s, X_h, q_0.., V_s, V_h, v_0.., (P_in_0.., P_out_0..)]`` (m, m/s, N): the
        film forces only with the film element (lubricated, ``film_coupling="series"``).
    f_in, f_out : ndarray (m, nb)
        Per-ball inner and outer contact forces, N.
    acc : ndarray (m, 2)
        Shaft and housing accelerations along X, m/s^2.
    events : EventLog
        Every defect entry and exit from t = 0: those of the settling time are kept (a ball
        inside a defect at the first sample entered it then) and marked,
        ``events.settling`` (``t < settle``; ``events.settle`` is the run's settling time).
        ``stats["events"]`` counts them all.
    stats : dict
        ``steps, rhs_evals, jac_evals, root_evals, events, err_test_fails, newton_fails,
        wall_s``.
    status : int
        0 on success; the SUNDIALS return flag (or a negative code) on failure.
    message : str
        The flag's name and meaning.
    success : bool
    solver : str
    scenario : bearing_cy.scenario.Scenario

    Examples
    --------
    >>> from solvers import simulate
    >>> r = simulate(duration=0.2, settle=0.0)
    >>> r.v_h.shape, r.f_out.shape, len(r.events) > 0
    ((4000,), (4000, 8), True)
    >>> t, v = r.sensor("velocity", fs=1000.0)      # the 1 kHz instrument, anti-aliased
    >>> len(v)
    200
    >>> df = r.to_pandas()                           # time-indexed, SI, units in df.attrs
    >>> df.index.name, df.attrs["units"]["v_h"], df["f_out_3"].shape
    ('t', 'm/s', (4000,))
    """

    t: np.ndarray
    y: np.ndarray
    f_in: np.ndarray
    f_out: np.ndarray
    acc: np.ndarray
    events: EventLog
    stats: dict
    status: int
    message: str
    solver: str
    scenario: object
    options: dict = field(default_factory=dict)
    peak: dict = field(default_factory=dict)

    @property
    def impacts(self) -> dict:
        """The run's largest contact force after settling and its Hertz stress.

        ``peak_force_n`` (N), ``peak_stress_pa`` (Pa, 3 Q / (2 pi a b) on that race's contact
        ellipse), ``t`` (s), ``ball``, ``race``. :func:`~solvers.simulate` finds the peak on a
        fine grid (2 us) around every defect passage as well as on the outputs and the event
        log (:mod:`solvers.impacts`); a Result without that record (built by hand) uses its
        outputs and events only."""
        from .impacts import impacts
        return impacts(self)

    def __post_init__(self):
        # the event log knows where the settling ends, to mark its events (EventLog.settling)
        settle = self.options.get("settle") if isinstance(self.options, dict) else None
        if settle is not None and isinstance(self.events, EventLog):
            self.events.settle = float(settle)

    @property
    def success(self) -> bool:
        return self.status >= 0

    @property
    def nb(self) -> int:
        return self.f_in.shape[1]

    # ----- state views ------------------------------------------------------------------------
    @property
    def x_s(self):
        return _column(self.y, 0)

    @property
    def x_h(self):
        return _column(self.y, 1)

    @property
    def q(self):
        return self.y[:, 2:2 + self.nb]

    @property
    def v_s(self):
        return _column(self.y, 2 + self.nb)

    @property
    def v_h(self):
        return _column(self.y, 3 + self.nb)

    @property
    def qdot(self):
        return self.y[:, 4 + self.nb:4 + 2 * self.nb]

    @property
    def film_in(self):
        """Film forces of the inner contacts (the film states), N, (m, nb); None without the
        film element."""
        nb = self.nb
        return self.y[:, 4 + 2 * nb:4 + 3 * nb] if self.y.shape[1] > 4 + 2 * nb else None

    @property
    def film_out(self):
        """Film forces of the outer contacts, N, (m, nb); None without the film element."""
        nb = self.nb
        return self.y[:, 4 + 3 * nb:4 + 4 * nb] if self.y.shape[1] > 4 + 2 * nb else None

    def film_compression(self, race="outer"):
        """Film compressions z (m), (m, nb), of the ``race`` contacts: z(P) of each film force
        (docs/model.md §5); None without the film element."""
        P = self.film_in if race == "inner" else self.film_out
        if P is None:
            return None
        return self.scenario.kernel().film_compression(race, P)[0]

    @property
    def a_s(self):
        return _column(self.acc, 0)

    @property
    def a_h(self):
        return _column(self.acc, 1)

    @property
    def theta(self):
        """Ball angles, rad, (m, nb): with the scenario's slip (MODEL.md D13)."""
        return self.scenario.kinematics().ball_angles(np.asarray(self.t))

    @property
    def fs(self) -> float:
        """Output rate, Hz (from the first 4096 output times: the grid is uniform)."""
        t = np.asarray(self.t[:4097])
        return 1.0 / float(np.median(np.diff(t))) if len(t) > 1 else float("nan")

    # ----- signals and spectra ----------------------------------------------------------------
    def signal(self, quantity="velocity", body="housing"):
        """Raw output-rate signal along X: ``displacement`` (m), ``velocity`` (m/s) or
        ``acceleration`` (m/s^2) of the ``housing`` (the sensor, MODEL.md D8) or ``shaft``."""
        idx = {"housing": (1, 3 + self.nb, 1), "shaft": (0, 2 + self.nb, 0)}[body]
        if quantity == "displacement":
            return _column(self.y, idx[0])
        if quantity == "velocity":
            return _column(self.y, idx[1])
        if quantity == "acceleration":
            return _column(self.acc, idx[2])
        raise ValueError(f"quantity = {quantity!r}; choose displacement, velocity or acceleration")

    def sensor(self, quantity="velocity", fs=1000.0, n=None, body="housing"):
        """The sensor signal at an instrument rate, through an anti-alias filter (MODEL.md D8).

        Parameters
        ----------
        quantity : str
            ``displacement``, ``velocity`` or ``acceleration``.
        fs : float
            Instrument rate, Hz (the paper's: 1 kHz).
        n : int or None
            Keep the last n samples (the paper's: 4096); None keeps all.

        Returns
        -------
        t, x : ndarrays
        """
        from bearing_cy.signals.spectra import decimate_to
        x = decimate_to(self.signal(quantity, body), self.fs, fs)
        t = self.t[0] + np.arange(x.shape[0]) / fs
        if n is not None:
            if n > x.shape[0]:
                raise ValueError(f"n = {n} samples asked, but only {x.shape[0]} exist at {fs:g} "
                                 f"Hz; simulate at least {n / fs:g} s")
            t, x = t[-n:], x[-n:]
        return t, x

    def spectrum(self, fs=None, window="hann", n=None):
        """Velocity amplitude spectrum of the housing, mm/s (f in Hz). ``fs`` None: at the
        output rate; else through the instrument at ``fs``."""
        from bearing_cy.signals.spectra import amplitude_spectrum
        if fs is None:
            x, rate = self.v_h, self.fs
        else:
            _, x = self.sensor("velocity", fs, n)
            rate = fs
        f, A = amplitude_spectrum(x * 1e3, rate, window=window)
        return f, A

    def envelope_spectrum(self, quantity="acceleration", fs=None, band=None):
        """Envelope spectrum of the housing signal (default: acceleration, as an accelerometer
        gives) in the signal's unit."""
        from bearing_cy.signals.spectra import envelope_spectrum
        if fs is None:
            x, rate = self.signal(quantity), self.fs
        else:
            _, x = self.sensor(quantity, fs)
            rate = fs
        return envelope_spectrum(x, rate, band=band)

    def fault_bands(self, **kw):
        """:func:`bearing_cy.signals.spectra.fault_bands` for this scenario's frequencies."""
        from bearing_cy.signals.spectra import fault_bands
        fr = self.scenario.frequencies()
        return fault_bands(fr["fr"], fr["ftf"], fr["bsf"], fr["bpfo"], fr["bpfi"], **kw)

    def spectrum_bands(self, fmax=500.0, n_harmonics=None, n_sidebands=None):
        """:func:`bearing_cy.signals.spectra.spectrum_bands` for this scenario: fault bands up to
        ``fmax`` Hz, every family's harmonics as far as fmax, BPFI +- 2 fr, BSF +- FTF."""
        from bearing_cy.signals.spectra import spectrum_bands
        return spectrum_bands(self.scenario.frequencies(), fmax, n_harmonics, n_sidebands)

    def peaks(self, kind="velocity", fs=None, fmax=500.0, prominence_db=None, **kw):
        """The significant labelled lines, strongest first (:func:`bearing_cy.signals.spectra.
        peak_table`: ``prominence_db`` over the local median floor, default 14 dB): of the
        velocity spectrum (mm/s 0-pk; at the instrument rate ``fs`` if given) or,
        ``kind="envelope"``, of the envelope spectrum of the housing acceleration. Bands up
        to ``fmax`` Hz (:meth:`spectrum_bands`; ``n_harmonics``, ``n_sidebands`` in ``kw``)."""
        from bearing_cy.signals.spectra import peak_table
        if kind == "velocity":
            f, A = self.spectrum(fs=fs)
        elif kind == "envelope":
            f, A = self.envelope_spectrum(fs=fs)
        else:
            raise ValueError(f"kind = {kind!r}; choose 'velocity' or 'envelope'")
        keep = f <= fmax
        return peak_table(f[keep], A[keep], self.spectrum_bands(fmax, **kw), prominence_db)

    def diagnose(self, fs=12000.0, quantity="acceleration", **kw):
        """The verdict on the housing ``quantity`` as an accelerometer at ``fs`` Hz records it
        (:meth:`sensor`, anti-aliased): :func:`bearing_cy.signals.diagnosis.diagnose` (``kw``:
        ``band``, ``prewhiten``, ``prominence_db``, ...). ``fs=None``: the output rate."""
        from bearing_cy.signals.diagnosis import diagnose
        if fs is None:
            x, rate = self.signal(quantity), self.fs
        else:
            _, x = self.sensor(quantity, fs)
            rate = fs
        return diagnose(x, rate, self.scenario.frequencies(), **kw)

    def write_signal(self, path, quantity="acceleration", fs=12000.0, *, noise=0.0, seed=None):
        """Write the housing signal as an instrument records it, in a file ``bearing-cy
        analyze`` reads.

        The signal along X is brought to ``fs`` through the anti-alias filter of
        :meth:`sensor` (MODEL.md D8). The format follows the extension:

        - ``.npz``: the signal under its quantity's name (``acceleration``, ``velocity`` or
          ``displacement``) with the scalars ``fs`` (Hz) and ``rpm``, and ``unit``;
        - ``.mat``: CWRU's layout, ``SIM_DE_time`` (an n x 1 column) and ``SIMRPM``, plus
          ``fs`` and ``unit``;
        - ``.csv``: columns ``t_s`` and the signal with a header (the rate follows from the
          time column; the speed does not travel: give ``--rpm``).

        Parameters
        ----------
        path : str or Path
            The file (written whole or not at all).
        quantity : str
            ``acceleration`` (m/s^2, an accelerometer: the default), ``velocity`` (m/s) or
            ``displacement`` (m).
        fs : float
            Instrument rate, Hz (default 12 kHz, CWRU's drive-end rate).
        noise : float, keyword-only
            RMS of white Gaussian sensor noise added, in the quantity's SI unit (default 0:
            the model's signal as it is).
        seed : int, keyword-only
            Seed of that noise.

        Returns
        -------
        str
            The path written.

        Examples
        --------
        >>> import os, tempfile
        >>> from solvers import simulate
        >>> from bearing_cy.signals.readers import load_signal
        >>> r = simulate(duration=0.1, settle=0.0)
        >>> p = r.write_signal(os.path.join(tempfile.mkdtemp(), "acc.npz"), fs=12000.0)
        >>> s = load_signal(p)
        >>> s.x.shape, s.fs, s.rpm
        ((1200,), 12000.0, 1500.0)
        """
        import os
        import math
        from bearing_cy.plumbing.output import atomic_path
        units = {"acceleration": "m/s^2", "velocity": "m/s", "displacement": "m"}
        if quantity not in units:
            raise ValueError(f"quantity = {quantity!r}; choose acceleration, velocity or "
                             f"displacement")
        noise = float(noise)
        if not (math.isfinite(noise) and noise >= 0.0):
            raise ValueError(f"noise (RMS, {units[quantity]}) must be a finite number >= 0; "
                             f"got {noise!r}")
        t, x = self.sensor(quantity, fs)
        if noise > 0.0:
            x = x + np.random.default_rng(seed).normal(0.0, noise, x.size)
        rpm = float(self.scenario.speed * 30.0 / np.pi)
        path = os.fspath(path)
        ext = os.path.splitext(path)[1].lower()
        if ext not in (".npz", ".mat", ".csv"):
            raise ValueError(f"{path!r}: write_signal writes .npz, .mat or .csv; got {ext!r}")
        with atomic_path(path) as tmp:
            if ext == ".npz":
                with open(tmp, "wb") as fh:
                    np.savez_compressed(fh, **{quantity: x}, fs=float(fs), rpm=rpm,
                                        unit=np.array(units[quantity]))
            elif ext == ".mat":
                from scipy.io import savemat
                with open(tmp, "wb") as fh:
                    savemat(fh, {"SIM_DE_time": x[:, None], "SIMRPM": np.array([[rpm]]),
                                 "fs": np.array([[float(fs)]]), "unit": units[quantity]})
            else:
                col = {"acceleration": "a_m_s2", "velocity": "v_m_s", "displacement": "x_m"}
                np.savetxt(tmp, np.column_stack([np.arange(x.size) / fs, x]), delimiter=",",
                           header=f"t_s,{col[quantity]}", comments="", fmt=("%.15g", "%.9g"))
        return path

    # ----- tables --------------------------------------------------------------------------
    def _columns(self):
        """(name, unit, description, values) of every time series, the one list behind
        :meth:`to_pandas` and :meth:`to_xarray`."""
        cols = [("x_s", "m", "shaft displacement along X", self.x_s),
                ("x_h", "m", "housing displacement along X", self.x_h),
                ("v_s", "m/s", "shaft velocity", self.v_s),
                ("v_h", "m/s", "housing velocity", self.v_h),
                ("a_s", "m/s^2", "shaft acceleration", self.a_s),
                ("a_h", "m/s^2", "housing acceleration", self.a_h)]
        per_ball = [("q", "m", "ball radial displacement (outward +)", self.q),
                    ("qdot", "m/s", "ball radial velocity", self.qdot),
                    ("f_in", "N", "inner-race contact force", self.f_in),
                    ("f_out", "N", "outer-race contact force", self.f_out)]
        return cols, per_ball

    def _attrs(self):
        return {"solver": self.solver, "status": int(self.status), "message": self.message,
                "settle_s": float(self.options.get("settle", float("nan"))),
                "scenario_json": self.scenario.to_json()}

    def to_pandas(self, columns=None):
        """The time series as a :class:`pandas.DataFrame` indexed by ``t`` (s), SI units.

        Columns ``x_s, x_h`` (m), ``v_s, v_h`` (m/s), ``a_s, a_h`` (m/s^2) and per ball i
        ``q_i`` (m), ``qdot_i`` (m/s), ``f_in_i``, ``f_out_i`` (N); ``columns`` keeps only
        those named. ``df.attrs``: ``units`` (column -> unit, the index ``t`` included),
        ``solver``, ``status``, ``message``, ``settle_s``, ``scenario_json``. The values are
        copies (a streamed Result's memory maps are read). The events:
        ``result.events.to_pandas()``.
        """
        import pandas as pd
        body, per_ball = self._columns()
        data, units = {}, {"t": "s"}
        for name, unit, _, v in body:
            data[name], units[name] = np.array(v), unit
        for name, unit, _, v in per_ball:
            for i in range(self.nb):
                data[f"{name}_{i}"], units[f"{name}_{i}"] = np.array(v[:, i]), unit
        if columns is not None:
            columns = list(columns)
            missing = [c for c in columns if c not in data]
            if missing:
                raise KeyError(f"Result.to_pandas: no column {missing}; the columns are "
                               f"{', '.join(data)}")
            data = {c: data[c] for c in columns}
        df = pd.DataFrame(data, index=pd.Index(np.array(self.t), name="t"))
        df.attrs.update(self._attrs())
        df.attrs["units"] = {k: units[k] for k in ("t", *data)}
        return df

    def to_xarray(self):
        """The time series as an :class:`xarray.Dataset` on coordinates ``t`` (s) and ``ball``:
        ``x_s, x_h, v_s, v_h, a_s, a_h`` on ``t``; ``q, qdot, f_in, f_out`` on ``(t, ball)``;
        each with ``units`` and ``long_name`` attributes (the names of :meth:`to_pandas`).

        xarray is an optional extra (``pip install 'bearing_cy[xarray]'``), imported here.
        """
        try:
            import xarray as xr
        except ImportError as e:
            raise ImportError("Result.to_xarray needs xarray, an optional extra of bearing_cy: "
                              "pip install 'bearing_cy[xarray]' (or pip install xarray); "
                              "Result.to_pandas() needs only pandas") from e
        body, per_ball = self._columns()
        data = {name: ("t", np.array(v), {"units": unit, "long_name": desc})
                for name, unit, desc, v in body}
        data.update({name: (("t", "ball"), np.array(v), {"units": unit, "long_name": desc})
                     for name, unit, desc, v in per_ball})
        coords = {"t": ("t", np.array(self.t), {"units": "s", "long_name": "time"}),
                  "ball": ("ball", np.arange(self.nb), {"long_name": "ball index"})}
        return xr.Dataset(data, coords=coords, attrs=self._attrs())

    # ----- persistence -------------------------------------------------------------------------
    def save(self, path):
        """Write to a compressed ``.npz`` with the scenario as JSON metadata, atomically (a
        temporary file renamed onto ``path``: a crash or Ctrl-C leaves no partial file).
        ``path`` may also be an open binary file, written as it is."""
        meta = self._meta()
        ev = {f"ev_{k}": v for k, v in self.events.as_dict().items()}
        arrays = dict(t=self.t, y=self.y, f_in=self.f_in, f_out=self.f_out, acc=self.acc,
                      meta=np.array(json.dumps(meta, default=float)), **ev)
        if hasattr(path, "write"):      # an open binary file (a sweep worker's BytesIO)
            np.savez_compressed(path, **arrays)
            return
        import os
        if not isinstance(path, (str, os.PathLike)):
            # never str() an arbitrary object into a file name: an old save did, and wrote
            # '<_io.BytesIO object at 0x...>.npz' into the working folder
            raise TypeError(f"Result.save: path must be a str, an os.PathLike or an open binary "
                            f"file, got {type(path).__name__}")
        from bearing_cy.plumbing.output import atomic_path
        path = os.fspath(path)
        if not path.endswith(".npz"):
            path += ".npz"              # what np.savez_compressed would write
        # written whole or not at all: a temporary in the same folder, renamed on success
        with atomic_path(path) as tmp:
            np.savez_compressed(tmp, **arrays)

    def _meta(self):
        return {"solver": self.solver, "status": self.status, "message": self.message,
                "stats": self.stats, "scenario": self.scenario.to_dict(), "options": self.options,
                "peak": self.peak}

    @classmethod
    def load(cls, path):
        """Read a file written by :meth:`save`, or a run folder streamed by
        :class:`solvers.stream.ChunkWriter` (``simulate(stream_to=...)``): its arrays are then
        read-only memory maps, so a long run opens without loading it into memory.

        Raises ValueError naming the file when it is not a Result, or when its arrays do not fit
        its scenario (a row count that differs between arrays, force arrays of another ball
        count, a state of another width): a damaged file is refused, never read from the wrong
        columns."""
        from bearing_cy.scenario import Scenario
        import os
        import zipfile
        if os.path.isdir(path):
            from .stream import load_run          # stream imports events, not result
            a, ev, meta = load_run(path)
            arrays = a
        else:
            try:
                with np.load(path, allow_pickle=False) as z:
                    files = set(z.files)
                    need = {"t", "y", "f_in", "f_out", "acc", "meta"}
                    if not need <= files:
                        raise ValueError(f"{os.fspath(path)!r} is not a saved Result: "
                                         f"{', '.join(sorted(need - files))} missing")
                    meta = json.loads(str(z["meta"]))
                    ev = EventLog.from_dict({k[3:]: z[k] for k in z.files
                                             if k.startswith("ev_")})
                    arrays = {k: z[k] for k in ("t", "y", "f_in", "f_out", "acc")}
            except ValueError as e:
                if str(e).startswith(repr(os.fspath(path))):
                    raise                                # ours, naming the file already
                raise ValueError(f"{os.fspath(path)!r} is not a saved Result ({e})") from None
            except (zipfile.BadZipFile, EOFError, OSError) as e:
                if isinstance(e, FileNotFoundError):
                    raise
                raise ValueError(f"{os.fspath(path)!r} is not a saved Result ({e})") from None
        try:
            scenario = Scenario.from_dict(meta["scenario"])
            fields = dict(stats=meta["stats"], status=meta["status"], message=meta["message"],
                          solver=meta["solver"], options=meta.get("options", {}),
                          peak=meta.get("peak", {}))
        except (KeyError, TypeError) as e:
            raise ValueError(f"{os.fspath(path)!r}: its metadata is not a Result's "
                             f"({type(e).__name__}: {e})") from None
        _check_shapes(os.fspath(path), arrays, scenario)
        return cls(**arrays, events=ev, scenario=scenario, **fields)

    def __repr__(self):
        return (f"Result(solver={self.solver!r}, status={self.status}, {len(self.t)} samples "
                f"{self.t[0] if len(self.t) else 0:.4g}..{self.t[-1] if len(self.t) else 0:.4g} "
                f"s, {len(self.events)} events, message={self.message!r})")


def _state_width(scenario):
    """2 (2 + N_b), plus the 2 N_b film states with the film element (Scenario.n_states)."""
    return int(scenario.n_states)


def _check_shapes(where, a, scenario):
    """The arrays of a loaded Result fit each other and the scenario (ValueError otherwise)."""
    nb = scenario.bearing.n_balls
    m = np.shape(a["t"])[0] if np.ndim(a["t"]) == 1 else None
    want = {"t": (m,), "y": (m, _state_width(scenario)), "f_in": (m, nb), "f_out": (m, nb),
            "acc": (m, 2)}
    for k, shape in want.items():
        got = tuple(np.shape(a[k]))
        if m is None or got != shape:
            raise ValueError(f"{where!r}: {k} has shape {got}, but its scenario "
                             f"({scenario.bearing.name}, {nb} balls) needs {shape}: the file is "
                             f"damaged or not a Result of this scenario; nothing was read from it")
