"""What the figures say (checked on the matplotlib Figure before it is saved): the load in the
titles as the user gave it; the polar plot's scale fitted to the data, its radial axis and its
defect line labelled."""
from __future__ import annotations

import math

import numpy as np
import pytest

G0 = 9.80665


@pytest.fixture
def figures(monkeypatch):
    """The Figures the viz functions draw, captured as they are saved."""
    import viz.figures as F
    got = []
    save = F.save_figure

    def capture(fig, path):
        got.append(fig)
        return save(fig, path)

    monkeypatch.setattr(F, "save_figure", capture)
    return got


def _titles(fig):
    return " ".join([ax.get_title() for ax in fig.axes]
                    + [fig._suptitle.get_text() if fig._suptitle else ""])


@pytest.mark.parametrize("name", ["velocity_spectrum_png", "envelope_spectrum_png",
                                  "housing_velocity_png", "ball_load_polar_png",
                                  "result_diagnosis_png"])
def test_titles_give_the_load_as_the_user_gave_it(result, tmp_path, figures, name):
    import viz.figures as F
    fn = getattr(F, name)
    fn(result, tmp_path / "kg.png", load_unit="kg")
    fn(result, tmp_path / "n.png", load_unit="N")
    kg, n = _titles(figures[0]), _titles(figures[1])
    # the default case: 22 kg applied, i.e. 22 x 9.80665 = 215.7 N (not the 238.5 N radial
    # load, which adds the housing and hanger weights)
    assert f"{result.scenario.load / G0:.4g}" == "22"
    assert "22 kg load" in kg and "N load" not in kg
    assert "215.7 N load" in n and "kg load" not in n
    with pytest.raises(ValueError, match="load_unit"):
        fn(result, tmp_path / "x.png", load_unit="lb")


def test_write_figures_passes_the_unit_and_steps_a_progress_bar(result, tmp_path, figures):
    import io

    from solvers.progress import Progress
    from viz.figures import write_figures
    out = io.StringIO()
    from viz.figures import FIGURES
    n = len(FIGURES)
    with Progress(n, "figures", enabled=True, stream=out) as bar:
        write_figures(result, tmp_path, load_unit="kg", progress=bar)
        assert bar.n == n
    assert len(figures) == n and all("22 kg load" in _titles(f) for f in figures)
    assert f"writing {FIGURES[-1][0]}" in out.getvalue()


def test_polar_scale_fits_the_data_and_the_lines_are_labelled(result, tmp_path, figures):
    from viz.figures import ball_load_polar_png
    ball_load_polar_png(result, tmp_path / "p.png")
    ax = figures[0].axes[0]
    # the radial scale ends just above the largest load drawn: the largest outer-race contact
    # force of the record (the impacts) or the static ball loads (Harris)
    from bearing_cy.static import load_distribution
    top = max(float(result.f_out.max()),
              float(np.max(load_distribution(result.scenario)["ball_loads"])))
    rmin, rmax = ax.get_ylim()
    assert rmin == 0 and top < rmax <= 1.1 * top
    # the radial axis says its unit; ticks stay inside the scale
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert labels[-1].endswith(" N") and not any(s.endswith(" N") for s in labels[:-1])
    assert max(ax.get_yticks()) <= rmax
    # the angles shown: the loaded sector (the static load zone inside it), not the circle
    zone = load_distribution(result.scenario)["load_zone_deg"] / 2
    lo, hi = math.degrees(ax.get_xlim()[0]), math.degrees(ax.get_xlim()[1])
    assert lo == pytest.approx(-hi) and zone < hi < 180
    # the defect's radial line is in the legend, with its size and angle
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "outer-race defect 0.5 mm at 0° (radial line)" in legend
    assert any(s.startswith("peak dynamic outer-race load") for s in legend)


def test_polar_without_an_outer_defect_has_no_defect_line(tmp_path, figures):
    from bearing_cy import Scenario
    from solvers import simulate
    from viz.figures import ball_load_polar_png
    r = simulate(Scenario(defects=()), solver="rk4", duration=0.02, settle=0.0)
    ball_load_polar_png(r, tmp_path / "p.png")
    legend = [t.get_text() for t in figures[0].axes[0].get_legend().get_texts()]
    assert not any("defect" in s for s in legend)
