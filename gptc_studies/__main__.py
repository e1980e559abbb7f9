"""``python -m gptc_studies``: the ``gptc`` command (gptc_studies/cli.py)."""

import sys

from gptc_studies.cli import main

sys.exit(main())
