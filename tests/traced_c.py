"""Compile functions printed by :mod:`gptc.ccode` into a shared library and call them through
ctypes (the tests of the generated C against the Python functions it was traced from)."""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Callable, Dict, List, Sequence, Tuple

from fmu_front.build_front import compile_shared
from gptc import ccode


def library(functions: Dict[str, Tuple[str, Sequence, int]], folder: Path) -> ctypes.CDLL:
    """Compile ``functions`` (name -> (C text of :func:`gptc.ccode.function`, its args, its
    number of outputs)) into ``folder``/traced.so with flags that would break the equality
    but for the generated header's preamble (:data:`gptc.ccode.PREAMBLE`): -O3, contraction
    allowed and, on a processor that has it, fused multiply-add (-mfma); none of the project's
    :data:`gptc.ccode.CFLAGS`."""
    texts = [text for text, _, _ in functions.values()]
    entries = [ccode.entry_point(name, args, k) for name, (_, args, k) in functions.items()]
    source = folder / "traced.c"
    source.write_text(ccode.header("TRACED_H", texts, "traced functions under test")
                      + "\n".join(entries) + "\n")
    out = folder / "traced.so"
    fma = ["-mfma"] if " fma " in Path("/proc/cpuinfo").read_text() else []
    compile_shared("the traced functions", ["-shared", "-fPIC", "-O3", "-ffp-contract=fast", *fma,
                                            str(source), "-lm"], out)
    return ctypes.CDLL(str(out))


def caller(lib: ctypes.CDLL, name: str, n_in: int, n_out: int) -> Callable[[Sequence[float]],
                                                                          List[float]]:
    """``values -> outputs`` of the compiled ``name`` (n_in doubles in, n_out out)."""
    entry = getattr(lib, f"{name}_entry")
    In, Out = ctypes.c_double * n_in, ctypes.c_double * n_out

    def call(values: Sequence[float]) -> List[float]:
        out = Out()
        entry(In(*values), out)
        return list(out)

    return call
