"""Φ in closed form with a special function: the circular arc, through a scaled Bessel I₁.

Applies to one piece r̃(ξ) = A·√(ξ(1−ξ)) on [0, 1] (A > 0 a constant, found exactly by
sympy: r̃²/(ξ(1−ξ)) is a constant); the library's circular arc (semicircle of the
normalised profile) is A = 2. With ξ = (1+u)/2 and ∫₋₁¹ e^{−zu}√(1−u²) du = π I₁(z)/z,

    Φ(γ) = γ∫₀¹ e^{γ(1−ξ)} A√(ξ(1−ξ)) dξ = (πA/2)·e^{γ/2} I₁(γ/2).

Printed as it stands this overflows on both sides of the imaginary axis (e^{γ/2}, and I₁
grows like e^{|Re γ|/2}), so it is written through the bounded g(w) = e^{−w} I₁(w) on
Re w ≥ 0 (|g| ≤ 1, g(w̄) = conj g(w)), using I₁(−z) = −I₁(z):

    Re γ ≤ 0:  Φ = −(πA/2)·g(−γ/2)            (no exponential at all)
    Re γ > 0:  Φ = (πA/2)·e^{γ}·g(γ/2)        (Re γ > 700 through logarithms)

scipy.special.ive (AMOS; ive(1, w)·e^{−i Im w} = g) is NOT used: it costs ~14 np.exp per
value, more than three times the whole budget of Φ, and is up to 8 ulps (3·max(1, κ)·ε) off
(measured against mpmath on 600 random points of Re w ≥ 0). g is evaluated by the
generated module itself:

* for |w| < W_CELLS: Taylor polynomials of degree DEGREE about the centres of a grid of
  square cells of side SIDE on [0, W_CELLS]² (Im w < 0 by conjugate symmetry); the
  coefficients come from mpmath at TABLE_DPS digits, e₀ = g(c) and e₁ = g′(c) from
  mpmath's Bessel functions and the rest by the exact recurrence of the Taylor
  coefficients of w²g″ + (2w² + w)g′ + (w − 1)g = 0 (Bessel's equation for e^{w}g);
* for |w| ≥ W_CELLS: Hankel's expansion (DLMF 10.40.5, upper sign for Im w ≥ 0),
  g(w) = [P(−1/w) − i e^{−2w} P(1/w)]/√(2πw), P(x) = Σₖ aₖ(1) xᵏ, with as many terms per
  band of |w| as the first omitted term needs to fall below 2^-57 (ASYMPTOTIC_BANDS); the
  e^{−2w} side only where it can reach 2^-60 of the rest (Re w < 21). Its optimal
  truncation error is about e^{−2|w|}, so the series cannot serve below |w| ≈ 20: that
  is where the cells end.

Both are checked against mpmath here (the cell corners, where the Taylor remainder is
largest, both sides of every seam, and random points to |w| = 1e6) before anything is
written, and the assembled Φ is self-checked against mpmath's besseli at adaptive
precision and against 30-digit quadrature of Eq. (13)
(:func:`~dafgen.codegen.special.series_and_check`).
"""

import functools
import math

import mpmath
import numpy as np
import sympy

from dafgen.codegen.erfcx import _row, _tuple
from dafgen.codegen.fallback import EPS, Fallback
from dafgen.codegen.printer import number
from dafgen.codegen.safe_expr import ShapeError
from dafgen.codegen.special import AdaptiveExact, series_and_check
from dafgen.codegen.symbols import xi

