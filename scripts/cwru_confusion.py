"""Run ``analyze`` on the 17 CWRU records of ``<repo>/../shared/data/cwru`` and print the
confusion matrix of ``diagnosis.fault`` (rows: the data centre's label; columns: the verdict).

Each record is analysed as the issue's "done when" asks: its own channel (``_DE_time`` with the
6205 for the drive-end files, ``_FE_time`` with the 6203 for the fan-end ones), ``--fs 12000``,
the speed from the file, through the command line (``python -m studies.cli analyze ... --json``).

    PYTHONPATH=. python3 scripts/cwru_confusion.py [--data DIR] [--repo DIR] [--verbose]

``--repo`` analyses with another checkout's code (e.g. /work/main for the "before" matrix).
"""
from __future__ import annotations

import argparse
import glob
import json
import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
FAULTS = ("outer", "inner", "ball", "cage", "none")
TRUTH = {"IR": "inner", "OR": "outer", "B": "ball"}


def records(data):
    """(path, var, bearing, truth) of every CWRU record in ``data``."""
    out = []
    for p in sorted(glob.glob(os.path.join(data, "12k_*.mat"))):
        name = os.path.basename(p)
        m = re.match(r"12k_(Drive|Fan)_End_(IR|OR|B)\d+.*_(\d+)\.mat$", name)
        if not m:
            continue
        end, kind, num = m.groups()
        ch = "DE" if end == "Drive" else "FE"
        out.append((p, f"X{int(num):03d}_{ch}_time", "skf6205" if ch == "DE" else "skf6203",
                    TRUTH[kind]))
    return out


def analyze(path, var, bearing, repo):
    env = dict(os.environ, PYTHONPATH=repo, MPLBACKEND="Agg")
    cmd = [sys.executable, "-m", "studies.cli", "analyze", path, "--var", var, "--fs", "12000",
           "--bearing", bearing, "--json"]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=repo)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {p.stderr.strip()[-400:]}")
    return json.loads(p.stdout)["diagnosis"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=os.path.join(REPO, "..", "shared", "data", "cwru"))
    ap.add_argument("--repo", default=REPO, help="checkout whose code analyses (default this one)")
    ap.add_argument("--verbose", action="store_true", help="one line per record")
    a = ap.parse_args(argv)
    recs = records(a.data)
    if not recs:
        print(f"no CWRU records in {a.data}", file=sys.stderr)
        return 2
    M = {t: {f: 0 for f in FAULTS} for t in ("outer", "inner", "ball")}
    for path, var, bearing, truth in recs:
        d = analyze(path, var, bearing, a.repo)
        M[truth][d["fault"]] += 1
        extra = ""
        if "faults" in d:
            extra = "  faults: " + ", ".join(f"{e['fault']} ({e['confidence']})"
                                             for e in d["faults"])
        print(f"{os.path.basename(path):<36} {var:<14} {truth:<6} -> {d['fault']:<6} "
              f"({d['confidence']}){extra}")
        if a.verbose:
            print(f"    {d['reason']}")
    print()
    print(f"{'label / verdict':<16}" + "".join(f"{f:>7}" for f in FAULTS))
    for t, row in M.items():
        print(f"{t:<16}" + "".join(f"{row[f]:>7}" for f in FAULTS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
