"""Symbolic derivation of the feedback linearisation (eq. 7) and code generation, once, at build
time (by ``gptc build``).

The model is not written again here: :meth:`gptc.aircraft.Aircraft.rhs` is evaluated on sympy
symbols (states, servo commands, moments and vehicle parameters), giving the vector field f.
Then, by symbolic differentiation along f (Lie derivatives, nominal model, Md = 0):

    sigma'   = f_sigma
    sigma''  = (d sigma' / dx) f
    sigma''' = (d sigma'' / dx) f  =  F(sigma, omega, delta) + B(sigma) delta_c       (7)

    F = sigma'''|_(delta_c = 0),      B = d sigma''' / d delta_c

(sigma''' is affine in delta_c because delta_c enters only through delta' of eq. 5).  The result
is printed, after common-subexpression elimination, as plain Python (``math`` only) into
``gptc/_aircraft_generated.py``, together with f itself for the plant's RK4 and the plant's
outputs: the jets of degree 3 of sigma along the true model (:meth:`gptc.aircraft.Aircraft.taylor`
evaluated on symbols, the moments' jets symbols too), which the plant reports as sigma, sigma',
sigma'', sigma''' at each communication point (about 5x faster than the jet arithmetic).  The generated file
records a digest of the sources it was derived from; :func:`load` regenerates it when stale.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
from pathlib import Path
from types import SimpleNamespace

HERE = Path(__file__).resolve().parent
TARGET = HERE / "_aircraft_generated.py"
SOURCES = ("aircraft.py", "aircraft_symbolic.py", "jets.py", "cse.py")
STATE = ("alpha", "beta", "bank", "wx", "wy", "wz", "dx", "dy", "dz")
PARAMS = ("S", "L", "Jxx", "Jxy", "Jyy", "Jzz", "Cmx_alpha", "Cmy_beta", "Cmz_alpha", "Cmx0",
          "Cmy0", "Cmz0", "Cmx_delta", "Cmy_delta", "Cmz_delta", "qbar", "tau")


@functools.lru_cache(maxsize=None)
def source_digest() -> str:
    """SHA-256 of the sources the generated module is derived from (read once per process:
    see the note in gptc/__init__.py)."""
    h = hashlib.sha256()
    for name in SOURCES:
        h.update((HERE / name).read_bytes())
    return h.hexdigest()


class _SymbolicMoment:
    """A moment input as symbols (stands in for gptc.disturbance.Disturbance): its value, or
    its normalised Taylor coefficients ``coefficients`` (of degree >= any asked for)."""

    def __init__(self, symbol, coefficients=()):
        self.symbol = symbol
        self.coefficients = list(coefficients)

    def jet(self, t, degree):
        if self.coefficients:
            return self.coefficients[:degree + 1]
        return [self.symbol] + [0] * degree


#: the degree of the angle jets the plant reports (sigma ... sigma''')
JET_DEGREE = 3


def derive():
    """(x, dc, md, P, f, F, B) as sympy objects."""
    import sympy as sp

    from .aircraft import Aircraft

    x = sp.symbols(STATE)
    dc = sp.symbols("dx_c dy_c dz_c")
    md = sp.symbols("Mdx Mdy Mdz")
    P = {name: sp.Symbol(name) for name in PARAMS}
    ns = SimpleNamespace(**P, Q=P["qbar"] * P["S"] * P["L"])
    model = Aircraft(ns, [_SymbolicMoment(m) for m in md])
    f = sp.Matrix([d[0] for d in model.rhs(0.0, [[v] for v in x], dc)])
    f0 = f.subs({m: 0 for m in md})                   # nominal: Md = 0
    X = sp.Matrix(x)
    s1 = f0[:3, 0]
    s2 = s1.jacobian(X) * f0
    s3 = s2.jacobian(X) * f0
    B = s3.jacobian(sp.Matrix(dc))
    F = s3.subs({c: 0 for c in dc})
    return x, dc, md, P, f, F, B


def derive_angle_jets(degree: int = JET_DEGREE):
    """(x, dc, mdj, P, jets): the normalised Taylor coefficients of degree ``degree`` of
    (alpha, beta, bank) at t along the true model (eqs. 3-5) with delta_c held, as sympy
    expressions of the state x, the commands dc, the moments' coefficients mdj (three lists of
    ``degree`` symbols: Md, Md', Md''/2, ...) and the parameters P: what
    :meth:`gptc.aircraft.Aircraft.taylor` computes, evaluated on symbols."""
    import sympy as sp

    from .aircraft import Aircraft

    x = sp.symbols(STATE)
    dc = sp.symbols("dx_c dy_c dz_c")
    mdj = [list(sp.symbols(f"Md{a}_0:{degree}")) for a in "xyz"]
    P = {name: sp.Symbol(name) for name in PARAMS}
    ns = SimpleNamespace(**P, Q=P["qbar"] * P["S"] * P["L"])
    model = Aircraft(ns, [_SymbolicMoment(c[0], c) for c in mdj])
    jets = model.taylor(0.0, x, dc, degree)[:3]
    return x, dc, mdj, P, jets


def _function(name, args, doc, exprs, shape):
    from sympy.printing.pycode import PythonCodePrinter

    from .cse import cse

    printer = PythonCodePrinter({"fully_qualified_modules": True})
    subs, reduced = cse(list(exprs), "c")  # = sp.cse(..., optimizations="basic"), faster
    lines = [f"def {name}({', '.join(args)}):", f'    """{doc}"""']
    lines += [f"    {', '.join(PARAMS)} = (" + ", ".join(f"p.{n}" for n in PARAMS) + ")"]
    for sym, expr in subs:
        lines.append(f"    {sym} = {printer.doprint(expr)}")
    values = [printer.doprint(e) for e in reduced]
    if shape == "vector":
        lines.append("    return [" + ", ".join(values) + "]")
    elif shape == "jets":  # three jets of JET_DEGREE + 1 coefficients
        n = JET_DEGREE + 1
        lines.append("    return [" + ", ".join(
            "[" + ", ".join(values[i * n:(i + 1) * n]) + "]" for i in range(3)) + "]")
    else:  # F (3) then B (3x3)
        lines.append(f"    return [{', '.join(values[:3])}], [[{', '.join(values[3:6])}], "
                     f"[{', '.join(values[6:9])}], [{', '.join(values[9:12])}]]")
    return "\n".join(lines)


def generate(target: Path = TARGET) -> Path:
    """Write the generated module to ``target`` (default gptc/_aircraft_generated.py):
    ``vector_field`` (f, eqs. 3-5), ``angle_jets`` (the plant's outputs, see
    :func:`derive_angle_jets`) and ``f_and_b`` (F and B of eq. 7), with the sources' digest;
    returns ``target``."""
    import sympy as sp

    x, dc, md, P, f, F, B = derive()
    *_, md_jets, _, jets = derive_angle_jets()
    state_unpack = f"    {', '.join(STATE)} = x\n"
    vf = _function("vector_field", ["x", "dc", "md", "p"],
                   "d/dt (alpha, beta, bank, wx, wy, wz, dx, dy, dz) of eqs. 3-5 (true model).",
                   list(f), "vector")
    aj = _function("angle_jets", ["x", "dc", "mdj", "p"],
                   f"Normalised Taylor coefficients (degree {JET_DEGREE}) of (alpha, beta, bank) "
                   "along eqs. 3-5 (true model), delta_c held; mdj: the moments' coefficients.",
                   [c for jet in jets for c in jet], "jets")
    fb = _function("f_and_b", ["x", "p"],
                   "F (3) and B (3x3) of sigma''' = F + B delta_c (eq. 7), nominal, Md = 0.",
                   list(F) + list(B), "fb")
    # unpack the arguments after the docstring line
    vf = vf.replace('(true model)."""\n', '(true model)."""\n' + state_unpack
                    + "    dx_c, dy_c, dz_c = dc\n    Mdx, Mdy, Mdz = md\n")
    md_unpack = "    " + ", ".join("(" + ", ".join(str(c) for c in j) + ("," if len(j) == 1 else "")
                                  + ")" for j in md_jets) + " = mdj\n"
    aj = aj.replace('coefficients."""\n', 'coefficients."""\n' + state_unpack
                    + "    dx_c, dy_c, dz_c = dc\n" + md_unpack)
    fb = fb.replace('Md = 0."""\n', 'Md = 0."""\n' + state_unpack)
    header = (f'"""Generated by gptc.aircraft_symbolic from the sources {", ".join(SOURCES)}\n'
              f'(sympy {sp.__version__}); do not edit."""\n\nimport math\n\n'
              f'SOURCE_DIGEST = "{source_digest()}"\n'
              f'JET_DEGREE = {JET_DEGREE}\n\n\n')
    tmp = target.with_suffix(".tmp")
    tmp.write_text(header + vf + "\n\n\n" + aj + "\n\n\n" + fb + "\n")
    tmp.replace(target)
    return target


def load():
    """The generated module, regenerated first if missing or derived from other sources."""
    name = f"{__package__}._aircraft_generated"
    try:
        module = importlib.import_module(name)
        # ours only if it is the file next to this one (not another tree's copy further along
        # sys.path, e.g. through an editable install of another checkout)
        ours = Path(getattr(module, "__file__", "") or "").resolve() == TARGET.resolve()
        if ours and module.SOURCE_DIGEST == source_digest():
            return module
    except ImportError:
        pass
    generate()
    importlib.invalidate_caches()
    module = importlib.import_module(name)
    return importlib.reload(module)