SIDE = 2.0            # Taylor cells [i, i+1] x [j, j+1] (times SIDE), 0 <= i, j < GRID
GRID = 10             # so the cells cover [0, W_CELLS]^2 with W_CELLS = SIDE * GRID
W_CELLS = SIDE * GRID
DEGREE = 26           # Taylor degree per cell (corner radius SIDE/sqrt(2)): 2.1 eps, checked
#                       below (24 misses 4 eps at a corner: 6.8)
TABLE_DPS = 50
BAND_EDGES = (20.0, 22.0, 25.0, 30.0, 40.0, 60.0, 100.0, 250.0, 1000.0, 1e4)
TERM_BOUND = 2.0 ** -57    # first omitted Hankel term at a band's inner edge, at most this
FAR_SIDE = 21.0            # e^{-2w} P(1/w) kept where Re w < FAR_SIDE (e^{-42} < 2^-60)
W_SERIES = 1.0            # |w| below which the series about 0 (|gamma| < 2 <= its radius) serves
TABLE_BAR = 4.0            # g evaluator: err <= TABLE_BAR * max(1, kappa_g) eps (below)


def arc_amplitude(valid):
    """A (a sympy number) when r̃ = A√(ξ(1−ξ)) on one piece [0, 1] with A > 0, else None."""
    if len(valid.pieces) != 1:
        return None
    p = valid.pieces[0]
    if p.lo != 0 or p.hi != 1 or not p.expr.has(sympy.Pow):
        return None
    q = sympy.simplify(p.expr**2 / (xi * (1 - xi)))
    if q.has(xi) or not q.is_number or not sympy.N(q) > 0:
        return None
    amp = sympy.sqrt(q)
    # the sign: r̃ is +A√(...) or -A√(...); decided at ξ = 1/2 (exactly non-zero there)
    half = sympy.N(p.expr.subs(xi, sympy.Rational(1, 2)), 40)
    if not half.is_real or half == 0:
        return None
    amp = amp if half > 0 else -amp
    # the expression must equal amp*sqrt(xi*(1 - xi)) on (0, 1), not only its square
    for k in (1, 3, 7, 11, 13):
        x = sympy.Rational(k, 14)
        d = sympy.N(p.expr.subs(xi, x) - amp * sympy.sqrt(x * (1 - x)), 40)
        if abs(d) > 1e-35:
            return None
    return amp


def applies(valid):
    return arc_amplitude(valid) is not None


def hankel_coefficient(k):
    """a_k(1) of DLMF 10.17.1, exactly (a sympy Rational)."""
    p = sympy.Integer(1)
    for j in range(1, k + 1):
        p *= 4 - (2 * j - 1) ** 2
    return p / (sympy.factorial(k) * 8**k)


def asymptotic_bands():
    """((|w| upper edge, number of terms K), ...): K the least with |a_K|/lo^K <= TERM_BOUND
    at the band's inner edge lo (the first omitted term), one more for margin."""
    bands = []
    for lo, hi in zip(BAND_EDGES, BAND_EDGES[1:] + (math.inf,)):
        k = 1
        while abs(float(hankel_coefficient(k))) / lo**k > TERM_BOUND:
            k += 1
            if k > 60:
                raise ShapeError(f"Hankel expansion does not reach 2^-57 at |w| = {lo}")
        bands.append((hi, k + 1))
    return tuple(bands)


def _g_exact(w, dps):
    """(g(w), g′(w)) = (e^{−w}I₁(w), e^{−w}(I₀(w) − I₁(w)/w − I₁(w))) at ``dps`` digits."""
    with mpmath.workdps(dps):
        w = mpmath.mpc(w)
        e = mpmath.exp(-w)
        i1 = mpmath.besseli(1, w)
        i0 = mpmath.besseli(0, w)
        return e * i1, e * (i0 - i1 / w - i1)


