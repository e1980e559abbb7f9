"""C code traced from the core's own Python functions: one source for the Python and native blocks.

A native FMU (``native_fmu/``) must compute what the Python FMU computes, bit for bit.  Rather
than writing a law twice, :func:`function` runs the very Python function the Python block runs
(a law of :mod:`gptc.laws`, the generated controller code of :mod:`gptc.backstepping_codegen`,
the aircraft's generated model, a chain prediction of :mod:`gptc.timing`, ...) once on
:class:`Var` arguments.  A Var records every floating-point operation applied to it, in the order
Python performs it, and the recording is printed as C: one ``const double`` per operation, each
a single IEEE operation (``+ - * /``, unary ``-``) or a libm call (``pow`` for ``**``, ``fabs``
for ``abs``, ``sin cos tan exp log sqrt atan atan2 copysign`` from :mod:`math`).

Why the results are equal: CPython evaluates ``a + b + c`` as ``(a + b) + c``, converts an int
operand exactly to double, and computes ``float ** float`` with the C library's ``pow`` and
``math.f(x)`` with its ``f``; the printed C performs the same operations on the same operands,
one per statement (no re-association is possible), with no fused multiply-add and libm's own
``pow`` whatever the compiler flags (:data:`PREAMBLE`: GCC -O2 would otherwise replace
``pow(x, -2.0)`` by ``1 / (x * x)``, which rounds differently), against the same libm.
A call of a math function on constants only is computed by Python while tracing (never folded
by the C compiler, whose folding is correctly rounded where libm may not be).  Identical operations on identical operands are recorded
once (their results are identical), and operations no output depends on are not printed.

Limits, each raising :class:`TraceError`: a comparison or branch on a traced value (branches stay
in the block's C glue, which mirrors the Python method it names), ``float()``/``int()`` of one,
and an operation this module does not know.  ``sum()`` is recorded as CPython 3.11 performs it
on floats (a plain left-to-right sum from the int 0); CPython 3.12 sums floats with compensation,
so the equality is that of the build's Python, 3.11.

Loops over a fixed length (a chain order, a jet degree) unroll while tracing: one C function per
length.  Constants are printed with ``repr`` (the shortest decimal that reads back as the same
double).
"""

from __future__ import annotations

import contextlib
import math
from typing import Callable, Dict, Iterator, List, Sequence, Tuple, Union


#: the compiler flags of the project's builds (the generated code does not depend on them:
#: :data:`PREAMBLE`)
CFLAGS = ("-ffp-contract=off", "-fno-builtin-pow")


class TraceError(TypeError):
    """The traced function does something that cannot be printed as straight-line C."""


#: math functions a traced function may call, and their C names (binary ones take two doubles)
UNARY = {"sin": "sin", "cos": "cos", "tan": "tan", "exp": "exp", "log": "log",
         "sqrt": "sqrt", "atan": "atan", "fabs": "fabs"}
BINARY = {"atan2": "atan2", "copysign": "copysign", "pow": "pow"}
#: what the printed C calls for an operation, where not its own name (see :data:`PREAMBLE`)
C_NAMES = {"pow": "gptc_pow"}

#: the start of every generated header: whatever the compiler flags of a rebuild (fmpy's CMake
#: build of an FMU's sources uses -O3, a user's may add -march=native), no fused multiply-add
#: (the pragmas) and libm's own pow (called through a volatile pointer, which no compiler can
#: see through: GCC -O2 replaces pow(x, -2.0) by 1 / (x * x), which rounds differently)
PREAMBLE = """#if defined(__clang__)
#pragma clang fp contract(off)
#elif defined(__GNUC__)
#pragma GCC optimize ("fp-contract=off")
#elif defined(_MSC_VER)
#pragma fp_contract (off)
#endif
static double (*const volatile gptc_pow)(double, double) = pow;
"""


class Tape:
    """The operations recorded while tracing one function (hash-consed: an operation on the
    same operands is recorded once)."""

    def __init__(self) -> None:
        self.ops: List[Tuple[str, tuple]] = []   # (op, operands); operand: a Var index or float
        self._seen: Dict[tuple, int] = {}

    def record(self, op: str, *operands) -> "Var":
        """The Var of ``op`` (a C operator or libm name, "neg", or "in" for the argument whose
        index is the one operand) applied to ``operands`` (Vars or numbers)."""
        key = (op,) + tuple(("v", o.index) if isinstance(o, Var) else ("c", _const(o))
                            for o in operands)
        index = self._seen.get(key)
        if index is None:
            index = len(self.ops)
            self.ops.append((op, key[1:]))
            self._seen[key] = index
        return Var(self, index)


