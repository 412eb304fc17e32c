"""Code printing for generated modules.

:class:`DafPrinter` is a strict sympy ``NumPyPrinter``: it prints ``np.`` names, floats
that round-trip exactly (``repr``), and refuses anything it cannot print faithfully; an
unevaluated ``Integral`` in particular is an error, never a call to a quadrature routine.
:func:`horner` emits in-place Horner statements for a polynomial with numeric
coefficients, which is what the hot paths of ``phi`` are made of.
"""

import textwrap

import sympy
from sympy.printing.numpy import NumPyPrinter


class UnprintableError(ValueError):
    """The expression cannot be printed as faithful numpy code."""


class DafPrinter(NumPyPrinter):
    """Strict NumPy printer with ``np.`` prefixes and round-trip floats."""

    def __init__(self, settings=None):
        settings = dict(settings or {})
        settings["strict"] = True
        super().__init__(settings)
        self._module = "np"

    def _module_format(self, fqn, register=True):
        if fqn.startswith("numpy."):
            fqn = "np." + fqn[len("numpy."):]
        return super()._module_format(fqn, register)

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Integral(self, expr):
        raise UnprintableError(f"refusing to print an unevaluated Integral: {expr}")

    def _print_Piecewise(self, expr):
        raise UnprintableError("Piecewise is emitted piece by piece, never through np.select")


EXACT_INT = 2 ** 53


def _long_number(q):
    return abs(int(q.p)) >= EXACT_INT or abs(int(q.q)) >= EXACT_INT


def floated(expr):
    """``expr`` with every rational constant whose numerator or denominator is 2**53 or
    more replaced by its correctly rounded double.

    Printed as ``p/q`` such a constant is a line-breaking 30-digit literal, and numpy
    rounds p and q separately anyway (``p*x/q`` is two roundings, the float is one), so
    nothing exact is lost; smaller rationals (``27/4``) are printed as before."""
    from fractions import Fraction

    swap = {q: sympy.Float(float(Fraction(int(q.p), int(q.q))))
            for q in expr.atoms(sympy.Rational) if _long_number(q)}
    return expr.xreplace(swap) if swap else expr


def factored_radicands(expr, var):
    """``expr`` with the base of every P(var)^e (P a polynomial of degree ≥ 2, e not an
    integer) factored over the rationals. An expanded radicand cancels next to its roots
    (√(−4ξ² + 6ξ − 2) at ξ = 1 − 1e-9 loses 7 digits), the factored one does not
    (√(−2(ξ − 1)(2ξ − 1)): ξ − 1 is exact there)."""
    def wanted(p):
        return (p.is_Pow and p.base.has(var) and p.base.is_polynomial(var)
                and sympy.degree(p.base, var) >= 2 and p.exp.is_Rational
                and not p.exp.is_Integer)

    return expr.replace(wanted, lambda p: sympy.factor(p.base) ** p.exp)


def print_expr(expr, variable="x"):
    """Print ``expr`` (in ``xi``) as numpy code in ``variable``; long rational constants
    are printed as round-trip floats (:func:`floated`), radicands factored
    (:func:`factored_radicands`)."""
    from dafgen.codegen.symbols import xi

    v = sympy.Symbol(variable, real=True)
    expr = factored_radicands(floated(sympy.sympify(expr)).subs(xi, v), v)
    return DafPrinter().doprint(expr)


def wrapped(code, indent, lead, width=100):
    """``code`` as the right-hand side of ``lead`` at ``indent`` spaces, within ``width``.

    A long expression is put in parentheses and broken at spaces (sympy prints spaces
    only between operands), so the generated file stays within the linter's line length.
    """
    if indent + len(lead) + len(code) <= width:
        return code
    inner = " " * (indent + 4)
    lines = textwrap.wrap(code, width=width - len(inner), break_long_words=False,
                          break_on_hyphens=False)
    return "(\n" + "\n".join(inner + line for line in lines) + "\n" + " " * indent + ")"


def number(value):
    """A float or complex constant as a round-trip literal."""
    if isinstance(value, complex):
        if value.imag == 0:
            return repr(value.real)
        if value.real == 0:
            return repr(value.imag) + "j"
        return repr(value)
    return repr(float(value))


def horner(target, variable, coeffs):
    """Lines computing ``target = Σ coeffs[k]·variable**k`` in place (ascending coeffs)."""
    coeffs = list(coeffs)
    while len(coeffs) > 1 and coeffs[-1] == 0:
        coeffs.pop()
    if len(coeffs) == 1:
        return [f"{target} = {variable} * 0 + {number(coeffs[0])}"]
    lines = [f"{target} = {number(coeffs[-1])} * {variable}"]
    for k in range(len(coeffs) - 2, -1, -1):
        if coeffs[k] != 0:
            lines.append(f"{target} += {number(coeffs[k])}")
        if k:
            lines.append(f"{target} *= {variable}")
    return lines
