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

from dafgen.codegen.symbols import gamma, xi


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


class GaussianReference:
    """Φ for the truncated Gaussian dip r̃ = (e^{−(ξ−½)²/(2σ²)} − e^{−1/(8σ²)})/(1 − e^{−1/(8σ²)}).

    Exact form, which dafgen never uses: completing the square,
    γ∫₀¹ e^{γ(1−ξ)} e^{−(ξ−½)²/s} dξ = γ √(πs)/2 · e^{γ/2 + sγ²/4} [erf(u₁) − erf(u₀)],
    s = 2σ², u₀ = (−½ + sγ/2)/√s, u₁ = (½ + sγ/2)/√s. The erf difference is taken as an
    erfc difference on the side where erfc is small (no catastrophic cancellation; mpmath
    has no exponent range limit), and the precision is doubled until two evaluations 25
    digits apart agree to 30 digits. ``sigma`` is a decimal string (exact in mpmath).
    """

    def __init__(self, sigma):
        self.sigma = sigma

    def _value(self, z, dps):
        with mpmath.workdps(dps):
            sig = mpmath.mpf(self.sigma)
            s = 2 * sig**2
            g0 = mpmath.exp(-1 / (8 * sig**2))
            g = mpmath.mpc(z)
            if g == 0:
                return mpmath.mpc(0)
            rs = mpmath.sqrt(s)
            u0, u1 = (-mpmath.mpf(1) / 2 + s * g / 2) / rs, (mpmath.mpf(1) / 2 + s * g / 2) / rs
            if u0.real >= 0:
                d = mpmath.erfc(u0) - mpmath.erfc(u1)
            elif u1.real <= 0:
                d = mpmath.erfc(-u1) - mpmath.erfc(-u0)
            else:
                d = mpmath.erf(u1) - mpmath.erf(u0)
            i1 = mpmath.sqrt(mpmath.pi * s) / 2 * mpmath.exp(g / 2 + s * g * g / 4) * d
            return (g * i1 - g0 * mpmath.expm1(g)) / (1 - g0)

    def phi_and_kappa(self, z):
        z = complex(z)
        if z == 0:
            return 0j, 1.0
        dps = 40 + int(2 * abs(math.log10(abs(z))))
        while True:
            v1, v2 = self._value(z, dps), self._value(z, dps + 25)
            if abs(v1 - v2) <= mpmath.mpf(10) ** -30 * abs(v2):
                break
            dps *= 2
        with mpmath.workdps(dps + 60):
            h = mpmath.mpf(10) ** -20 * abs(z)
            g = mpmath.mpc(z)
            dv = (self._value(g + h, dps + 60) - self._value(g - h, dps + 60)) / (2 * h)
        return complex(v2), float(abs(g * dv / v2))


class PartialReference:
    """Φ(γ, s) = γ∫₀^s e^{γ(s−ξ)} r̃(ξ) dξ by mpmath, independent of the generator's route.

    * |γ| < 200 or |Re γ| > |Im γ|: Gauss–Legendre quadrature (tanh-sinh where the shape has
      algebraic ends, ``smooth=False``) on the real segment, split at the breakpoints and
      into sub-intervals of phase ≤ 3 (in the left half-plane only the last
      150/|Re γ| below s, beyond which the integrand is below e^{−150} of its peak);
    * otherwise (large |γ| near the imaginary axis, where the integrand oscillates): each
      segment [a, b] is deformed onto two steepest-descent rays, ξ = x + τ/γ (τ ≥ 0),
      γ∫_a^b e^{γ(s−ξ)} f dξ = e^{γ(s−a)} A(a) − e^{γ(s−b)} A(b), A(x) = ∫₀^T e^{−τ} f(x + τ/γ) dτ,
      valid for the library's pieces (entire, or √ with cuts off the swept region); T is
      where e^{−T} is below the working precision. Φ(conj γ) = conj Φ(γ) puts γ in the upper
      half-plane.

    The precision starts at 30 digits + 2 per decade of |γ| and of 1/s and is doubled until
    two evaluations 15 digits apart agree to 25 digits. κ_γ = |γ ∂Φ/∂γ / Φ| from a one-sided
    difference at the final precision (step 1e-12 relative), κ_s = |s ∂Φ/∂s / Φ| from the
    exact identity ∂Φ/∂s = γ(Φ + r̃(s)) (r̃(0) = 0).
    """

    RAY_MIN = 200.0

    def __init__(self, pieces, smooth=True):
        self.pieces = [(sympy.lambdify(xi, p.expr, "mpmath"), p.lo, p.hi) for p in pieces]
        self.smooth = smooth

    def _segment_direct(self, f, g, s, a, b):
        if g.real < 0:
            a = max(a, s - 150 / abs(g.real))
        if b <= a:
            return mpmath.mpc(0)
        n = max(1, int(abs(g) * float(b - a) / 3))
        pts = mpmath.linspace(a, b, n + 1)
        integrand = lambda t: mpmath.exp(g * (s - t)) * f(t)  # noqa: E731
        if not self.smooth:    # algebraic ends: tanh-sinh copes with the end singularity
            return g * mpmath.quad(integrand, pts)
        return g * mpmath.quad(integrand, pts, method="gauss-legendre")

    def _segment_rays(self, f, g, s, a, b):
        T = 2.4 * mpmath.mp.dps + 20
        u = 1 / g

        def ray(x):
            return mpmath.quad(lambda t: mpmath.exp(-t) * f(x + t * u), [0, 1, 10, T])

        return mpmath.exp(g * (s - a)) * ray(a) - mpmath.exp(g * (s - b)) * ray(b)

    def _use_rays(self, g):
        return abs(g) >= self.RAY_MIN and abs(g.imag) >= abs(g.real)

    def _value(self, g, s, dps):
        with mpmath.workdps(dps):
            g = mpmath.mpc(g)
            s = mpmath.mpf(s)
            rays = self._use_rays(g)
            total = mpmath.mpc(0)
            for f, lo, hi in self.pieces:
                a, b = mpmath.mpf(sympy.N(lo, dps)), mpmath.mpf(sympy.N(hi, dps))
                b = min(b, s)
                if b <= a:
                    continue
                seg = self._segment_rays if rays else self._segment_direct
                total += seg(f, g, s, a, b)
            return total

    def shape(self, s, dps=40):
        with mpmath.workdps(dps):
            for f, lo, hi in self.pieces:
                if float(sympy.N(lo)) <= s <= float(sympy.N(hi)):
                    return mpmath.re(f(mpmath.mpf(s)))
        raise ValueError(s)

    def __call__(self, z, s):
        """(Φ(z, s), κ_γ, κ_s) at the exact double values z (complex) and s (real)."""
        z, s = complex(z), float(s)
        if z == 0 or s == 0:
            return 0j, 1.0, 1.0
        flip = z.imag < 0
        zz = z.conjugate() if flip else z
        dps = 30 + int(2 * max(0.0, math.log10(abs(z)))) + int(2 * max(0.0, -math.log10(s)))
        while True:
            v1, v2 = self._value(zz, s, dps), self._value(zz, s, dps + 15)
            if abs(v1 - v2) <= mpmath.mpf(10) ** -25 * abs(v2):
                break
            dps *= 2
            if dps > 1000:
                raise RuntimeError(f"reference did not converge at gamma={z}, s={s}")
        with mpmath.workdps(dps + 15):
            g = mpmath.mpc(zz)
            h = mpmath.mpf(10) ** -12
            vh = self._value(g * (1 + h), s, dps + 15)
            kg = abs((vh - v2) / h / v2)
            ks = abs(s * g * (v2 + self.shape(s, dps + 15)) / v2)
        v = complex(v2)
        return (v.conjugate() if flip else v), float(kg), float(ks)