def _const(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TraceError(f"cannot trace an operation with {value!r} ({type(value).__name__})")
    return float(value)  # an int operand: CPython converts it exactly the same way


class Var:
    """A traced double: arithmetic on it records the operation on its :class:`Tape` ``tape``;
    ``index``: the operation that computes it."""

    __slots__ = ("tape", "index")

    def __init__(self, tape: Tape, index: int):
        self.tape, self.index = tape, index

    def _bin(self, op, other, reverse=False):
        if isinstance(other, Var) and other.tape is not self.tape:
            raise TraceError("operands from two different traces")
        return self.tape.record(op, other, self) if reverse else self.tape.record(op, self, other)

    def __add__(self, o): return self._bin("+", o)
    def __radd__(self, o): return self._bin("+", o, True)
    def __sub__(self, o): return self._bin("-", o)
    def __rsub__(self, o): return self._bin("-", o, True)
    def __mul__(self, o): return self._bin("*", o)
    def __rmul__(self, o): return self._bin("*", o, True)
    def __truediv__(self, o): return self._bin("/", o)
    def __rtruediv__(self, o): return self._bin("/", o, True)
    def __pow__(self, o): return self._bin("pow", o)
    def __rpow__(self, o): return self._bin("pow", o, True)
    def __neg__(self): return self.tape.record("neg", self)
    def __pos__(self): return self
    def __abs__(self): return self.tape.record("fabs", self)

    def _refuse(self, *_):
        raise TraceError("a traced value decides a branch or is converted to a Python number: "
                         "keep that in the block's C glue")

    __bool__ = __float__ = __int__ = __index__ = __lt__ = __le__ = __gt__ = __ge__ = _refuse
    __eq__ = __ne__ = __floordiv__ = __mod__ = __rfloordiv__ = __rmod__ = _refuse
    __hash__ = None  # type: ignore[assignment]


def _traced_math(name: str, fn: Callable) -> Callable:
    """math.<name>, recording the call when an argument is a Var."""
    def call(*args):
        var = next((a for a in args if isinstance(a, Var)), None)
        if var is None:
            return fn(*args)
        if name in UNARY and len(args) == 1:
            return var.tape.record(name, *args)
        if name in BINARY and len(args) == 2:
            return var.tape.record(name, *args)
        raise TraceError(f"math.{name} cannot be traced")

    call.__name__ = name
    return call


class TracingMath:
    """A stand-in for the :mod:`math` module while tracing: its functions record calls on Vars
    (``math.prod`` and the constants are the module's own: prod multiplies with ``*``)."""

    def __getattr__(self, name: str):
        value = getattr(math, name)
        if name in UNARY or name in BINARY:
            return _traced_math(name, value)
        if callable(value) and name not in ("prod", "factorial", "isfinite", "radians",
                                            "degrees"):
            return _traced_math(name, value)  # refuses Vars, passes numbers through
        return value


@contextlib.contextmanager
def tracing(*modules) -> Iterator[None]:
    """Within the block, ``math`` in each of ``modules`` (and the elementary functions of
    :mod:`gptc.jets`) record their calls on Vars."""
    from . import jets

    saved = [(m, "math", m.math) for m in modules if hasattr(m, "math")]
    saved += [(jets, f"_{n}", getattr(jets, f"_{n}")) for n in ("sin", "cos", "tan", "exp")]
    traced = TracingMath()
    try:
        for module, attr, value in saved:
            setattr(module, attr, traced if attr == "math" else getattr(traced, attr[1:]))
        yield
    finally:
        for module, attr, value in saved:
            setattr(module, attr, value)


Shape = Union[None, int]   # an argument: a scalar (None) or a list of that many scalars
Nested = Union["Var", float, Sequence["Nested"]]


def _flatten(value: Nested) -> List[Union[Var, float]]:
    if isinstance(value, (Var, int, float)) and not isinstance(value, bool):
        return [value]
    if isinstance(value, (list, tuple)):
        return [leaf for item in value for leaf in _flatten(item)]
    raise TraceError(f"the traced function returned {type(value).__name__}, not numbers")


def _c_const(x: float) -> str:
    if math.isnan(x):
        return "NAN"
    if math.isinf(x):
        return "INFINITY" if x > 0 else "(-INFINITY)"
    text = repr(x)
    return f"({text})" if x < 0 or text.startswith("-") else text


def function(name: str, fn: Callable, args: Sequence[Tuple[str, Shape]], doc: str,
             modules: Sequence = ()) -> Tuple[str, int]:
    """C source of ``static void name(<args>, double out[K])`` computing ``fn`` and K.

    args: the C arguments in order, (name, None) for a double, (name, m) for ``const double
    name[m]``; ``fn`` is called with one Var (or a list of m Vars) per argument, in that order,
    and returns numbers or nested lists/tuples of them, flattened into ``out`` in order.
    modules: the modules whose ``math`` the traced code calls (see :func:`tracing`).  doc: the
    comment above the function (the equations it implements)."""
    tape = Tape()
    inputs: List[str] = []
    values = []
    for arg, shape in args:
        if shape is None:
            values.append(tape.record("in", len(inputs)))
            inputs.append(arg)
        else:
            values.append([tape.record("in", len(inputs) + k) for k in range(shape)])
            inputs.extend(f"{arg}[{k}]" for k in range(shape))
    with tracing(*modules):
        result = _flatten(fn(*values))
    return _print(name, args, inputs, tape, result, doc), len(result)


def _print(name, args, inputs, tape: Tape, result, doc: str) -> str:
    live = set()
    stack = [r.index for r in result if isinstance(r, Var)]
    while stack:  # the operations an output depends on
        i = stack.pop()
        if i in live:
            continue
        live.add(i)
        stack += [o[1] for o in tape.ops[i][1] if o[0] == "v"]

    def operand(o) -> str:
        return f"t{o[1]}" if o[0] == "v" else _c_const(o[1])

    signature = ", ".join(f"double {a}" if s is None else f"const double {a}[{s}]"
                          for a, s in args)
    lines = ["/* " + doc.replace("*/", "* /").replace("\n", "\n * ") + " */",
             f"static void {name}({signature}{', ' if args else ''}double out[{len(result)}]) {{"]
    for i, (op, ops) in enumerate(tape.ops):
        if i not in live:
            continue
        if op == "in":
            expr = inputs[int(ops[0][1])]
        elif op == "neg":
            expr = f"-{operand(ops[0])}"
        elif op in "+-*/":
            expr = f"{operand(ops[0])} {op} {operand(ops[1])}"
        else:
            expr = f"{C_NAMES.get(op, op)}({', '.join(operand(o) for o in ops)})"
        lines.append(f"    const double t{i} = {expr};")
    for k, r in enumerate(result):
        lines.append(f"    out[{k}] = {f't{r.index}' if isinstance(r, Var) else _c_const(r)};")
    lines.append("}")
    return "\n".join(lines)


def header(guard: str, functions: Sequence[str], doc: str, defines: Dict[str, object] = {}) \
        -> str:
    """A C header of the ``functions`` (texts of :func:`function`) with ``#define`` lines for
    ``defines`` (numbers printed exactly; names as given), guarded by ``guard``; ``doc``: its
    first comment."""
    out = ["/* " + doc.replace("*/", "* /").replace("\n", "\n * ") + " */",
           f"#ifndef {guard}", f"#define {guard}", "#include <math.h>", "", PREAMBLE]
    for key, value in defines.items():
        out.append(f"#define {key} {_c_const(float(value)) if isinstance(value, float) else value}")
    out.append("")
    out.append("\n\n".join(functions))
    out += ["", f"#endif /* {guard} */", ""]
    return "\n".join(out)


def entry_point(name: str, args: Sequence[Tuple[str, Shape]], outputs: int) -> str:
    """C source of ``void <name>_entry(const double *in, double *out)``: calls :func:`function`'s
    ``name`` with its ``args`` taken in order from ``in`` (for tests and benchmarks that call the
    generated code through ctypes); ``outputs``: how many it writes to ``out``."""
    parts, offset = [], 0
    for _, shape in args:
        parts.append(f"in[{offset}]" if shape is None else f"in + {offset}")
        offset += 1 if shape is None else shape
    return (f"void {name}_entry(const double *in, double *out) {{ "
            f"{name}({', '.join(parts + ['out'])}); }}  /* {offset} inputs, {outputs} outputs */")
