"""Flat memory through the CLI on ``--stream-to`` runs (issue 14, finding 14; issue 24): the
summary, the signal files and the figures read the streamed files block by block (the
instrument's decimation too), and the diagnoses and the envelope figure read a bounded tail.
Peak RSS of the whole ``bearing-cy simulate --out --stream-to`` process (ru_maxrss of a
child), 1 s against 30 s simulated: the reduced model at 12 kHz keeps the long run quick (issue
24 measured 237 MB at 1 s and 378 MB at 60 s before, about 120 bytes a sample: a run that
kept its samples would grow about 70 MB by 30 s, three times the 10 % allowed)."""
import os
import resource
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

_MEASURE = textwrap.dedent("""
    import resource, subprocess, sys
    subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL)
    print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
""")


def _peak_rss_mb(tmp_path, duration, stream):
    tag = f"{duration:g}{'s' if stream else 'k'}"
    argv = [sys.executable, "-m", "studies.cli", "simulate", "--duration", str(duration),
            "--settle", "0.05", "--out", str(tmp_path / f"out{tag}"), "--no-progress",
            "--balls", "quasistatic", "--output-rate", "12000"]
    if stream:
        argv += ["--stream-to", str(tmp_path / f"run{tag}")]
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    out = subprocess.run([sys.executable, "-c", _MEASURE, *argv], check=True, cwd=tmp_path,
                         capture_output=True, text=True, env=env, timeout=900).stdout
    return int(out.split()[-1]) / 1024          # ru_maxrss is in kB on Linux


def test_streamed_cli_run_peak_memory_is_flat(tmp_path):
    short = _peak_rss_mb(tmp_path, 1.0, True)
    long_ = _peak_rss_mb(tmp_path, 30.0, True)
    print(f"peak RSS through the CLI, streamed: 1 s {short:.1f} MB, 30 s {long_:.1f} MB "
          f"({100 * (long_ / short - 1):+.1f} %)")
    assert long_ <= 1.10 * short
    files = sorted(os.listdir(tmp_path / "out30s"))
    assert "result.npz" not in files and "summary.json" in files      # the run folder is it
    # the control: 10 s kept in memory is visibly larger (the measurement sees it)
    kept = _peak_rss_mb(tmp_path, 10.0, False)
    print(f"kept in memory, 10 s: {kept:.1f} MB")
    assert kept > long_ + 20
