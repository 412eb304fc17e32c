"""Independent high-precision references for Φ(γ), used by the accuracy tests.

Two routes, both in mpmath at a precision raised to absorb the cancellation:

* ``phi_closed``: the sympy closed form evaluated at 60+ digits, plus as many digits as
  the formula loses near 0, near a removable point and for large |γ|;
* ``phi_quad``: direct tanh-sinh quadrature of Eq. (13), split at the breakpoints
  (moderate |γ| only); it checks the closed form itself.

Nothing here uses the generated code.
"""

import math

import mpmath
import sympy

from dafgen.symbols import gamma, xi


def _digits(z, poles, order):
    a = abs(z)
    extra = 0
    if 0 < a < 1:
        extra += order * (-math.log10(a))
    if a > 1:
        extra += math.log10(a)
    for p in poles:
        d = abs(z - p)
        if 0 < d < 1:
            extra += -math.log10(d) * 2
    return int(60 + extra)


class Reference:
    def __init__(self, closed_expr, poles, pieces):
        self.expr = closed_expr
        self.dexpr = sympy.diff(closed_expr, gamma)
        self.f = sympy.lambdify(gamma, closed_expr, "mpmath")
        self.df = sympy.lambdify(gamma, self.dexpr, "mpmath")
        self.poles = [complex(p) for p in poles]
        self.order = int(sympy.degree(sympy.fraction(sympy.together(closed_expr))[1], gamma))
        self.pieces = [(sympy.lambdify(xi, p.expr, "mpmath"), p.lo, p.hi) for p in pieces]

    def phi_and_kappa(self, z):
        """(Φ(z), κ(z)) for a Python complex z (taken as the exact double value)."""
        z = complex(z)
        with mpmath.workdps(_digits(z, self.poles, self.order)):
            g = mpmath.mpc(z.real, z.imag)
            if g == 0:
                return 0j, 1.0
            v = self.f(g)
            dv = self.df(g)
            return complex(v), float(abs(g * dv / v)) if v != 0 else math.inf

    def phi_quad(self, z, dps=40):
        with mpmath.workdps(dps):
            g = mpmath.mpc(complex(z).real, complex(z).imag)
            total = 0
            for f, lo, hi in self.pieces:
                a, b = mpmath.mpf(sympy.N(lo, dps)), mpmath.mpf(sympy.N(hi, dps))
                n = max(1, int(abs(g) * float(b - a) / 3))
                pts = mpmath.linspace(a, b, n + 1)
                total += mpmath.quad(lambda t, f=f: mpmath.exp(g * (1 - t)) * f(t), pts)
            return complex(g * total)
