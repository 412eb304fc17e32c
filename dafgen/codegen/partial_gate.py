"""The generator's gate on ``phi_partial``, with the work that repeated cut out.

:func:`partial_gate` is :func:`dafgen.codegen.partial.self_check` (the same stress pairs, the
same raised-precision reference to 25 digits, the same error measure; a test keeps the two
equal) with :class:`FastReference` in place of :class:`dafgen.codegen.partial.Reference`:

* the 40-node Gauss–Legendre rule is computed once per precision and process, by Newton's
  method on the Legendre recurrence (:func:`gauss_legendre`), instead of mpmath's
  eigenvalue route once per precision and shape (a quarter of the gate's time);
* the slope integral (for κ) is taken in the second of the two evaluations that fix the
  precision, instead of in a third evaluation at the lower precision (a third of the
  rest). κ then comes from the higher of the two precisions;
* e^{γ(s−t)} is factored per sub-interval (one exponential per sub-interval and one per
  node and piece, instead of one per node and sub-interval); the sums are the same
  Gauss–Legendre sums, in another order (differences at the working precision's last
  digit, far below the 25 digits the reference keeps);
* the factor of each piece that is free of ξ (a normalization such as 3√3/2) is evaluated
  once per precision instead of at every node.

Profiled on ``poly4`` (cProfile): the gate was 45 of the 55 s of a derivation, 10.6 s of
it in ``mpmath.gauss_quadrature``.
"""

import functools
import math

import mpmath
import numpy as np
import sympy

from dafgen.codegen import partial
from dafgen.codegen.symbols import xi

__all__ = ["gauss_legendre", "FastReference", "partial_gate"]


def _legendre(n, x):
    """(P_n(x), P_n'(x)) by the three-term recurrence, at the working precision."""
    p0, p1 = mpmath.mpf(1), x
    for k in range(2, n + 1):
        p0, p1 = p1, ((2 * k - 1) * x * p1 - (k - 1) * p0) / k
    return p1, n * (x * p1 - p0) / (x * x - 1)


@functools.lru_cache(maxsize=None)
def _rule_at(n, digits):
    """The positive half of the n-point rule at ``digits`` digits (Newton from numpy's
    double nodes; quadratic convergence: 15, 30, 60, ... digits)."""
    start = np.polynomial.legendre.leggauss(n)[0]
    half_nodes, half_weights = [], []
    with mpmath.workdps(digits + 20):
        tol = mpmath.mpf(10) ** -(digits + 12)
        for x0 in start[start > 0]:
            x = mpmath.mpf(float(x0))
            for _ in range(60):
                p, dp = _legendre(n, x)
                dx = p / dp
                x -= dx
                if abs(dx) < tol:
                    break
            else:
                raise ArithmeticError(f"Gauss-Legendre node {x0} of {n} did not converge")
            p, dp = _legendre(n, x)
            half_nodes.append(x)
            half_weights.append(2 / ((1 - x * x) * dp * dp))
        middle = None
        if n % 2:
            _, dp = _legendre(n, mpmath.mpf(0))
            middle = 2 / dp ** 2
    return half_nodes, half_weights, middle


@functools.lru_cache(maxsize=None)
def gauss_legendre(n, dps):
    """Nodes and weights of the ``n``-point Gauss–Legendre rule on [-1, 1] at ``dps`` digits.

    Newton's method on the three-term recurrence of P_n, from numpy's double nodes, at
    ``D + 20`` digits for D the next multiple of 100 at or above ``dps`` (so one
    computation serves every precision up to D); the results are rounded to ``dps``.

    Parameters
    ----------
    n : int
        Number of nodes.
    dps : int
        Decimal digits.

    Returns
    -------
    (list of mpmath.mpf, list of mpmath.mpf)
        Nodes (ascending) and weights.
    """
    half_nodes, half_weights, middle = _rule_at(n, 100 * max(1, math.ceil(dps / 100)))
    with mpmath.workdps(dps):
        nodes = [-(+x) for x in reversed(half_nodes)] + ([mpmath.mpf(0)] if n % 2 else [])
        nodes += [+x for x in half_nodes]
        weights = [+w for w in reversed(half_weights)] + ([+middle] if n % 2 else [])
        weights += [+w for w in half_weights]
    return nodes, weights


