"""Pictures of bearing_cy results: Rerun recordings (``.rrd``) and matplotlib figures. viz
imports bearing_cy and solvers only.

Importing :mod:`viz` is cheap: it imports neither rerun nor matplotlib. Rerun (the optional
``viz`` extra, ``pip install "bearing_cy[viz]"``) is imported inside the functions that need it,
and matplotlib inside the figure functions; the core packages (:mod:`bearing_cy`,
:mod:`solvers`) never import either.

Rerun
-----
- :func:`write_rrd` writes a finished :class:`~solvers.result.Result` to an ``.rrd`` file.
- :class:`RerunObserver` streams a solve while it runs (``simulate(..., observer=...)``), one
  ``send_columns`` call per entity and chunk; it keeps no chunk, so memory stays bounded.
- :func:`view` opens a recording in the native viewer or serves the web viewer on 127.0.0.1
  (:mod:`viz.viewer`, the viewer process).
- :func:`blueprint` is the default layout stored in every recording.

See :mod:`viz.rerun_log` for the entity paths and units.

Figures (PNG, SVG or PDF, matplotlib)
-------------------------------------
For a notebook: :func:`plot_velocity_spectrum`, :func:`plot_envelope_spectrum`,
:func:`plot_housing_velocity`, :func:`plot_ball_load_polar`, :func:`plot_diagnosis` and
:func:`plot_sweep` draw into the ``ax`` (or ``axes``) given, or a new figure, and return the
:class:`matplotlib.figure.Figure`. The ``*_png`` functions write them to a file whose suffix
(``.png``, ``.svg``, ``.pdf``) names the format; :func:`save_options` sets the dpi. No two
labels overlap (:func:`declutter`).

:func:`velocity_spectrum_png`, :func:`envelope_spectrum_png`, :func:`housing_velocity_png`,
:func:`ball_load_polar_png`, :func:`diagnosis_png` (kurtogram beside the squared envelope
spectrum, the verdict in the title), :func:`result_diagnosis_png` and :func:`write_figures`
(all five), in :mod:`viz.figures`.

Rerun's usage analytics
-----------------------
The Rerun SDK and viewer collect anonymous usage analytics by default. Opt out once with
``rerun analytics disable`` (or set ``XDG_CONFIG_HOME``/``XDG_DATA_HOME`` to a private folder for
a single run). viz never changes that setting for you.
"""
from __future__ import annotations

_RERUN = ("write_rrd", "RerunObserver", "blueprint", "DEFAULT_EXAGGERATION", "ENTITIES",
          "spectrum_bands", "band_families", "to_ns")
_VIEWER = ("view", "ViewerProcess", "rerun_executable")
_FIGURES = ("velocity_spectrum_png", "envelope_spectrum_png", "housing_velocity_png",
            "ball_load_polar_png", "diagnosis_png", "result_diagnosis_png", "write_figures",
            "plot_velocity_spectrum", "plot_envelope_spectrum", "plot_housing_velocity",
            "plot_ball_load_polar", "plot_diagnosis", "plot_sweep", "plot_measured_envelope",
            "save_options", "declutter")

__all__ = list(_RERUN + _VIEWER + _FIGURES)


def __getattr__(name):
    # Lazy: `import viz` stays light; the submodules import rerun / matplotlib only when used.
    if name in _RERUN:
        from . import rerun_log
        return getattr(rerun_log, name)
    if name in _VIEWER:
        from . import viewer
        return getattr(viewer, name)
    if name in _FIGURES:
        from . import figures
        return getattr(figures, name)
    raise AttributeError(f"module 'viz' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
