"""Monte-Carlo and parameter sweeps of a scenario on Dask (the command line; the library is the
package master/sweep/, whose cli module's docstring ``--help`` shows)."""

import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the project importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

if __name__ == "__main__":
    from master.sweep.cli import main

    sys.exit(main())
