"""Measured signals are read in bounded memory (issue 14, finding 5; issue 13's CSV item): a
CSV is parsed in blocks and only its wanted column is kept, and an analysis too large for the
memory limit is refused before the file is read."""
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]

_READ = textwrap.dedent("""
    import sys, json
    sys.path.insert(0, {root!r})
    import numpy as np
    from bearing_cy.signals.readers import load_signal
    hwm = lambda: [int(l.split()[1]) for l in open("/proc/self/status")
                   if l.startswith("VmHWM")][0] / 1024
    before = hwm()
    s = load_signal(sys.argv[1], var="accel")
    print(json.dumps({{"grew_mb": hwm() - before, "n": int(s.x.size), "fs": s.fs}}))
""")


def test_a_large_csv_is_read_by_blocks(tmp_path):
    n = 1_000_000
    x = np.random.default_rng(0).normal(size=n)
    p = tmp_path / "big.csv"
    with open(p, "w") as fh:                  # t, accel, tacho: three columns, one wanted
        fh.write("t,accel,tacho\n")
        np.savetxt(fh, np.c_[np.arange(n) / 12000.0, x, 2 * x], delimiter=",", fmt="%.17g")
    size_mb = p.stat().st_size / 2**20
    out = subprocess.run([sys.executable, "-c", _READ.format(root=str(ROOT)), str(p)],
                         check=True, capture_output=True, text=True, timeout=600).stdout
    d = json.loads(out.strip().splitlines()[-1])
    print(f"{size_mb:.0f} MB of CSV: peak RSS grew {d['grew_mb']:.1f} MB for {d['n']} samples")
    assert d["n"] == n and abs(d["fs"] - 12000.0) < 1e-3
    # the kept columns (accel and t, 8 MB each, joined once; the spacing of t checked) and a
    # block of text, not the file: 43 MB measured. The old reader kept every row as a list of
    # Python floats: 676 MB here (2.4 GB for a 200 MB file)
    column_mb = n * 8 / 2**20
    assert d["grew_mb"] < 8 * column_mb and d["grew_mb"] < size_mb


def test_an_analysis_above_the_memory_limit_is_refused_before_reading(tmp_path, monkeypatch,
                                                                     capsys):
    import bearing_cy.plumbing.limits as limits
    import bearing_cy.signals.readers as signals
    from studies.cli import main
    np.savetxt(tmp_path / "s.csv", np.random.default_rng(0).normal(size=20000))
    monkeypatch.setitem(limits.LIMITS, "memory", 1e6)
    monkeypatch.setattr(signals, "load_signal", lambda *a, **k: (_ for _ in ()).throw(
        AssertionError("the file was read")))
    monkeypatch.chdir(tmp_path)
    rc = main(["analyze", "s.csv", "--fs", "12000", "--rpm", "1797"])
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err
    assert "the envelope analysis of 's.csv' (2e+04 samples, from its counted rows" in err
    assert "the limit is 977 KiB" in err and "--allow-large" in err
