"""The FMU boundary under hostile hosts (issue 18, item 4): hypothesis-generated sequences of
FMI calls, any order and any arguments (NaN, inf, huge, negative, NULL, garbage state blobs and
handles, odd resource URIs), made through ctypes on every FMU in a child process: the child never
crashes or hangs, no buffer is overrun, and every call FMI 2.0 does not allow returns fmi2Error
with a message naming the function (tests/boundary_fuzz.py has the oracle).

The FMUs are extracted into a folder named with 'é', '#', '%' and a space, so every resource URI
is one a careless host gets wrong.  The budget here is tests/fuzz_budget.py's, sequences per FMU
(100 in the README's test command, 400 in CI; derandomized: the same sequences every run); benchmarks/fuzz_boundary.py runs
longer, random ones."""

import os
import sys

import pytest

import boundary_fuzz
from fuzz_budget import budget

EXAMPLES = budget("boundary")

pytestmark = pytest.mark.skipif(sys.platform != "linux" or os.uname().machine != "x86_64",
                                reason="the FMUs' binaries are built for linux64 only")


@pytest.mark.parametrize("name", boundary_fuzz.NAMES)
def test_every_call_sequence_is_answered_and_every_illegal_call_is_an_error(name, models,
                                                                            children):
    tally = boundary_fuzz.fuzz(models[name], children(name), EXAMPLES)
    assert tally.sequences >= EXAMPLES and tally.illegal > 0, tally
