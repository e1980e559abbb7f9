import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from master import build  # noqa: E402


@pytest.fixture(scope="session")
def built_fmus():
    """The FMUs in fmus/, which must be built from the current sources."""
    stale = build.stale_fmus()
    if stale:
        pytest.fail("FMUs not built from the current sources (run python master/build.py): "
                    + "; ".join(stale.values()))
    return ROOT / "fmus"
