"""The reduced model's console note (studies/validity.py) on a map made up here: it names the
worst of the grid points around a case and stays silent for the full model, for cases within
the threshold and outside the map's domain."""
from bearing_cy import Scenario
from bearing_cy.defects import Defect
from bearing_cy.scenario import Options
from studies.validity import load_map, mapped_error, note

G = 9.80665
MAP = {"threshold_pct": 1.0, "bearing": "shah2019", "rpm": 1500.0, "cases": [
    {"race": "outer", "width_mm": w, "load_kg": m, "lubricated": False, "worst_pct": v}
    for (w, m, v) in [(0.5, 12.0, 0.2), (0.5, 22.0, 0.3), (1.0, 12.0, 4.0), (1.0, 22.0, 0.5)]]}


def scen(width_mm, load_kg, balls="quasistatic", rpm=1500.0, lub=False):
    return Scenario(defects=(Defect("outer", width_mm * 1e-3, 1e-4),), load=load_kg * G,
                    speed=rpm * 2 * 3.141592653589793 / 60, lubricated=lub,
                    options=Options(balls=balls))


def test_note_on_and_between_grid_points():
    assert note(scen(0.5, 22.0), vmap=MAP) is None                     # 0.3 %: within 1 %
    n = note(scen(1.0, 12.0), vmap=MAP)
    assert n is not None and "4" in n and "outer 1 mm, 12 kg, dry" in n
    # between 0.5 and 1 mm and between 12 and 22 kg: the worst of the four corners
    worst, near = mapped_error(scen(0.7, 17.0), MAP)
    assert worst == 4.0 and len(near) == 4
    assert note(scen(0.7, 17.0), vmap=MAP) is not None
    # beyond the grid: the nearest edge
    assert mapped_error(scen(0.3, 30.0), MAP)[0] == 0.3


def test_silent_for_the_full_model_and_outside_the_map():
    assert note(scen(1.0, 12.0, balls="dynamic"), vmap=MAP) is None
    assert note(scen(1.0, 12.0, rpm=3000.0), vmap=MAP) is None          # another speed
    assert note(scen(1.0, 12.0, lub=True), vmap=MAP) is None            # not in this map


def test_the_committed_map_covers_the_paper_grid():
    m = load_map()
    assert m is not None and len(m["cases"]) == 72
    assert {c["load_kg"] for c in m["cases"]} == {0.0, 12.0, 22.0, 32.0}
