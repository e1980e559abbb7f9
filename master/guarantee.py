"""The predefined-time guarantee report of a run (beyond the paper):

    python master/guarantee.py SCENARIO [--limits NAME=VALUE,...] [--tol 1e-6]
                               [--domain docs/global_domain.json] [--out-dir DIR]
    python master/guarantee.py --readme        # the README section (Sec. 4.1 (a), (b), 4.2)

For every controller and observer channel: the Lemma 1 time t_s(V0), 2T/pi and T (T1) against
the achieved settling, the envelope margin, the peaks of u and of every actuator against the
limits, the conditions of the guarantee checked on the run (initial error, sampling near zero
and near the envelope, regularisation width, saturation, observer speed, late perturbations
against the domain study) and a verdict.  Writes DIR/guarantee.md, .json, .png (default
out/guarantee/<scenario stem>).  The library is the package master/guarantee/.
"""

import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the project importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

if __name__ == "__main__":
    from master.guarantee.cli import main
    from master.process import hard_exit

    hard_exit(main())
