"""A sweep to a plot: the BPFO amplitude and the velocity RMS against the load, with the reduced
model (several times faster; for screening), written to ``sweep_load.png``.

    python examples/sweep_plot.py [OUT_FOLDER]
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from studies.sweep import expand, run_sweep  # noqa: E402


def main(out="sweep_example", loads_kg=(5, 12, 22, 32), duration=0.3):
    os.makedirs(out, exist_ok=True)
    cases = expand({"duration": duration, "settle": 0.1, "balls": "quasistatic"},
                   {"load_kg": list(loads_kg)})
    rep = run_sweep(cases, os.path.join(out, "sweep.parquet"), workers=1, progress=False)
    df = rep.to_pandas().sort_values("load_kg")
    amp = "amp_1x_mm_s"               # the fault line (BPFO here), mm/s 0-pk at 1 kHz
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.5), constrained_layout=True)
    a1.plot(df["load_kg"], df[amp], "o-")
    a1.set(xlabel="load, kg", ylabel="BPFO amplitude, mm/s 0-pk", title="the fault line")
    a2.plot(df["load_kg"], df["velocity_rms_mm_s"], "s--")
    a2.set(xlabel="load, kg", ylabel="velocity RMS, mm/s", title="overall level")
    path = os.path.join(out, "sweep_load.png")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    print(df[["load_kg", amp, "velocity_rms_mm_s"]].to_string(index=False))
    print(f"wrote {path}")
    return df, path


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "sweep_example")
