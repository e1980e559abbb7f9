"""Common-subexpression elimination for the build-time code generators
(:mod:`gptc.backstepping_codegen`, :mod:`gptc.aircraft_symbolic`): sympy's ``cse`` with its
"basic" optimisations, fast on expressions that share subexpressions.

``sympy.cse(exprs, optimizations="basic")`` first rewrites every expression with
``factor_terms``, which walks the expression as a tree.  The expressions traced from the jet
arithmetic are DAGs that share subexpressions massively, so that walk visits a shared node once
per path to it: 14 of the 16 s of the n = 4 controller (cProfile).  :func:`cse` runs the same
preprocessing with ``factor_terms`` memoised on subexpressions: :func:`_factor_terms` is sympy
1.14's ``factor_terms`` with a cache in its recursion.  ``factor_terms`` is a pure function of
its argument and flags (the Dummy symbols it uses are replaced back before it returns), so every
cached result is the expression sympy computes, and :func:`cse` returns exactly what
``sympy.cse(exprs, symbols=..., optimizations="basic")`` returns (tested in
``tests/gptc/test_codegen_cse.py``).  With a sympy whose ``factor_terms`` or basic optimisations
differ from the copied ones (checked by the digest of their source) it uses sympy's own, slow
but the same by definition.

sympy is imported inside the functions: this module is bundled into the FMUs with the rest of
``gptc``, which must import without sympy.
"""

from __future__ import annotations

import functools
import hashlib

#: SHA-256 of ``inspect.getsource(sympy.core.exprtools.factor_terms)`` of the sympy release
#: :func:`_factor_terms` was copied from (1.14.0)
FACTOR_TERMS_SHA256 = "7fd81cd6129f76042a2fc9fd810568c1008371d7baefa60cb532fa43360428c5"


def cse(exprs, prefix: str):
    """``sympy.cse(exprs, symbols=numbered_symbols(prefix), optimizations="basic")``, computed
    with a memoised ``factor_terms`` when the installed sympy's is the one copied here.

    exprs: a list of sympy expressions; prefix: the name stem of the generated symbols
    (``c`` gives c0, c1, ...).  Returns sympy's ``(replacements, reduced expressions)``."""
    import sympy as sp

    return sp.cse(exprs, symbols=sp.numbered_symbols(prefix), optimizations=optimizations())


@functools.lru_cache(maxsize=None)
def memoisable() -> bool:
    """Whether the installed sympy's ``factor_terms`` is the copied one and its basic cse
    optimisations are (sub_pre, sub_post), (factor_terms, None)."""
    import inspect

    from sympy.core import exprtools
    from sympy.simplify import cse_opts
    from sympy.simplify.cse_main import basic_optimizations

    source = inspect.getsource(exprtools.factor_terms)
    return (hashlib.sha256(source.encode()).hexdigest() == FACTOR_TERMS_SHA256 and
            basic_optimizations == [(cse_opts.sub_pre, cse_opts.sub_post),
                                    (exprtools.factor_terms, None)])


def optimizations():
    """The ``optimizations`` argument for ``sympy.cse``: the basic ones with a fresh memo for
    ``factor_terms`` (one per cse call), or ``"basic"`` when :func:`memoisable` is false."""
    if not memoisable():
        return "basic"
    from sympy.simplify import cse_opts

    memo: dict = {}
    return [(cse_opts.sub_pre, cse_opts.sub_post),
            (functools.partial(_factor_terms, memo=memo), None)]


def _factor_terms(expr, radical=False, clear=False, fraction=False, sign=True, memo=None):
    """sympy 1.14's ``sympy.core.exprtools.factor_terms`` (BSD licence, SymPy Development Team),
    with its recursion memoised in ``memo`` (a dict keyed on the subexpression; the flags are
    fixed for one memo).  Only the cache is new."""
    from sympy.concrete.summations import Sum
    from sympy.core.add import Add
    from sympy.core.basic import Basic
    from sympy.core.exprtools import _factor_sum_int, gcd_terms
    from sympy.core.mul import Mul, _keep_coeff
    from sympy.core.symbol import Dummy
    from sympy.core.sympify import sympify
    from sympy.integrals.integrals import Integral
    from sympy.utilities.iterables import iterable

    memo = {} if memo is None else memo

    def do(expr):
        try:
            return memo[expr]
        except (KeyError, TypeError):  # not seen, or unhashable (a list)
            pass
        rv = _do(expr)
        try:
            memo[expr] = rv
        except TypeError:
            pass
        return rv

    def _do(expr):
        is_iterable = iterable(expr)

        if not isinstance(expr, Basic) or expr.is_Atom:
            if is_iterable:
                return type(expr)([do(i) for i in expr])
            return expr

        if expr.is_Pow or expr.is_Function or \
                is_iterable or not hasattr(expr, 'args_cnc'):
            args = expr.args
            newargs = tuple([do(i) for i in args])
            if newargs == args:
                return expr
            return expr.func(*newargs)

        if isinstance(expr, (Sum, Integral)):
            return _factor_sum_int(expr, radical=radical, clear=clear, fraction=fraction,
                                   sign=sign)

        cont, p = expr.as_content_primitive(radical=radical, clear=clear)
        if p.is_Add:
            list_args = [do(a) for a in Add.make_args(p)]
            # get a common negative (if there) which gcd_terms does not remove
            if not any(a.as_coeff_Mul()[0].extract_multiplicatively(-1) is None
                       for a in list_args):
                cont = -cont
                list_args = [-a for a in list_args]
            # watch out for exp(-(x+2)) which gcd_terms will change to exp(-x-2)
            special = {}
            for i, a in enumerate(list_args):
                b, e = a.as_base_exp()
                if e.is_Mul and e != Mul(*e.args):
                    list_args[i] = Dummy()
                    special[list_args[i]] = a
            # rebuild p not worrying about the order which gcd_terms will fix
            p = Add._from_args(list_args)
            p = gcd_terms(p, isprimitive=True, clear=clear,
                          fraction=fraction).xreplace(special)
        elif p.args:
            p = p.func(*[do(a) for a in p.args])
        return _keep_coeff(cont, p, clear=clear, sign=sign)

    return do(sympify(expr))
