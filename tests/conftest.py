from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
from gptc_studies import build


@pytest.fixture(scope="session")
def built_fmus():
    """The FMUs in fmus/, which must be built from the current sources."""
    stale = build.stale_fmus()
    if stale:
        pytest.fail("FMUs not built from the current sources (run gptc build): "
                    + "; ".join(stale.values()))
    return ROOT / "fmus"