@functools.lru_cache(maxsize=1)
def cell_table():
    """Complex array (DEGREE+1, GRID*GRID): Taylor coefficients of g about the centre
    (i + 1/2)·SIDE + (j + 1/2)·SIDE·i of cell i*GRID + j."""
    T = np.zeros((DEGREE + 1, GRID * GRID), complex)
    with mpmath.workdps(TABLE_DPS):
        for i in range(GRID):
            for j in range(GRID):
                c = mpmath.mpc((i + 0.5) * SIDE, (j + 0.5) * SIDE)
                e0, e1 = _g_exact(c, TABLE_DPS)
                e = [e0, e1]
                # h^k of c²g'' + 2ch g'' + h²g'' + (2c²+c)g' + (4c+1)h g' + 2h²g'
                #        + (c-1)g + h g = 0, with g = sum e_k h^k
                for k in range(0, DEGREE - 1):
                    rhs = ((2 * c * k * (k + 1) + (2 * c * c + c) * (k + 1)) * e[k + 1]
                           + (k * (k - 1) + (4 * c + 1) * k + c - 1) * e[k]
                           + ((2 * k - 1) * e[k - 1] if k >= 1 else 0))
                    e.append(-rhs / (c * c * (k + 2) * (k + 1)))
                T[:, i * GRID + j] = [complex(v) for v in e]
    return T


def g_code():
    """The code of the cell table and ``_bessel_g`` (numpy only)."""
    T = cell_table()
    out = ["", "",
           f"# Taylor coefficients of g(w) = exp(-w)*I1(w) per cell of side {number(SIDE)} of "
           f"[0, {number(W_CELLS)}]^2",
           f"# (index i*{GRID} + j, centre ((i+1/2) + (j+1/2)i)*{number(SIDE)}), _BG_P[k][cell] "
           "(dafgen/codegen/",
           f"# bessel.py, mpmath at {TABLE_DPS} digits and the recurrence of Bessel's equation).",
           "_BG_P = np.array(["]
    for k in range(DEGREE + 1):
        out += _row(T[k])
    out += ["])",
            f"_BG_C = np.array([((i + 0.5) + 1j * (j + 0.5)) * {number(SIDE)} "
            f"for i in range({GRID}) for j in range({GRID})])",
            f"_BG_ISQ2PI = {number(float(1 / mpmath.sqrt(2 * mpmath.pi)))}   # 1/sqrt(2 pi)"]
    out += [
        "", "",
        "def _bessel_g(w):",
        "    # g(w) = exp(-w)*I1(w) for Re(w) >= 0 (1-d): Taylor cells for |w| < "
        f"{number(W_CELLS)}, Hankel's",
        "    # expansion beyond (dafgen/codegen/bessel.py; conjugate symmetry for Im(w) < 0).",
        "    flip = w.imag < 0",
        "    q = w.copy()",
        "    q.imag[flip] = -q.imag[flip]",
        "    out = np.empty_like(q)",
        "    a2 = q.real * q.real + q.imag * q.imag",
        f"    near = a2 < {number(W_CELLS * W_CELLS)}",
        "    m = np.flatnonzero(near)",
        "    if m.size:",
        "        u = q[m]",
        f"        i = np.minimum((u.real * {number(1 / SIDE)}).astype(np.intp), {GRID - 1})",
        f"        c = i * {GRID} + np.minimum((u.imag * {number(1 / SIDE)}).astype(np.intp), "
        f"{GRID - 1})",
        "        h = u - np.take(_BG_C, c)",
        "        t = np.take(_BG_P, c, axis=1)",
        f"        p = t[{DEGREE}].copy()",
        f"        for k in range({DEGREE - 1}, -1, -1):",
        "            p *= h",
        "            p += t[k]",
        "        out[m] = p",
        "    rest = np.flatnonzero(~near)   # the bands below, by |w|, taken off in turn",
        "    a2r = a2[rest]",
    ]
    for hi, n in asymptotic_bands():
        coeffs = [float(hankel_coefficient(k)) for k in range(n)]
        alt = [(-1) ** k * c for k, c in enumerate(coeffs)]
        if hi == math.inf:
            out += ["    m = rest"]
        else:
            out += [f"    b = a2r < {number(hi * hi)}", "    m = rest[b]", "    rest = rest[~b]",
                    "    a2r = a2r[~b]"]
        out += [
            "    if m.size:",
            "        u = q[m]",
            "        v = 1.0 / u",
            "        # 1/sqrt(2 pi u) = conj(sqrt(u)) / (|u| sqrt(2 pi)), sqrt(u) in real",
            "        # arithmetic (Re u >= 0: nothing cancels; no subnormal up to |u| = 9e307)",
            "        r = np.hypot(u.real, u.imag)",
            "        sr = np.sqrt(0.5 * (r + u.real))",
            "        s = (sr * _BG_ISQ2PI - 1j * (u.imag * (0.5 * _BG_ISQ2PI) / sr)) / r",
            f"        p = np.full(m.shape, {number(alt[-1])}, dtype=np.complex128)",
            f"        for c in {_tuple(alt[-2::-1])}:",
            "            p *= v",
            "            p += c",
            f"        near_axis = np.flatnonzero(u.real < {number(FAR_SIDE)})",
            "        if near_axis.size:",
            "            z = u[near_axis]",
            "            vz = v[near_axis]",
            f"            p2 = np.full(z.shape, {number(coeffs[-1])}, dtype=np.complex128)",
            f"            for c in {_tuple(coeffs[-2::-1])}:",
            "                p2 *= vz",
            "                p2 += c",
            "            p[near_axis] -= 1j * np.exp(-2.0 * z) * p2",
            "        out[m] = p * s",
        ]
    out += ["    out.imag[flip] = -out.imag[flip]",
            "    return out"]
    return "\n".join(out)