def far_reference(base):
    """A :class:`PartialReference` subclass (``base``: it or a subclass) for any |γ| on both
    half-planes, returning mpmath values (no float64 overflow): on the right half-plane
    the direct quadrature keeps only ξ ≤ 200/Re γ (the shapes tested start at ξ = 0; the
    rest of the integrand is below e^{−200} of its value there), as the left half-plane
    keeps only the last 150/|Re γ| below s."""

    class FarReference(base):
        """Also the rays wherever Re γ > 0 and |γ| >= RAY_MIN (Im γ >= 0 after the flip: the
        rays go down and right, and the √ pieces of the shapes tested keep their cuts off
        the open lower half-plane); a real γ > 0 there is evaluated at γ(1 + 1e-45 i)
        (a change far below the 25 digits asked for) and its real part is taken."""

        def _use_rays(self, g):
            return abs(g) >= self.RAY_MIN and (abs(g.imag) >= abs(g.real) or g.real > 0)

        def _value(self, g, s, dps):
            with mpmath.workdps(dps):
                g = mpmath.mpc(g)
                if g.real > 0 and g.imag == 0 and abs(g) >= self.RAY_MIN:
                    v = super()._value(mpmath.mpc(g.real, g.real * mpmath.mpf(10) ** -45), s,
                                       dps)
                    return mpmath.mpc(v.real, 0)
            return super()._value(g, s, dps)

        def _segment_direct(self, f, g, s, a, b):
            if g.real > 0:
                b = min(b, 200 / g.real)
                if b <= a:
                    return mpmath.mpc(0)
            return super()._segment_direct(f, g, s, a, b)

        def exact(self, z, s):
            """(Φ(z, s) as an mpmath mpc at 25+ digits, κ_γ, κ_s) at the exact doubles z, s."""
            z, s = complex(z), float(s)
            if z == 0 or s == 0:
                return mpmath.mpc(0), 1.0, 1.0
            flip = z.imag < 0
            zz = z.conjugate() if flip else z
            dps = (30 + int(2 * max(0.0, math.log10(abs(z))))
                   + int(2 * max(0.0, -math.log10(s))))
            while True:
                v1, v2 = self._value(zz, s, dps), self._value(zz, s, dps + 15)
                if abs(v1 - v2) <= mpmath.mpf(10) ** -25 * abs(v2):
                    break
                dps *= 2
                if dps > 1000:
                    raise RuntimeError(f"reference did not converge at gamma={z}, s={s}")
            with mpmath.workdps(dps + 15):
                g = mpmath.mpc(zz)
                h = mpmath.mpf(10) ** -12
                vh = self._value(g * (1 + h), s, dps + 15)
                kg = abs((vh - v2) / h / v2)
                ks = abs(s * g * (v2 + self.shape(s, dps + 15)) / v2)
            return (mpmath.conj(v2) if flip else v2), float(kg), float(ks)

    return FarReference
