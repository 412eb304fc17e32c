"""Closed form of the pothole DAF, Eq. (13): Φ(γ) = γ ∫₀¹ e^{γ(1−ξ)} r̃(ξ) dξ.

Every piece of the shape is rewritten in exponentials and expanded into terms
c·ξⁿ·e^{βξ}. sympy integrates each term in closed form (about a millisecond each; the
plain ``integrate`` of the whole Eq. (13) can take minutes, and returns an unevaluated
Integral for sqrt or Gaussian shapes). The terms are then regrouped by breakpoint x into

    Φ(γ) = Σ_c e^{cγ} N_c(γ) / Q(γ),     c = 1 − x,

with N_c and Q polynomials in γ with real coefficients and Q monic. Because Φ is entire,
every root of Q is a removable singularity; the generator finds them here, as roots of Q.
A shape that is not an exponential polynomial raises :class:`NotElementary`.
"""

from dataclasses import dataclass

import sympy

from dafgen.codegen.symbols import gamma, xi


class NotElementary(Exception):
    """The shape has no closed form of the exponential-polynomial kind."""


@dataclass
class ClosedForm:
    numerators: dict          # c (exact, in [0, 1]) -> sympy.Poly in gamma, real coefficients
    denominator: sympy.Poly   # monic Poly in gamma, real coefficients
    removable: list           # exact roots of the denominator

    @property
    def expr(self):
        """Φ(γ) as one sympy expression."""
        q = self.denominator.as_expr()
        return sum((sympy.exp(c * gamma) * n.as_expr() for c, n in self.numerators.items()),
                   sympy.Integer(0)) / q


def _terms(expr):
    """Split an exponential polynomial into (coefficient, n, beta) with term c·ξⁿ·e^{βξ}."""
    expanded = sympy.expand(sympy.powsimp(sympy.expand(expr.rewrite(sympy.exp))))
    out = []
    for term in sympy.Add.make_args(expanded):
        coeff, dep = term.as_independent(xi, as_Add=False)
        n, beta = 0, sympy.Integer(0)
        for factor in sympy.Mul.make_args(dep):
            if factor == 1:
                continue
            if factor == xi:
                n += 1
            elif factor.is_Pow and factor.base == xi and factor.exp.is_Integer \
                    and factor.exp >= 0:
                n += int(factor.exp)
            elif isinstance(factor, sympy.exp):
                arg = sympy.expand(factor.args[0])
                if not arg.is_polynomial(xi) or sympy.degree(arg, xi) > 1:
                    raise NotElementary(f"factor {factor} is not exp(linear in xi)")
                slope = arg.coeff(xi, 1)
                beta += slope
                coeff *= sympy.exp(sympy.expand(arg - slope * xi))
            else:
                raise NotElementary(f"factor {factor} is not a power of xi or an exponential")
        out.append((coeff, n, sympy.expand(beta)))
    return out


def _antiderivative_at(n, beta, x):
    """e^{-γx}·∫ ξⁿ e^{(β−γ)ξ} dξ evaluated at ξ = x, without the e^{(β−γ)x} factor."""
    s = beta - gamma
    return sum(
        (-1) ** k * sympy.factorial(n) / sympy.factorial(n - k) * x ** (n - k) / s ** (k + 1)
        for k in range(n + 1)
    )


def _real_poly(expr):
    poly = sympy.Poly(sympy.expand(expr), gamma)
    coeffs = []
    for c in poly.all_coeffs():
        c = sympy.expand_complex(sympy.simplify(c))
        if c.has(sympy.Float):
            # floats from the shape file become exact numbers; an exact coefficient is never
            # passed to nsimplify, which may replace a many-digit rational by a nearby
            # "simpler" number (a degree-7 polynomial's 35-digit coefficient became a
            # product of fractional powers of primes and π, off by 1e-27)
            c = sympy.nsimplify(c, [sympy.pi])
        if sympy.simplify(sympy.im(c)) != 0:
            raise NotElementary(f"closed form has a non-real coefficient {c}")
        coeffs.append(sympy.simplify(sympy.re(c)))
    return sympy.Poly(coeffs, gamma)


def closed_form(pieces):
    """The :class:`ClosedForm` of Φ for a list of :class:`~dafgen.codegen.pieces.Piece`."""
    groups = {}
    for piece in pieces:
        for coeff, n, beta in _terms(piece.expr):
            for x, sign in ((piece.hi, 1), (piece.lo, -1)):
                value = sign * coeff * sympy.exp(beta * x) * _antiderivative_at(n, beta, x)
                c = sympy.nsimplify(1 - x)
                groups[c] = groups.get(c, 0) + value
    fractions = {}
    for c, total in groups.items():
        num, den = sympy.fraction(sympy.cancel(sympy.together(gamma * total), gamma))
        fractions[c] = (num, den)
    common = sympy.Integer(1)
    for _, den in fractions.values():
        common = sympy.lcm(common, den, gamma)
    numerators = {}
    for c, (num, den) in fractions.items():
        numerators[c] = sympy.expand(num * sympy.cancel(common / den, gamma))
    # Remove factors common to every numerator and the denominator.
    g = common
    for num in numerators.values():
        g = sympy.gcd(g, num, gamma)
    common = sympy.cancel(common / g, gamma)
    numerators = {c: sympy.cancel(num / g, gamma) for c, num in numerators.items()}
    den = _real_poly(common)
    lead = den.LC()
    den = sympy.Poly([sympy.simplify(a / lead) for a in den.all_coeffs()], gamma)
    nums = {}
    for c in sorted(numerators, key=lambda v: -float(v)):
        poly = _real_poly(numerators[c] / lead)
        if not poly.is_zero:
            nums[c] = poly
    removable = sorted(set(sympy.roots(den, gamma, multiple=True)),
                       key=lambda z: (abs(complex(z)), complex(z).imag))
    return ClosedForm(numerators=nums, denominator=den, removable=removable)