def runtime_code(amp):
    """The code of ``_bessel_g`` and ``_outer`` (numpy only) for the amplitude ``amp``."""
    c = float(sympy.N(sympy.pi * amp / 2, 30))
    out = [g_code(), "", f"_BG_K = {number(c)}   # pi*A/2", "", "",
           "def _outer(g):",
           "    # Phi = (pi A/2) exp(g/2) I1(g/2): -_BG_K*g(-g/2) for Re(g) <= 0, _BG_K*exp(g)*",
           "    # g(g/2) beyond (Re(g) > 700 in logarithms); g(w) = exp(-w)*I1(w).",
           "    right = g.real > 0",
           "    w = -0.5 * g",
           "    w[right] = -w[right]",
           "    v = _bessel_g(w)",
           "    out = -_BG_K * v",
           "    m = np.flatnonzero(right)",
           "    if m.size:",
           "        z = g[m]",
           "        side = np.exp(z) * (_BG_K * v[m])",
           "        big = z.real > 700.0",
           "        if big.any():",
           "            side[big] = np.exp(z[big] + np.log(_BG_K * v[m][big]))",
           "        out[m] = side",
           "    # Phi is real for real gamma: drop the rounding-level imaginary part.",
           "    out.imag[g.imag == 0] = 0.0",
           "    return out",
           "", "",
           "_outer_large = _outer"]
    return "\n".join(out)


