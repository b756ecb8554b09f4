"""Short runs of every compiled path, for scripts/memcheck.sh (valgrind memcheck).

CVODE with events (dry and lubricated, arrowhead and dense linear solvers, analytic and
difference-quotient Jacobians, the arrowhead's dense shadow), RK4 with events, and the error
paths: too much work, a non-finite right-hand side, options refused, Ctrl-C inside a CVode call,
freeing twice, constructing and dropping many integrators.
"""
from dataclasses import replace
import _thread
import os
import signal
import sys
import threading

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from bearing_cy import Defect, Scenario  # noqa: E402
from bearing_cy._model import Kernel  # noqa: E402
from bearing_cy.static import equilibrium  # noqa: E402
from solvers import SolverError, simulate  # noqa: E402
from solvers._cvode import CvodeIntegrator  # noqa: E402
from solvers._rk4 import Rk4Integrator  # noqa: E402


# a shell's background job starts with SIGINT ignored, and interrupt_main() then does nothing
signal.signal(signal.SIGINT, signal.default_int_handler)


def say(*a):
    print("[memcheck]", *a, flush=True)


two = (Defect("outer", 0.5e-3), Defect("inner", 0.5e-3, angle=1.0))
s = Scenario(defects=two)
r = simulate(s, "cvode", duration=0.03, settle=0.0, output_rate=5e3)
say("cvode dry arrowhead", r.message, len(r.events), "events")
r = simulate(s.with_(lubricated=True), "cvode", duration=0.005, settle=0.0, output_rate=5e3,
             linear_solver="dense", jacobian="dq")
say("cvode lubricated dense dq", r.message, len(r.events), "events")
r = simulate(s, "cvode", duration=0.005, settle=0.0, output_rate=5e3, method="adams")
say("cvode adams", r.message)
r = simulate(s, "rk4", duration=0.004, settle=0.0, output_rate=5e3)
say("rk4", r.message, len(r.events), "events")

k, y0 = s.kernel(), equilibrium(s)
integ = CvodeIntegrator(k, 0.0, y0)
integ._linsol_debug(check=True, shadow=True)
integ.advance(np.linspace(1e-4, 2e-3, 20))
say("arrowhead shadow", integ._linsol_debug(shadow=False)["shadow_solves"], "shadow solves")
integ._free()
integ._free()

# error paths
try:
    simulate(s, "cvode", duration=0.005, settle=0.0, max_num_steps=5)
except SolverError as e:
    say("too much work:", e.flag, e.t)
p = replace(s.kernel_params(), Mb=0.0)
bad = CvodeIntegrator(Kernel(p), 0.0, y0)
bad.advance([1e-4, 2e-4])
say("non-finite rhs:", bad.message.split(":")[0])
del bad
try:
    simulate(s, "rk4", duration=0.002, settle=0.0, dt=1e-4)
except SolverError as e:
    say("rk4 non-finite:", e.flag)
for kw in (dict(rtol=-1.0), dict(method="x"), dict(atol=[1.0, 2.0])):
    try:
        CvodeIntegrator(k, 0.0, y0, **kw)
    except (ValueError, TypeError) as e:
        say("refused:", type(e).__name__)
# Ctrl-C inside one long CVode call (the right-hand side polls the signal handlers)
integ = CvodeIntegrator(k, 0.0, y0, max_num_steps=10**8)
timer = threading.Timer(2.0, _thread.interrupt_main)
timer.start()
try:
    integ.advance([100.0])
except KeyboardInterrupt:
    say("interrupted at t =", integ.t)
timer.join()
integ.advance([integ.t + 1e-4])
say("continued after the interrupt:", integ.message)
del integ
# many integrators
for i in range(200):
    it = CvodeIntegrator(k, 0.0, y0, linear_solver="dense" if i % 2 else "arrowhead")
    if i % 20 == 0:
        it.advance([1e-6])
    Rk4Integrator(k, 0.0, y0)
say("done")
