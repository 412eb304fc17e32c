"""The closed form of Φ in the variable u = 1/γ, for |γ| outside every series disk.

With d = deg Q, multiplying numerator and denominator by u^d gives

    Φ(γ) = Σ_c e^{cγ} M_c(u) / Q̃(u),   M_c(u) = u^d N_c(1/u),   Q̃(u) = u^d Q(1/u),

polynomials of degree ≤ d with Q̃(0) = 1. For |γ| ≥ 1, |u| ≤ 1: Horner in u cannot
overflow anywhere on the imaginary axis, and the leading behaviour (Watson's lemma) is
carried by the low-order coefficients. This module turns a
:class:`~dafgen.derive.ClosedForm` into those float coefficients, evaluates them in
numpy (for the generator's own checks), and estimates their rounding error.
"""

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy

MAX_POWER_DENOMINATOR = 8


@dataclass
class UForm:
    exponents: list          # c values as floats, in the order of ``numerators``
    exact_exponents: list    # the same as exact sympy numbers
    numerators: list         # per c: ascending float coefficients of M_c(u)
    denominator: list        # ascending float coefficients of Q̃(u)
    step: Fraction | None    # common step 1/D of the exponents when D ≤ 8 (powers of e^{γ/D})

    def evaluate(self, g):
        g = np.asarray(g, dtype=complex)
        u = 1 / g
        num = sum(np.exp(c * g) * np.polyval(m[::-1], u)
                  for c, m in zip(self.exponents, self.numerators))
        return num / np.polyval(np.asarray(self.denominator)[::-1], u)

    def error(self, z, phi, dphi):
        """Rounding-error estimate relative to |Φ|, over max(1, κ), at points z."""
        u = 1 / z
        au = np.abs(u)
        den = np.abs(np.polyval(np.asarray(self.denominator)[::-1], u))
        mass = sum(np.abs(np.exp(c * z)) * np.polyval(np.abs(m)[::-1], au)
                   for c, m in zip(self.exponents, self.numerators))
        est = 2 * mass / (np.abs(phi) * den) + 2 * np.polyval(
            np.abs(self.denominator)[::-1], au) / den + 2
        kappa = np.abs(z * dphi / phi)
        return est / np.maximum(1, kappa)


def _float(c):
    value = complex(sympy.N(c, 40))
    assert value.imag == 0
    return value.real


def u_form(cf):
    q = cf.denominator.all_coeffs()          # descending in gamma, monic
    d = len(q) - 1
    den = [_float(a) for a in q]             # descending in gamma == ascending in u
    exps, exact, nums = [], [], []
    for c, poly in cf.numerators.items():
        n = poly.all_coeffs()
        if len(n) - 1 > d:
            raise ValueError("numerator degree exceeds denominator degree: Φ would grow")
        m = [0.0] * (d + 1)
        for j, a in enumerate(reversed(n)):   # a is the coefficient of gamma**j
            m[d - j] = _float(a)
        exps.append(_float(c))
        exact.append(c)
        nums.append(m)
    step = None
    if all(e.is_Rational for e in exact):
        den_lcm = 1
        for e in exact:
            den_lcm = int(sympy.ilcm(den_lcm, sympy.Rational(e).q))
        if den_lcm <= MAX_POWER_DENOMINATOR:
            step = Fraction(1, den_lcm)
    return UForm(exponents=exps, exact_exponents=exact, numerators=nums, denominator=den,
                 step=step)