class FastReference(partial.Reference):
    """:class:`dafgen.codegen.partial.Reference` with a cached rule and no third pass.

    Parameters
    ----------
    pieces, singular, width
        As for :class:`dafgen.codegen.partial.Reference`.
    """

    def __init__(self, pieces, singular=(False, False), width=None):
        super().__init__(pieces, singular=singular, width=width)
        # r = C * rest(xi) per piece (sympy.factor_terms), C free of xi (a normalization as
        # 3*sqrt(3)/2): C is evaluated once per precision, not once per node
        self._split = []
        for piece in pieces:
            const, rest = sympy.factor_terms(piece.expr).as_independent(xi, as_Add=False)
            self._split.append((sympy.lambdify(xi, rest, "mpmath"), const))
        self._consts = {}

    def _const(self, i, dps):
        key = (i, dps)
        if key not in self._consts:
            self._consts[key] = mpmath.mpf(sympy.N(self._split[i][1], dps + 10))
        return self._consts[key]

    def _rule(self, dps):
        return gauss_legendre(40, dps)

    def _integrals(self, g, s, dps, slope=False):
        """The parent's sums, with e^{γ(s−t)} factored per sub-interval (all of a piece's
        sub-intervals have the same width): e^{γ(s−m)} once per sub-interval times
        w_j h e^{−γ h x_j} once per piece, instead of one exponential per node. A shape
        with an algebraic end (tanh-sinh sub-intervals) takes the parent's route."""
        if any(self.singular):
            return super()._integrals(g, s, dps, slope=slope)
        nodes, weights = self._rule(dps)
        with mpmath.workdps(dps):
            g = mpmath.mpc(g)
            s = mpmath.mpf(s)
            i0 = i1 = mpmath.mpc(0)
            for i, (_, lo, hi) in enumerate(self.pieces):
                f = self._split[i][0]
                a, b = mpmath.mpf(sympy.N(lo, dps)), mpmath.mpf(sympy.N(hi, dps))
                b = min(b, s)
                if g.real < 0:
                    a = max(a, s - 150 / abs(g.real))
                if b <= a:
                    continue
                n = max(1, int(abs(g) * float(b - a) / 3))
                if self.width:
                    n = max(n, int(math.ceil(float(b - a) / self.width)))
                h = (b - a) / (2 * n)
                scale = h * self._const(i, dps)
                factors = [w * scale * mpmath.exp(-g * h * x) for x, w in zip(nodes, weights)]
                hx = [h * x for x in nodes]
                for k in range(n):
                    mid = a + (2 * k + 1) * h
                    s0 = s1 = mpmath.mpc(0)
                    for d, c in zip(hx, factors):
                        t = mid + d
                        v = c * f(t)
                        s0 += v
                        if slope:
                            s1 += (s - t) * v
                    e = mpmath.exp(g * (s - mid))
                    i0 += e * s0
                    if slope:
                        i1 += e * s1
            return g * i0, i0 + g * i1

    def __call__(self, g, s):
        """(Φ, max(1, κ_γ, κ_s)) at the exact double values g, s."""
        g, s = complex(g), float(s)
        if g == 0 or s == 0:
            return 0j, 1.0
        dps = 30 + int(2 * max(0.0, math.log10(abs(g))))
        while True:
            v1, _ = self._integrals(g, s, dps)
            v2, d2 = self._integrals(g, s, dps + 15, slope=True)
            if abs(v1 - v2) <= mpmath.mpf(10) ** -25 * abs(v2) or dps > 400:
                break
            dps *= 2
        with mpmath.workdps(dps):
            r_s = self._shape(s)
            gm = mpmath.mpc(g)
            k_g = abs(gm * d2 / v2)
            k_s = abs(s * gm * (v2 + r_s) / v2)
        return complex(v2), float(max(1, k_g, k_s))


def partial_gate(module, data, pairs=None, pieces=None, width=None, reference=FastReference):
    """Worst err / (max(1, κ_γ, κ_s) ε) of ``module.phi_partial`` over the stress pairs.

    Parameters
    ----------
    module : module
        The rendered module (``phi``, ``phi_partial``).
    data : dafgen.codegen.partial.PartialData
        What :func:`dafgen.codegen.partial.prepare` made for it.
    pairs : list of (complex, float), optional
        (γ, s) pairs; default :func:`dafgen.codegen.partial.check_points`.
    pieces : list, optional
        The pieces the reference integrates (default ``data.pieces_source``).
    width : float, optional
        The reference's widest sub-interval (a narrow Gaussian).
    reference : type
        The reference class (:class:`FastReference`; :class:`partial.Reference` for the
        equivalence test).

    Returns
    -------
    float
        The worst error in units of max(1, κ) ε; ``inf`` for a NaN, or if
        ``phi_partial(γ, 1) != phi(γ)``.
    """
    return partial.self_check(module, data, pairs=pairs, pieces=pieces, width=width,
                              reference=reference)
