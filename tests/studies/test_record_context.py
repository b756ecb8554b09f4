"""Records written by `simulate --record` keep their bearing, speed, scenario and sensor, and
`analyze` reads them back, saying which inputs came from the file (issue 21, item 4)."""
import json
import math

import pytest

from studies.cli import main


@pytest.mark.parametrize("ext", ["npz", "mat"])
def test_a_simulated_record_keeps_its_bearing(tmp_path, capsys, ext):
    rec = tmp_path / f"acc.{ext}"
    assert main(["simulate", "--bearing", "skf6203", "--rpm", "1730", "--defect", "outer",
                 "--width-mm", "0.18", "--duration", "0.3", "--record", str(rec),
                 "--no-progress", "--json"]) == 0
    capsys.readouterr()
    assert main(["analyze", str(rec), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["bearing"] == "skf6203" and doc["inputs"]["bearing"]["source"] == "file"
    assert doc["inputs"]["rpm"] == {"value": pytest.approx(1730.0), "unit": "rpm",
                                    "source": "file"}
    assert doc["inputs"]["fs"]["source"] == "file"
    assert doc["inputs"]["sensor"]["value"]["quantity"] == "acceleration"
    sc = doc["inputs"]["scenario"]["value"]
    assert sc["bearing"]["n_balls"] == 8 and sc["defects"][0]["race"] == "outer"
    # the 6203's own ball-pass frequency, 3.053 x fr at 1730 rpm
    assert doc["frequencies"]["bpfo"] == pytest.approx(3.0530 * 1730 / 60, rel=2e-3)
    # the command line overrides the file, and says so
    assert main(["analyze", str(rec), "--json", "--bearing", "skf6205", "--rpm", "1750"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["bearing"] == "skf6205" and doc["inputs"]["bearing"]["source"] == "command line"
    assert doc["inputs"]["rpm"]["source"] == "command line"
    assert isinstance(doc["band_metrics"], list) and doc["band_metrics"]
    assert {"band", "peak_amplitude", "band_rms", "power_ratio"} <= set(doc["band_metrics"][0])


def test_low_speed_and_high_rate_end_in_a_verdict(tmp_path, capsys):
    # issue 24: analyze --rpm 2 or --fs 1e7 ended in an IndexError; simulate --rpm 2 crashed
    rec = tmp_path / "acc.npz"
    assert main(["simulate", "--duration", "0.3", "--record", str(rec), "--no-progress",
                 "--json"]) == 0
    capsys.readouterr()
    # the command line refuses them up front, with the reason (exit 2)
    for extra, why in ((["--rpm", "2"], "too short for --rpm = 2 rpm"),
                       (["--fs", "1e7"], "contradicts")):
        assert main(["analyze", str(rec), "--json"] + extra) == 2
        assert why in capsys.readouterr().err
    # the diagnosis itself, called past those checks, answers with its reason
    from bearing_cy.geometry import preset
    from bearing_cy.signals import diagnose, load_signal
    sig = load_signal(rec)
    for rpm, fs in ((2.0, sig.fs), (1500.0, 1e7)):
        d = diagnose(sig.x, fs, preset("shah2019").frequencies(rpm * 2 * math.pi / 60))
        assert d.fault == "none" and d.confidence == "not diagnosable"
        assert "cannot resolve" in d.reason
    assert main(["simulate", "--rpm", "2", "--duration", "0.3", "--no-progress", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)
