"""gptc: the mathematics of Ding, Shi & Wei (2025), "Adaptive Global Predefined-Time Control
Method of Aerospace Aircraft" (Aerospace 12, 580), without any FMI code.

Modules: jets (exact Taylor-mode derivatives), laws (u_pt, eqs. 11/22/26/31/34), performance
(rho, eqs. 16-17; tan transform, eq. 19), backstepping (controller, eqs. 20-35), observer
(eqs. 9-15), chain and disturbance (the Sec. 4.1 plant), events (state jumps, servo limits),
timing (prediction over a computation delay, delayed inputs), aircraft, aircraft_symbolic and
linearization (Sec. 2.2), baselines (FAPTC, NATCC), cse (the code generators' common-subexpression elimination, build time only).
Pure Python (math only): FMUs that bundle it need no third-party package (sympy is imported
only by the code generators, at build time).

Every module is imported here, and the generated modules' source digests are read here, at the
first import: the pythonfmu FMUs of one process share one ``sys.modules``, so the first FMU's copy
of this package serves every later one, and a host may delete that FMU's extracted folder after
its run (fmpy.simulate_fmu does); nothing is read from the package's folder after this.
"""

from . import (aircraft, aircraft_symbolic, backstepping, backstepping_codegen,  # noqa: F401
               baselines, chain, cse, disturbance, events, jets, laws, linearization, observer,
               performance, timing)

aircraft_symbolic.source_digest()
backstepping_codegen.source_digest()
for _generated in ("_aircraft_generated", "_backstepping_generated"):
    try:  # (checked for freshness where they are used)
        __import__(f"{__name__}.{_generated}")
    except ImportError:  # not generated yet (a source checkout before gptc build)
        pass
