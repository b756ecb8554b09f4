"""Figures for papers and notebooks (issue 23): the plot functions return a Figure and draw into
the axes given; --format png|svg|pdf and --dpi; no two labels overlap on any figure (the
declutter rule, checked by the labels' boxes); each race's forces in its own panel with the ball
colour key; each sweep panel titled."""
import json
import os

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")

import viz.figures as F  # noqa: E402

CWRU = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))), "shared", "data", "cwru")


def _label_boxes(fig):
    """The window boxes of every label the figures place (gid LABEL_GID) after a draw."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    out = []
    for ax in fig.axes:
        for t in ax.texts:
            if t.get_gid() == F.LABEL_GID and t.get_visible():
                out.append((t.get_text(), F._label_box(t, r)))
    return out


def _assert_no_overlap(fig):
    boxes = _label_boxes(fig)
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            assert not boxes[i][1].overlaps(boxes[j][1]), (boxes[i][0], boxes[j][0])
    return boxes


def test_plot_functions_return_figures_and_take_axes(result):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(12, 8))
    ax1 = fig.add_subplot(2, 2, 1)
    ax2 = fig.add_subplot(2, 2, 2)
    ax3 = fig.add_subplot(2, 2, 3, projection="polar")
    assert F.plot_velocity_spectrum(result, ax=ax1) is fig
    assert F.plot_envelope_spectrum(result, ax=ax2) is fig
    assert F.plot_ball_load_polar(result, ax=ax3) is fig
    assert ax1.get_ylabel() == "Velocity amplitude, 0-pk (mm/s)" and len(ax1.lines) > 1
    # the spectrum drawn is the Result's own (mm/s at 1 kHz)
    f, A = result.spectrum(fs=1000.0)
    np.testing.assert_array_equal(ax1.lines[0].get_ydata(), A[f <= 500.0])
    own = F.plot_housing_velocity(result)
    assert isinstance(own, Figure) and len(own.axes) == 3


def test_each_race_has_its_panel_and_the_balls_a_colour_key(result):
    fig = F.plot_housing_velocity(result)
    ax, axo, axi = fig.axes[:3]
    assert "outer" in axo.get_ylabel() and "inner" in axi.get_ylabel()
    nb = result.nb
    # every ball one solid line of its colour in each force panel, same colour in both
    cols_o = [ln.get_color() for ln in axo.lines if ln.get_linestyle() == "-"][:nb]
    cols_i = [ln.get_color() for ln in axi.lines if ln.get_linestyle() == "-"][:nb]
    assert cols_o == cols_i and len(set(map(str, cols_o))) == nb
    key = axo.get_legend()
    assert [t.get_text() for t in key.get_texts()] == [f"ball {i}" for i in range(nb)]
    np.testing.assert_array_equal(axi.lines[0].get_ydata(),
                                  result.f_in[(result.t >= axi.lines[0].get_xdata()[0] / 1e3
                                               - 1e-12) & (result.t <= axi.lines[0]
                                                           .get_xdata()[-1] / 1e3 + 1e-12), 0])
    _assert_no_overlap(fig)


def test_no_two_labels_overlap_after_declutter():
    """A crowded spectrum in a narrow axes: the row rule alone lets boxes overlap; the
    declutter moves or drops labels until none does, keeping the strongest."""
    from matplotlib.figure import Figure
    from bearing_cy.signals.spectra import spectrum_bands
    fq = {"fr": 25.0, "ftf": 9.66, "bsf": 52.18, "bpfo": 77.28, "bpfi": 122.72}
    bands = spectrum_bands(fq, 500.0)
    f = np.arange(0.0, 500.5, 0.5)
    A = np.full_like(f, 0.01)
    peaks = []
    for h, amp in zip(range(1, 7), (1.0, 0.9, 0.8, 0.7, 0.6, 0.5)):
        k = int(round(h * 77.28 / 0.5))
        A[k] = amp
        peaks.append({"label": f"{h}xBPFO", "family": "BPFO", "freq_hz": f[k],
                      "amplitude": amp, "snr_db": 40.0, "harmonic": h, "sideband": 0})
    fig = F.new_figure((3.0, 3.0))                  # narrow: the labels cannot all fit
    ax = fig.add_subplot()
    F._spectrum_axes(ax, f, A, bands, peaks, fmax=500.0, ylabel="a", unit="u", n_labels=6,
                     color="k", lw=1, floor=1e-9, families=("BPFO",))
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    before = [F._label_box(t, r) for t in ax.texts]
    crowded = any(before[i].overlaps(before[j]) for i in range(len(before))
                  for j in range(i + 1, len(before)))
    dropped = F.declutter(fig)
    boxes = _assert_no_overlap(fig)
    assert crowded and boxes                     # the rule had work to do, and kept some
    assert boxes[0][0].startswith("1xBPFO")      # the strongest stays
    assert len(boxes) + len(dropped) == len(before)


@pytest.mark.parametrize("name", [n for n, _ in F.FIGURES])
def test_saved_figures_have_no_overlapping_labels(result, tmp_path, monkeypatch, name):
    got = []
    save = F.save_figure

    def capture(fig, path):
        out = save(fig, path)
        got.append(fig)
        return out

    monkeypatch.setattr(F, "save_figure", capture)
    fn = dict(F.FIGURES)[name]
    fn(result, tmp_path / name)
    _assert_no_overlap(got[0])


@pytest.mark.skipif(not os.path.isdir(CWRU), reason="shared/data/cwru absent")
def test_cwru_diagnosis_figure_has_no_overlapping_labels(tmp_path):
    from bearing_cy.geometry import preset
    from bearing_cy.signals import diagnose, load_signal
    from bearing_cy.units import RPM
    sig = load_signal(os.path.join(CWRU, "12k_Drive_End_OR007@6_1_131.mat"), fs=12000.0)
    d = diagnose(sig.x[:24000], sig.fs, preset("skf6205").frequencies(sig.rpm * RPM))
    fig = F.plot_diagnosis(d, title="CWRU 131")
    assert _assert_no_overlap(fig)


def test_formats_and_dpi(result, tmp_path):
    heads = {"png": b"\x89PNG", "svg": b"<?xml", "pdf": b"%PDF"}
    for fmt, head in heads.items():
        p = F.velocity_spectrum_png(result, tmp_path / f"v.{fmt}")
        with open(p, "rb") as fh:
            assert fh.read(5).startswith(head), fmt
    from PIL import Image
    with F.save_options(dpi=60):
        small = F.velocity_spectrum_png(result, tmp_path / "s.png")
    big = F.velocity_spectrum_png(result, tmp_path / "b.png")       # the figures' 120 dpi
    ws, wb = Image.open(small).size[0], Image.open(big).size[0]
    assert wb == pytest.approx(2 * ws, abs=2)                        # 11 in at 60 and 120 dpi
    assert ws == pytest.approx(11 * 60, abs=2)


def test_cli_format_and_dpi(tmp_path):
    from studies.cli import main
    out = tmp_path / "o"
    assert main(["simulate", "--duration", "0.1", "--settle", "0.02", "--out", str(out),
                 "--format", "pdf", "--no-csv", "--no-progress"]) == 0
    names = sorted(p.name for p in out.glob("*.pdf"))
    assert names == sorted(n.replace(".png", ".pdf") for n, _ in F.FIGURES)
    assert main(["simulate", "--duration", "0.1", "--dpi", "5", "--no-progress"]) == 2


def test_sweep_panels_have_their_own_titles():
    rows = [{"fault": "BPFO", "load_kg": lk, "width_mm": w, "lubricated": lub,
             "1xBPFO_mm_s": 0.1 * w * lk, "velocity_rms_mm_s": 0.2 * w}
            for lk in (12, 22) for w in (0.5, 1.0) for lub in (False, True)]
    fig = F.plot_sweep(rows)
    a1, a2 = fig.axes
    assert "1xBPFO" in a1.get_title() and "RMS" in a2.get_title()
    # dry and lubricated told apart by their line styles
    styles = {ln.get_linestyle() for ln in a1.lines}
    assert styles == {"-", "--"}
