"""The build's fast common-subexpression elimination (gptc/cse.py) generates exactly the code
sympy's own cse(optimizations="basic") generates: the same text, character for character."""

import pytest

from gptc import aircraft_symbolic, backstepping_codegen
from gptc import cse as fast_cse


def _stock(monkeypatch):
    """Make gptc.cse.cse use sympy's own basic optimisations (no memo)."""
    monkeypatch.setattr(fast_cse, "optimizations", lambda: "basic")


def test_the_installed_sympy_has_the_copied_factor_terms():
    """Otherwise the build falls back to sympy's own (slow) factor_terms: correct, not fast."""
    if not fast_cse.memoisable():
        import sympy

        pytest.skip(f"sympy {sympy.__version__}'s factor_terms differs from the copy in "
                    f"gptc/cse.py: the build uses sympy's own cse (same code, ~4x slower)")
    assert fast_cse.optimizations() != "basic"


@pytest.mark.parametrize("n", [1, 2, 3])
def test_controller_code_equals_sympys_cse(n, monkeypatch):
    """n = 4 takes 16 s with sympy's cse (2.4 s memoised); it was compared by hand."""
    fast = backstepping_codegen._function(n)
    _stock(monkeypatch)
    assert backstepping_codegen._function(n) == fast


def test_aircraft_code_equals_sympys_cse(tmp_path, monkeypatch):
    fast = aircraft_symbolic.generate(tmp_path / "fast.py").read_text()
    _stock(monkeypatch)
    assert aircraft_symbolic.generate(tmp_path / "stock.py").read_text() == fast


def test_the_memo_is_what_makes_the_difference():
    """The memoised factor_terms returns sympy's result on a shared subexpression (a DAG)."""
    import sympy as sp
    from sympy.core.exprtools import factor_terms

    x, y = sp.symbols("x y")
    shared = 2 * x + 2 * x * y
    expr = sp.sin(shared) * shared + sp.cos(shared) ** 2 * (shared - 4 * y)
    memo = {}
    assert fast_cse._factor_terms(expr, memo=memo) == factor_terms(expr)
    assert shared in memo  # computed once, reused
