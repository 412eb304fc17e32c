"""The generator's gate on ``phi_partial``, with the work that repeated cut out.

:func:`partial_gate` is :func:`dafgen.codegen.partial.self_check` (the same stress pairs, the
same raised-precision reference to 25 digits, the same error measure; a test keeps the two
equal) with :class:`FastReference` in place of :class:`dafgen.codegen.partial.Reference`:

* the 40-node Gauss–Legendre rule is computed once per precision and process, by Newton's
  method on the Legendre recurrence (:func:`gauss_legendre`), instead of mpmath's
  eigenvalue route once per precision and shape (a quarter of the gate's time);
* the slope integral (for κ) is taken in the second of the two evaluations that fix the
  precision, instead of in a third evaluation at the lower precision (a third of the
  rest). κ then comes from the higher of the two precisions.

Profiled on ``poly4`` (cProfile): the gate was 45 of the 55 s of a derivation, 10.6 s of
it in ``mpmath.gauss_quadrature``.
"""

import functools
import math

import mpmath
import numpy as np

from dafgen.codegen import partial

__all__ = ["gauss_legendre", "FastReference", "partial_gate"]


@functools.lru_cache(maxsize=None)
def gauss_legendre(n, dps):
    """Nodes and weights of the ``n``-point Gauss–Legendre rule on [-1, 1] at ``dps`` digits.

    Newton's method on the three-term recurrence of P_n, from Tricomi's starting values,
    at ``dps + 20`` digits; the results are rounded to ``dps`` digits.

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
    half_nodes, half_weights = [], []
    with mpmath.workdps(dps + 20):
        tol = mpmath.mpf(10) ** -(dps + 12)
        for i in range(1, n // 2 + 1):
            x = mpmath.cos(mpmath.pi * (4 * i - 1) / (4 * n + 2))
            for _ in range(200):
                p0, p1 = mpmath.mpf(1), x
                for k in range(2, n + 1):
                    p0, p1 = p1, ((2 * k - 1) * x * p1 - (k - 1) * p0) / k
                dp = n * (x * p1 - p0) / (x * x - 1)
                dx = p1 / dp
                x -= dx
                if abs(dx) < tol:
                    break
            else:
                raise ArithmeticError(f"Gauss-Legendre node {i} of {n} did not converge")
            p0, p1 = mpmath.mpf(1), x
            for k in range(2, n + 1):
                p0, p1 = p1, ((2 * k - 1) * x * p1 - (k - 1) * p0) / k
            dp = n * (x * p1 - p0) / (x * x - 1)
            half_nodes.append(x)
            half_weights.append(2 / ((1 - x * x) * dp * dp))
    with mpmath.workdps(dps):
        nodes = [-(+x) for x in half_nodes] + ([mpmath.mpf(0)] if n % 2 else [])
        nodes += [+x for x in reversed(half_nodes)]
        mid = []
        if n % 2:
            with mpmath.workdps(dps + 20):
                p0, p1 = mpmath.mpf(1), mpmath.mpf(0)
                for k in range(2, n + 1):
                    p0, p1 = p1, (-(k - 1) * p0) / k
                mid = [+(2 / (n * p0) ** 2)]
        weights = [+w for w in half_weights] + mid + [+w for w in reversed(half_weights)]
    return nodes, weights


class FastReference(partial.Reference):
    """:class:`dafgen.codegen.partial.Reference` with a cached rule and no third pass.

    Parameters
    ----------
    pieces, singular, width
        As for :class:`dafgen.codegen.partial.Reference`.
    """

    def _rule(self, dps):
        return gauss_legendre(40, dps)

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
    pairs = pairs or partial.check_points(data.breakpoints)
    ref = reference(pieces if pieces is not None else data.pieces_source,
                    (data.head is not None, not data.tail.analytic), width=width)
    g = np.array([p[0] for p in pairs], dtype=complex)
    s = np.array([p[1] for p in pairs])
    got = module.phi_partial(g, s)
    # the small-call path (one pair per call) as well as the array path
    one = [module.phi_partial(complex(z), float(x)) for z, x in zip(g, s)]
    if np.any(module.phi_partial(g, 1.0) != module.phi(g)):
        return math.inf
    worst = 0.0
    for z, x, v, w in zip(g, s, got, one):
        r, kappa = ref(z, x)
        for val in (v, w):
            if r == 0:
                err = 0.0 if val == 0 else math.inf
            else:
                err = abs(val - r) / abs(r) / (kappa * partial.EPS)
            worst = max(worst, err if err == err else math.inf)
    return worst
