"""Ending a process that has run pythonfmu FMUs.

The FMUs' shared libraries stay loaded for the life of the process (see master.cosim); their
C++ static destructors then run during interpreter finalisation, and about one exit in six of a
process that ran several co-simulations aborted there with heap corruption ("corrupted
double-linked list", reproduced with master/compare.py).  The command-line entry points therefore
run the atexit handlers (which remove the extracted FMUs), flush, and leave with os._exit."""

import atexit
import os
import sys


def hard_exit(code: int) -> None:
    """Run the atexit handlers, flush stdout and stderr and end the process with the exit
    status ``code`` (os._exit: no interpreter finalisation)."""
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
