"""The sweep's console table shows every varied axis, under the name the user gave it."""
import math

from studies.cli import main
from studies.sweep import console_table, varied_columns

G0 = 9.80665


def _row(cid, rpm, load_kg, race="outer", lub=False, rtol=None, ok=True):
    r = {"case_id": cid, "ok": ok, "status": 0, "error_type": None, "message": "",
         "bearing": "shah2019", "speed": rpm * math.pi / 30, "rpm": float(rpm),
         "load": load_kg * G0, "load_kg": float(load_kg), "lubricated": lub, "n_defects": 1,
         "race": race, "width": 5e-4, "width_mm": 0.5, "depth": 1e-4, "depth_mm": 0.1,
         "angle": 0.0, "angle_deg": 0.0, "solver": "cvode", "duration": 0.1, "settle": 0.05,
         "output_rate": 20000.0, "steps": 100, "fault": "BPFO", "amp_1x_mm_s": 0.1,
         "velocity_rms_mm_s": 1.0, "scenario_json": "{}"}
    if rtol is not None:
        r["rtol"] = rtol
    return r


def test_varied_columns_pick_each_axis_once_in_the_users_unit():
    rows = [_row("a", 1000, 12), _row("b", 1500, 12)]
    assert varied_columns(rows) == ["rpm"]                 # not speed too, not the stats
    rows = [_row("a", 1000, 12, rtol=1e-3), _row("b", 1000, 32, rtol=1e-4, lub=True)]
    assert varied_columns(rows) == ["load_kg", "lubricated", "rtol"]
    assert varied_columns(rows, given={"load_n"}) == ["load", "lubricated", "rtol"]
    assert varied_columns([_row("a", 1000, 12)]) == []


def test_console_table_tells_two_speeds_apart():
    rows = [_row("a" * 16, 1000, 12), _row("b" * 16, 1500, 12)]
    lines = console_table(rows)
    assert lines[0].split() == ["case_id", "rpm", "1x", "fault", "mm/s", "RMS", "mm/s",
                                "status"]
    assert lines[1].split()[:2] == ["a" * 16, "1000"] and lines[2].split()[:2] == ["b" * 16,
                                                                                   "1500"]
    # nothing varies: the base's race, load, width and contacts
    one = console_table(rows[:1])
    assert one[0].split()[:8] == ["case_id", "race", "load", "kg", "width", "mm", "contacts",
                                  "1x"]
    assert one[1].split()[1:5] == ["outer", "12", "0.5", "dry"]
    # N when the loads were given in N
    rows = [_row("a", 1000, 100 / G0), _row("b", 1000, 200 / G0)]
    text = "\n".join(console_table(rows, given={"load_n"}))
    assert "load N" in text and " 100 " in text and " 200 " in text


def test_cli_sweep_prints_the_varied_speed(tmp_path, capsys):
    assert main(["sweep", "--vary", "rpm=1000,1500", "--loads-kg", "12", "--duration", "0.05",
                 "--settle", "0.02", "--workers", "1", "--out", str(tmp_path / "sw"),
                 "--no-progress"]) == 0
    out = capsys.readouterr().out.splitlines()
    head = next(i for i, s in enumerate(out) if s.split()[:1] == ["case_id"])
    assert out[head].split()[:2] == ["case_id", "rpm"]
    assert [out[head + k].split()[1] for k in (1, 2)] == ["1000", "1500"]
