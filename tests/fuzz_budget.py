"""The fuzzers' budgets (examples per run, derandomized: the same examples every run): a
developer's, for the README's test command, and the CI's, larger (``.ci/run`` sets
``GPTC_FUZZ=ci``).  Larger budgets reach further into the same generators; the README's run
still meets every kind of input each fuzzer makes."""

import os

#: fuzzer: (the developer's budget, the CI's)
BUDGETS = {
    "scenarios": (150, 3000),     # malformed scenario files (tests/master/test_fuzz.py)
    "ssp": (150, 600),            # mutated SSP packages (idem)
    "sweeps": (200, 800),         # malformed sweep files (idem)
    "paths": (250, 500),          # hostile command-line paths (idem)
    "boundary": (100, 400),       # FMI call sequences per FMU (tests/gptc_fmi/test_boundary_fuzz.py)
    "sanitized": (15, 30),        # the same under ASan + UBSan (tests/gptc_fmi/test_sanitizers.py)
}


def budget(fuzzer: str) -> int:
    """The budget of ``fuzzer`` in this run: the CI's with GPTC_FUZZ=ci, else the developer's."""
    developer, ci = BUDGETS[fuzzer]
    return ci if os.environ.get("GPTC_FUZZ", "") == "ci" else developer