def _check_g(where):
    """g of the generated code against mpmath: cell corners, seams, bands, random points.
    Returns the worst err/(max(1, κ_g) ε), κ_g = |w g′/g|; ShapeError above TABLE_BAR."""
    ns = {"np": np}
    exec(g_code(), ns)   # noqa: S102 - our own generated code
    rng = np.random.default_rng(17)
    pts = []
    # the cell corners (Taylor remainder largest there), nudged inside each cell
    for i in range(GRID):
        for j in range(GRID):
            for di in (1e-12, 1 - 1e-12):
                for dj in (1e-12, 1 - 1e-12):
                    pts.append(complex((i + di) * SIDE, (j + dj) * SIDE))
    th = np.concatenate([rng.uniform(0, np.pi / 2, 60), [0.0, np.pi / 2, 1e-9, np.pi / 2 - 1e-9]])
    for edge in BAND_EDGES:          # both sides of the cell/band seams, every angle
        for f in (1 - 1e-12, 1 + 1e-12):
            pts += list(edge * f * np.exp(1j * th))
    r = np.concatenate([rng.uniform(0.5, W_CELLS + 5, 300), np.geomspace(W_CELLS, 1e6, 200)])
    pts += list(r * np.exp(1j * rng.uniform(-np.pi / 2, np.pi / 2, r.size)))
    pts += list(1j * np.geomspace(0.5, 1e6, 60)) + list(np.geomspace(0.5, 1e6, 60))
    pts += list(np.geomspace(0.5, 1e6, 60) * (1e-3 + 1j))      # just off the axis
    w = np.array(pts)
    w.real = np.maximum(w.real, 0.0)
    w = w[np.abs(w) >= W_SERIES]    # below, the series about 0 serves (|gamma| < 2 |w|)
    got = ns["_bessel_g"](w)
    worst, at = 0.0, None
    for ww, gg in zip(w, got):
        ref, d = _g_exact(complex(ww), 40 + int(math.log10(max(abs(ww), 1.0))))
        kappa = float(abs(ww * d / ref)) if ref != 0 else math.inf
        err = float(abs(gg - ref) / abs(ref)) / (max(1.0, kappa) * EPS)
        if not err <= worst:
            worst, at = err, ww
    if not worst <= TABLE_BAR:
        raise ShapeError(f"{where}: the scaled Bessel evaluator misses {TABLE_BAR} x max(1, "
                         f"kappa) eps ({worst:.3g} at w = {at})")
    return worst


class _ExactBessel(AdaptiveExact):
    """Φ = (πA/2) e^{γ/2} I₁(γ/2) by mpmath's besseli at adaptive precision."""

    def __init__(self, amp):
        self.amp = sympy.N(amp, 60)

    def _value(self, g, dps):
        with mpmath.workdps(dps):
            z = mpmath.mpc(g) / 2
            return mpmath.pi * mpmath.mpf(str(self.amp)) / 2 * mpmath.exp(z) * mpmath.besseli(
                1, z)


def prepare(valid, quadrature, symmetric, log, where="<shape>"):
    """Series about 0 and the scaled-Bessel closed form outside; checked, or ShapeError."""
    where = f"{where}: special-function route (scaled Bessel I1)"
    amp = arc_amplitude(valid)
    if amp is None:
        raise ShapeError(f"{where}: not a circular-arc piece A*sqrt(xi*(1 - xi))")
    log(f"circular-arc piece: A = {float(sympy.N(amp)):.17g}; Phi = (pi A/2) exp(gamma/2) "
        "I1(gamma/2)")
    werr = _check_g(where)
    log(f"scaled Bessel evaluator (Taylor cells + Hankel expansion) against mpmath: worst "
        f"{werr:.2g} x max(1, kappa) eps")
    code = runtime_code(amp)
    zero = series_and_check(code, quadrature, symmetric, _ExactBessel(amp), log, where,
                            "mpmath's besseli")
    if not zero.radius >= 2 * W_SERIES:
        raise ShapeError(f"{where}: the series about 0 ends at |gamma| = {zero.radius:.3g}, "
                         f"inside {2 * W_SERIES:g}, where the Bessel cells are not checked")
    method = (f"closed form with a special function (scaled Bessel I1, evaluated in-module): "
              f"moment series for |gamma| < {zero.radius:.3g}; beyond, "
              "(pi A/2) exp(gamma/2) I1(gamma/2) through exp(-w) I1(w), Re w >= 0")
    terms = tuple(n for _, n in asymptotic_bands())
    meta = {"kind": '"special function"', "route": '"scaled Bessel I1"',
            "amplitude": repr(float(sympy.N(amp))), "taylor_cells": str(GRID * GRID),
            "taylor_degree": str(DEGREE), "hankel_from": repr(BAND_EDGES),
            "hankel_terms": repr(terms)}   # terms per band of |w| from each edge on
    return Fallback(zero=zero, code=code, method=method, meta=meta)
