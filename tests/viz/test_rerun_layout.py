"""The recording as a user opens it: each race's event markers on that race's force plot,
fault-band lines on both spectra, the viewer paused at the start of the recording."""
from __future__ import annotations

import numpy as np
import pytest

from _rrd import barchart, frame


def _bars(store, entity):
    tb = store.reader(index=None, contents=entity).to_arrow_table()
    col = lambda f: tb.column(f"{entity}:BarChart:{f}").to_pylist()[0]  # noqa: E731
    return (np.asarray(col("abscissa")[0]["buffer"], float),
            np.asarray(col("values")[0]["buffer"], float), np.asarray(col("widths"), float))


@pytest.fixture(scope="module")
def mixed(rr, tmp_path_factory):
    """An outer- and an inner-race defect in one bearing: events on both races."""
    import viz
    from bearing_cy import Defect, Scenario
    from solvers import simulate
    s = Scenario(defects=(Defect("outer", 0.5e-3), Defect("inner", 0.5e-3, angle=1.0)))
    r = simulate(s, solver="rk4", duration=0.06, settle=0.02, output_rate=20000.0)
    path = viz.write_rrd(r, tmp_path_factory.mktemp("mixed") / "mixed.rrd", ring_every=8)
    return r, rr.chunk.RrdReader(path).stream().collect(), path


def test_event_markers_go_to_the_plot_of_their_race(mixed):
    r, st, _ = mixed
    ev = r.events
    in_span = ev.t >= r.t[0]
    for code, race, force_after in ((0, "inner", ev.f_in_after), (1, "outer", ev.f_out_after)):
        want = in_span & (ev.race == code)
        assert want.sum() >= 2, race
        df = frame(st, f"/forces/{race}/events", index="event")
        np.testing.assert_array_equal(df["event"].to_numpy(), np.nonzero(want)[0])
        vals = [c[0] for c in df[f"/forces/{race}/events:Scalars:scalars"]]
        np.testing.assert_array_equal(vals, force_after[want])


def test_blueprint_plots_each_race_with_its_own_markers(rr):
    import viz
    views = {}

    def walk(node):
        for c in getattr(node, "contents", None) or []:
            if hasattr(c, "origin"):
                views[str(c.name)] = c
            walk(c)

    walk(viz.blueprint().root_container)
    outer = views["Outer-race contact forces (N)"]
    inner = views["Inner-race contact forces (N)"]
    assert str(outer.origin) == "/forces/outer" and str(inner.origin) == "/forces/inner"
    # the default contents, $origin/**: the race's balls and its events, not the other race's
    assert outer.contents in (None, "$origin/**") and inner.contents in (None, "$origin/**")


def test_fault_band_lines_on_both_spectra(mixed):
    from bearing_cy.signals.spectra import fault_bands
    import viz
    r, st, _ = mixed
    assert viz.band_families(r.scenario) == ["fr", "BPFO", "BPFI"]
    fr = r.scenario.frequencies()
    # the carriers, by hand: k x the family's frequency up to 500 Hz; the band widths those
    # of bearing_cy.signals.spectra.fault_bands (0.1 f_r by default)
    width = 0.1 * fr["fr"]
    for kind in ("velocity", "envelope"):
        f_spec, A_spec = barchart(st, f"/spectra/{kind}")
        for fam, f0 in (("fr", fr["fr"]), ("BPFO", fr["bpfo"]), ("BPFI", fr["bpfi"])):
            centres, heights, widths = _bars(st, f"/spectra/{kind}/{fam}")
            k = np.arange(1, int(500.0 // f0) + 1)
            expect = k * f0
            # a family's harmonics as far as the analysis lists them (n_harmonics for the
            # shaft; defect harmonics as many as fit below 500 Hz)
            assert len(centres) >= 3
            np.testing.assert_allclose(centres, expect[:len(centres)], rtol=1e-12)
            assert centres.max() <= 500.0
            # thin markers: a fixed share of the band's width, so the spectrum shows through
            np.testing.assert_allclose(widths, width * viz.rerun_log.BAND_MARKER_WIDTH,
                                       rtol=1e-6)
            np.testing.assert_allclose(heights, A_spec.max(), rtol=1e-12)
        # no sideband lines: BPFI +- f_r sit between the carriers
        centres, _, _ = _bars(st, f"/spectra/{kind}/BPFI")
        assert not np.any(np.isclose(centres, fr["bpfi"] + fr["fr"]))
    bands = fault_bands(fr["fr"], fr["ftf"], fr["bsf"], fr["bpfo"], fr["bpfi"])
    assert any(b.family == "BSF" for b in bands)           # drawn nowhere: not this defect's
    paths = set(st.schema().entity_paths())
    assert "/spectra/velocity/BSF" not in paths and "/spectra/velocity/FTF" not in paths


def test_only_the_defects_family_on_an_outer_race_recording(store, result):
    paths = set(store.schema().entity_paths())
    assert {"/spectra/velocity/BPFO", "/spectra/velocity/fr"} <= paths
    assert "/spectra/velocity/BPFI" not in paths


def test_the_viewer_opens_paused_at_the_start(rr, mixed):
    import rerun.blueprint as rrb
    _, _, path = mixed
    reader = rr.chunk.RrdReader(path)
    bp = reader.stream(store=reader.blueprints()[0]).collect()
    tb = bp.reader(index=None, contents="/time_panel").to_arrow_table()
    state = tb.column("/time_panel:TimePanelBlueprint:play_state").to_pylist()[0]
    assert state == [rrb.components.PlayState.Paused.value]
