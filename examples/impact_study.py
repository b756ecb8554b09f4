"""An impact study: an inner-race defect, the event log of every defect entry and exit, and the
largest contact force with its Hertz pressure.

    python examples/impact_study.py
"""
from bearing_cy import Scenario
from solvers import simulate


def main(duration=0.2):
    s = Scenario.from_units(rpm=1500, load_kg=22, race="inner", width_mm=1.0)
    r = simulate(s, duration=duration, settle=0.05)
    ev = r.events.to_pandas()                 # one row per defect entry or exit
    kept = ev[~ev.settling]                   # those after the settling time
    print(f"{len(ev)} events ({len(ev) - len(kept)} during settling); the first after it:")
    print(kept.head(6).to_string())
    im = r.impacts
    print(f"peak contact force {im['peak_force_n']:.1f} N on ball {im['ball']} ({im['race']} "
          f"race) at t = {im['t']:.5f} s: Hertz pressure {im['peak_stress_pa'] / 1e9:.3g} GPa")
    return r, kept


if __name__ == "__main__":
    main()
