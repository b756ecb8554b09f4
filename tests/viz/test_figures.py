"""viz.figures: the PNGs are written, valid and non-empty; matplotlib's global state is left
alone."""
from __future__ import annotations

import numpy as np
import pytest

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _check_png(path, min_bytes=20_000):
    from PIL import Image
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, path
    assert len(data) > min_bytes, (path, len(data))
    with Image.open(path) as im:
        w, h = im.size
        px = np.asarray(im.convert("L"))
    assert w >= 600 and h >= 400
    assert px.std() > 5, f"{path} looks blank"


def test_write_figures_writes_five_pngs(result, tmp_path):
    import matplotlib
    import viz
    backend = matplotlib.get_backend()
    paths = viz.write_figures(result, tmp_path / "figs")
    assert [p.name for p in paths] == ["velocity_spectrum.png", "envelope_spectrum.png",
                                       "housing_velocity.png", "ball_load_polar.png",
                                       "diagnosis.png"]
    for p in paths:
        _check_png(p)
    assert matplotlib.get_backend() == backend  # no pyplot, no backend switch


@pytest.mark.parametrize("name", ["velocity_spectrum_png", "envelope_spectrum_png",
                                  "housing_velocity_png", "ball_load_polar_png",
                                  "result_diagnosis_png"])
def test_each_figure_function_returns_its_path(result, tmp_path, name):
    import viz
    out = getattr(viz, name)(result, tmp_path / f"{name}.png")
    assert out == tmp_path / f"{name}.png"
    _check_png(out)


def test_housing_window_must_hold_samples(result, tmp_path):
    import viz
    with pytest.raises(ValueError, match="window"):
        viz.housing_velocity_png(result, tmp_path / "x.png", window=(10.0, 11.0))


def test_fault_lines_cover_defect_harmonics_up_to_fmax(result):
    from viz.figures import fault_lines_bands
    bands = fault_lines_bands(result, 500.0, fs=1000.0)
    labels = {b.label for b in bands}
    assert {"1xBPFO", "6xBPFO", "1xBPFI", "1xfr", "1xFTF", "1xBSF", "1xBPFI+1xfr"} <= labels
    assert all(b.centre <= 500.0 for b in bands)


def _axes():
    from viz.figures import new_figure
    fig = new_figure((11, 4.8))
    return fig, fig.add_subplot()


def test_only_the_family_in_question_is_drawn_and_labels_do_not_overlap():
    from bearing_cy.signals.spectra import spectrum_bands
    from viz.figures import _spectrum_axes
    fq = {"fr": 25.0, "ftf": 9.66, "bsf": 52.18, "bpfo": 77.28, "bpfi": 122.72}
    bands = spectrum_bands(fq, 500.0)
    f = np.arange(0.0, 500.5, 0.5)
    A = np.full_like(f, 0.01)
    # a dense cluster of significant lines: 1..6 x BPFO and shaft lines between them
    peaks = []
    for lab, fam, fr_ in [(f"{h}xBPFO", "BPFO", h * 77.28) for h in range(1, 7)] + \
            [(f"{h}xfr", "fr", h * 25.0) for h in (3, 6, 9)]:
        k = int(round(fr_ / 0.5))
        A[k] = 1.0
        peaks.append({"label": lab, "family": fam, "freq_hz": f[k], "amplitude": 1.0,
                      "snr_db": 40.0, "harmonic": 1, "sideband": 0})
    fig, ax = _axes()
    _spectrum_axes(ax, f, A, bands, peaks, fmax=500.0, ylabel="a", unit="u", n_labels=9,
                   color="k", lw=1, floor=1e-9, families=("BPFO",))
    # vertical lines: the six BPFO harmonics only (no BPFI, BSF, FTF, shaft line drawn)
    vlines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2
              and ln.get_xdata()[0] == ln.get_xdata()[1]]
    assert sorted(round(float(ln.get_xdata()[0]), 2) for ln in vlines) == [
        round(h * 77.28, 2) for h in range(1, 7)]
    fig.canvas.draw()
    boxes = [t.get_bbox_patch().get_window_extent() for t in ax.texts]    # the boxes, no arrow
    assert 3 <= len(boxes) <= 9
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            assert not boxes[i].overlaps(boxes[j]), (ax.texts[i].get_text(),
                                                     ax.texts[j].get_text())
    # labels name significant lines only: every text is one of the given peaks
    names = {p["label"] for p in peaks}
    assert all(t.get_text().split("\n")[0] in names for t in ax.texts)
    assert "0-pk" in ax.get_ylabel() or ax.get_ylabel() == "a"


def test_diagnosis_figure_with_a_given_band(tmp_path):
    from bearing_cy.signals.diagnosis import diagnose
    from viz.figures import diagnosis_png
    rng = np.random.default_rng(0)
    d = diagnose(rng.normal(size=4096), 12000.0,
                 {"fr": 29.95, "ftf": 11.93, "bsf": 70.58, "bpfo": 107.36, "bpfi": 162.19},
                 band=(2000.0, 4000.0))
    _check_png(diagnosis_png(d, tmp_path / "d.png", title="white noise"))


def test_default_outer_race_figures_label_no_inner_race_or_ball_line(result):
    from bearing_cy.signals.spectra import peak_table
    from viz.figures import fault_lines_bands, families_in_question
    assert families_in_question(result) == ("BPFO",)
    f, A = result.spectrum(fs=1000.0)
    labels = [p["label"] for p in peak_table(f, A, fault_lines_bands(result, 500.0, 1000.0))]
    assert not [lb for lb in labels if "BPFI" in lb or "BSF" in lb]
