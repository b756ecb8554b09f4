"""Signal analysis: readers for measured records, spectra and the bearing diagnosis.

This subpackage never imports the model: it analyses any vibration record, simulated or
measured. Its modules:

* :mod:`bearing_cy.signals.readers`: :func:`load_signal` for csv, npy, npz and MATLAB mat files;
* :mod:`bearing_cy.signals.spectra`: amplitude and envelope spectra, fault bands, the peak table;
* :mod:`bearing_cy.signals.diagnosis`: kurtogram, squared envelope spectrum and the verdict.

>>> import numpy as np
>>> from bearing_cy.signals import amplitude_spectrum
>>> f, A = amplitude_spectrum(np.sin(2 * np.pi * 50.0 * np.arange(1000) / 1000.0), 1000.0)
>>> round(float(f[np.argmax(A)]), 1)
50.0
"""
from .diagnosis import diagnose
from .readers import Signal, load_signal
from .spectra import amplitude_spectrum, envelope_spectrum, peak_table

__all__ = ["Signal", "amplitude_spectrum", "diagnose", "envelope_spectrum", "load_signal",
           "peak_table"]
