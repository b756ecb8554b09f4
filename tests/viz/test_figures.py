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


def test_write_figures_writes_four_pngs(result, tmp_path):
    import matplotlib
    import viz
    backend = matplotlib.get_backend()
    paths = viz.write_figures(result, tmp_path / "figs")
    assert [p.name for p in paths] == ["velocity_spectrum.png", "envelope_spectrum.png",
                                       "housing_velocity.png", "ball_load_polar.png"]
    for p in paths:
        _check_png(p)
    assert matplotlib.get_backend() == backend  # no pyplot, no backend switch


@pytest.mark.parametrize("name", ["velocity_spectrum_png", "envelope_spectrum_png",
                                  "housing_velocity_png", "ball_load_polar_png"])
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
