"""The fault-band metrics of a diagnosis as a :class:`pandas.DataFrame` (the model layer,
:mod:`bearing_cy.signals`, is numpy/scipy only: the table is built here)."""
from __future__ import annotations

__all__ = ["band_metrics_frame"]

COLUMNS = ("family", "fault", "band", "centre_hz", "lo_hz", "hi_hz", "peak_hz",
           "peak_amplitude", "band_rms", "power_ratio")


def band_metrics_frame(diagnosis):
    """``diagnosis.band_metrics`` (:class:`bearing_cy.signals.diagnosis.Diagnosis`) as a
    DataFrame, one row per fault band, in the manner of MATLAB's ``faultBandMetrics``:
    the peak amplitude and its frequency, the band RMS and the band's share of the squared
    envelope spectrum's power; ``attrs`` hold the units.

    Examples
    --------
    >>> import numpy as np
    >>> from bearing_cy.signals import diagnose
    >>> fq = {"fr": 29.95, "ftf": 11.93, "bpfo": 107.36, "bpfi": 162.19, "bsf": 70.58}
    >>> df = band_metrics_frame(diagnose(np.random.default_rng(0).normal(size=12000),
    ...                                  12000.0, fq))
    >>> list(df.columns)[:4], bool(df["power_ratio"].between(0, 1).all())
    (['family', 'fault', 'band', 'centre_hz'], True)
    """
    import pandas as pd
    df = pd.DataFrame(list(diagnosis.band_metrics), columns=list(COLUMNS))
    df.attrs["units"] = {"centre_hz": "Hz", "lo_hz": "Hz", "hi_hz": "Hz", "peak_hz": "Hz",
                         "peak_amplitude": "signal units squared (SES, 0-pk)",
                         "band_rms": "signal units squared", "power_ratio": "1"}
    return df
