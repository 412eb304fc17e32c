"""Φ for shapes with no elementary closed form (e.g. a circular arc, 2√(ξ(1−ξ))).

The shape must be one analytic piece with algebraic end behaviour
r̃(ξ) ≈ c₀ ξ^{α₀} near 0 and c₁ (1 − ξ)^{α₁} near 1 (sympy's leading terms give α₀, α₁).
Three honest routes, chosen by |γ|, all fixed at generation time:

* |γ| < R_s: the midpoint moment series of :mod:`dafgen.codegen.series` (moments at 50 digits);
* near the negative real axis, R_s ≤ |γ| < R_L: fixed Gauss–Jacobi quadrature with weight
  ξ^{α₀}(1 − ξ)^{α₁}, which integrates the end singularities exactly:
  Φ = γ Σ W_i e^{γ(1 − ξ_i)};
* elsewhere: the integral is deformed into two rays from the ends along which
  e^{γ(1−ξ)} decays, ξ = t/γ and ξ = 1 + t/γ, giving
  Φ = e^γ γ^{−α₀} ∫₀^∞ e^{−t} t^{α₀} h₀(t/γ) dt − (−1/γ)^{α₁} ∫₀^∞ e^{−t} t^{α₁} h₁(1 + t/γ) dt
  with h₀ = r̃/ξ^{α₀}, h₁ = r̃/(1 − ξ)^{α₁}, each done by generalized Gauss–Laguerre
  quadrature with a node count per |γ| band (fewer nodes for larger |γ|).

Every node count is the smallest that matches a 50-digit reference on the band's inner
circle, and the finished implementation is checked against tanh-sinh quadrature at 50
digits before anything is written; if the accuracy bar is missed, generation stops with
an error naming the shape. R_L = 45 keeps e^{−R_L}, the weight of the far end on the
rays near the negative real axis, below 1e-19.
"""

import functools
from dataclasses import dataclass

import mpmath
import numpy as np
import sympy

from dafgen.codegen.printer import number, print_expr, wrapped
from dafgen.codegen.safe_expr import ShapeError
from dafgen.codegen.series import choose_radius
from dafgen.codegen.symbols import xi

R_L = 45.0
JACOBI_SIZES = (24, 32, 40, 48, 56, 64, 80, 96)
LAGUERRE_SIZES = (8, 10, 12, 16, 20, 24, 32, 40, 48, 64)
BAND_GROWTH = 4.0
R_S_CANDIDATES = np.geomspace(2.0, 20.0, 13)
NODE_SCORE = 2.5    # node counts: error at most 2.5·max(1, κ)·ε on each band's test points
S_RAYS = 10.0       # |γ| + Re γ below which the end rays pass too near the far end
EPS = 2.220446049250313e-16
BAR = 8.0


@dataclass
class Fallback:
    zero: object
    code: str
    method: str
    meta: dict


def _exponent(expr, var, integrable=False):
    """α of the end behaviour c·t^α (α ≥ 0; α > −1 with ``integrable``, for r̃′)."""
    lead = expr.as_leading_term(var)
    coeff, power = lead.as_coeff_exponent(var)
    low = power <= -1 if integrable else power < 0
    if coeff == 0 or coeff.has(var) or not power.is_Rational or low:
        rule = "alpha > -1" if integrable else "alpha >= 0"
        raise ValueError(f"end behaviour {lead} is not c*t**alpha with {rule}")
    return sympy.Rational(power)


def _split_ends(expr):
    """``expr`` with every P(ξ)^e (P a polynomial, e not an integer) written as
    ξ^{me}(1 − ξ)^{ne}Q(ξ)^e, the end factors of P divided out exactly (equal on (0, 1),
    where ξ, 1 − ξ > 0). Without it √(1 − ξ²)/(1 − ξ)^{1/2} would be evaluated as it stands
    near ξ = 1, where 1 − ξ of a double close to 1 has lost its digits."""
    def split(p):
        base, e = p.base, p.exp
        poly = sympy.Poly(base, xi)
        out = sympy.Integer(1)
        for root, factor in ((0, xi), (1, 1 - xi)):
            while poly.degree() > 0 and poly.eval(root) == 0:
                poly = sympy.Poly(sympy.cancel(poly.as_expr() / factor), xi)
                out *= factor**e
        return out * poly.as_expr() ** e

    def wanted(p):
        return (p.is_Pow and p.base.has(xi) and p.base.is_polynomial(xi)
                and p.exp.is_Rational and not p.exp.is_Integer)

    return expr.replace(wanted, split)


def _divided(expr, factor):
    expr = _split_ends(expr)
    return sympy.simplify(sympy.powsimp(sympy.expand_power_base(expr, force=True) / factor,
                                        force=True))


def _circle(radius, n=40):
    z = radius * np.exp(2j * np.pi * (np.arange(n) + 0.5) / n)
    return z[z.real <= 3.0]


@functools.lru_cache(maxsize=None)
def _glaguerre(size, alpha):
    """Generalized Gauss–Laguerre nodes and weights (weight t^alpha e^-t), as doubles."""
    with mpmath.workdps(24):
        t, w = mpmath.mp.gauss_quadrature(size, "glaguerre", mpmath.mpf(alpha))
        return np.array([float(v) for v in t]), np.array([float(v) for v in w])


class _Laguerre:
    """Gauss–Laguerre data and evaluation in double precision."""

    def __init__(self, a0, a1, h0, h1, size):
        self.t0, self.w0 = _glaguerre(size, sympy.Rational(a0))
        self.t1, self.w1 = _glaguerre(size, sympy.Rational(a1))
        self.a0, self.a1 = float(a0), float(a1)
        self.f0 = sympy.lambdify(xi, h0, "numpy")
        self.f1 = sympy.lambdify(xi, h1, "numpy")
        self.size = size

    def __call__(self, z):
        with np.errstate(all="ignore"):   # a failing candidate may overflow; it is rejected
            return self._evaluate(z)

    def _evaluate(self, z):
        u = 1.0 / z     # numpy's complex division is scaled: no overflow of |z|**2
        x0 = np.multiply.outer(u, self.t0)
        x1 = np.multiply.outer(u, self.t1)
        x1.real += 1.0
        i0 = np.broadcast_to(self.f0(x0), x0.shape) @ self.w0
        i1 = np.broadcast_to(self.f1(x1), x1.shape) @ self.w1
        return np.exp(z + self.a0 * np.log(u)) * i0 - np.exp(self.a1 * np.log(-u)) * i1


def _jacobi(valid_expr, a0, a1, size):
    with mpmath.workdps(40):
        # mpmath's Jacobi rule is on [-1, 1] with weight (1 - x)^a (1 + x)^b.
        x, w = mpmath.mp.gauss_quadrature(size, "jacobi", mpmath.mpf(a1), mpmath.mpf(a0))
        g = sympy.lambdify(xi, valid_expr / (xi**a0 * (1 - xi) ** a1), "mpmath")
        nodes, weights = [], []
        scale = mpmath.mpf(2) ** (-(a0 + a1 + 1))
        for xk, wk in zip(x, w):
            s = (1 + xk) / 2
            nodes.append(float(1 - s))
            weights.append(float(mpmath.re(wk * scale * g(s))))
    return np.array(nodes), np.array(weights)


def _jacobi_eval(z, nodes, weights):
    return z * (np.exp(np.multiply.outer(z, nodes)) @ weights)


def _rel(a, b):
    return np.abs(a - b) / np.abs(b)


def _kappa(fun, z, delta=1e-6):
    """κ = |γΦ′/Φ| by a central difference of an accurate ``fun`` (two digits suffice)."""
    d = fun(z * (1 + delta)) - fun(z * (1 - delta))
    return np.abs(d / (2 * delta * fun(z)))


def _score(value, ref, kappa):
    return float(np.max(_rel(value, ref) / (np.maximum(1, kappa) * EPS)))


def prepare(valid, quadrature, symmetric, log, where="<shape>"):
    """Choose the routes and node counts; return the code for ``_outer``.

    ``where`` names the shape file in every error.
    """
    where = f"{where}: fallback route"
    if len(valid.pieces) != 1:
        raise ShapeError(f"{where}: a shape with no elementary closed form must be a single "
                         "analytic piece on [0, 1] (no Piecewise/Abs/Min/Max), or several "
                         "pieces each of which is a polynomial, a Gaussian or has algebraic "
                         "ends")
    rt = routes(valid.pieces[0].expr, quadrature, symmetric, log, where)
    zero, jac, bands = rt.zero, rt.jac, rt.bands
    reference, kappa = rt.reference, rt.kappa
    a0, a1, h0, h1 = rt.a0, rt.a1, rt.h0, rt.h1

    # Self-check of the whole implementation against the references.
    rng = np.random.default_rng(12345)
    mags = np.geomspace(0.5 * zero.radius, 3 * R_L, 16)
    pts = mags * np.exp(1j * rng.uniform(np.pi / 2, 3 * np.pi / 2, mags.size))
    pts = np.concatenate([pts, 1j * mags, -mags + 1e-3j * mags, mags / 20 + 1j * mags,
                          mags + 1e-3j * mags])
    ref = reference(pts)
    s_pts = np.abs(pts) - np.abs(pts.real)
    ours = np.where(np.abs(pts) < zero.radius, pts * np.exp(pts / 2) * zero.T(pts),
                    np.where((np.abs(pts) < R_L) & (s_pts < S_RAYS),
                             _jacobi_eval(pts, jac[1], jac[2]), bands[0][1](pts)))
    worst = _score(ours, ref, kappa(pts))
    log(f"self-check against 50-digit quadrature: worst error {worst:.2g} x max(1, kappa) eps")
    if not worst <= BAR:
        raise ShapeError(f"{where}: the fallback implementation misses the accuracy bar "
                         f"({worst:.3g} > {BAR} x max(1, kappa) eps); not generating it")

    code = _code(jac, bands, a0, a1, h0, h1)
    method = (f"no elementary closed form: moment series for |gamma| < {zero.radius:.3g}; "
              f"{jac[0]}-node Gauss-Jacobi quadrature (weight xi^{a0} (1-xi)^{a1}) near the "
              f"real axis (|gamma| - |Re gamma| < {S_RAYS:g}) for |gamma| < {R_L:g}; "
              "end-ray Gauss-Laguerre quadrature elsewhere")
    meta = {"kind": '"fallback"', "jacobi_nodes": str(jac[0]),
            "jacobi_region": f'"|gamma| < {R_L:g} and |gamma| - |Re gamma| < {S_RAYS:g}"',
            "laguerre_bands": "(" + ", ".join(f"({number(lo)}, {b.size})"
                                             for lo, b in bands) + ",)"}
    return Fallback(zero=zero, code=code, method=method, meta=meta)


@dataclass
class Routes:
    """What :func:`routes` chose for one integrand on [0, 1]: the series about 0, the
    Gauss–Jacobi rule (size, nodes, weights), the end-ray bands [(s_lo, _Laguerre)], the
    end exponents and analytic factors, and the references it was chosen against."""

    zero: object
    jac: tuple
    bands: list
    a0: object
    a1: object
    h0: object
    h1: object
    reference: object
    kappa: object
    s_rays: float = S_RAYS


def routes(r, quadrature, symmetric, log, where, integrable=False, s_rays=S_RAYS):
    """Series radius, Gauss–Jacobi size and end-ray bands for Φ_r(γ) = γ∫₀¹e^{γ(1−ξ)}r dξ
    of one analytic expression ``r`` on [0, 1] with algebraic ends (``quadrature`` its
    :class:`~dafgen.codegen.moments.ShapeQuadrature`); ``integrable`` admits end exponents
    in (−1, 0) (a derivative r̃′, :mod:`~dafgen.codegen.pieces_fallback`). ``s_rays``
    (default S_RAYS) is where the end rays start, in s = |γ| − |Re γ|; below it (and
    |γ| < R_L) the Gauss–Jacobi rule serves. A piece whose r̃ has a branch point just before
    it needs a larger one: the rays from its start pass near that point.
    ShapeError naming ``where`` if a rule does not converge."""
    s = sympy.Symbol("s", positive=True)
    try:
        a0 = _exponent(r, xi, integrable)
        a1 = _exponent(r.subs(xi, 1 - s), s, integrable)
    except ValueError as exc:
        raise ShapeError(f"{where}: {exc}") from None
    h0 = _divided(r, xi**a0)
    h1 = _divided(r, (1 - xi) ** a1)

    converged = _Laguerre(a0, a1, h0, h1, 64)

    def reference(z):
        """50-digit tanh-sinh for |γ| <= R_L, the 96-node end-ray rule beyond."""
        z = np.asarray(z, dtype=complex)
        out = np.empty_like(z)
        near = np.abs(z) <= R_L
        # Φ(conj γ) = conj Φ(γ) for a real shape: integrate in the upper half-plane only.
        out[near] = [complex(quadrature.phi(complex(v.real, abs(v.imag)), dps=30))
                     for v in z[near]]
        out[near & (z.imag < 0)] = np.conj(out[near & (z.imag < 0)])
        if (~near).any():
            out[~near] = converged(z[~near])
        return out

    def kappa(z):
        z = np.asarray(z, dtype=complex)
        out = np.empty(z.shape)
        near = np.abs(z) <= R_L
        phi, dphi = quadrature.phi_and_slope_float(z[near])
        out[near] = np.abs(z[near] * dphi / phi)
        if (~near).any():
            out[~near] = _kappa(converged, z[~near])
        return out

    def curve(s_value, a_min, a_max, n=24):
        """Points with |γ| − |Re γ| = s_value and a_min <= |γ| <= a_max, Re γ <= 0."""
        a = np.geomspace(max(a_min, s_value), a_max, n)
        cos_phi = s_value / a - 1
        return a * (cos_phi + 1j * np.sqrt(1 - cos_phi**2))

    # Near the negative real axis (s = |γ| − |Re γ| < S_RAYS) and |γ| < R_L: Gauss–Jacobi.
    zj = np.concatenate([curve(s_val, 2.0, R_L * 0.999, 10) for s_val in (0.0, s_rays / 2,
                                                                       s_rays)])
    ref_j, kap_j = reference(zj), kappa(zj)
    jac = None
    for size in JACOBI_SIZES:
        nodes, weights = _jacobi(r, a0, a1, size)
        if _score(_jacobi_eval(zj, nodes, weights), ref_j, kap_j) <= NODE_SCORE:
            jac = (size, nodes, weights)
            break
    if jac is None:
        raise ShapeError(f"{where}: Gauss-Jacobi quadrature does not reach the accuracy bar "
                         f"near the negative real axis with {JACOBI_SIZES[-1]} nodes")
    log(f"Gauss-Jacobi quadrature, {jac[0]} nodes, for |gamma| < {R_L:g} near the negative "
        f"real axis (|gamma| - |Re gamma| < {s_rays:g})")

    def outer_error(z, phi, dphi):
        s_val = np.abs(z) - np.abs(z.real)
        mass = np.abs(z) * (np.abs(np.exp(np.multiply.outer(z, jac[1]))) @ np.abs(jac[2]))
        est = np.where(s_val < s_rays, 2 * mass / np.abs(phi) + 2, 2.0)
        return est / np.maximum(1, np.abs(z * dphi / phi))

    zero, score, _ = choose_radius(quadrature, 0, R_S_CANDIDATES, outer_error, symmetric)
    log(f"series about 0: radius {zero.radius:.3g}, {len(zero.coeffs)} terms, estimated "
        f"error {score:.2g} x max(1, kappa) eps")

    # End-ray Gauss–Laguerre bands in s = |γ| − |Re γ| (its convergence is set by s).
    bands = []
    lo = s_rays
    while True:
        z = curve(lo, zero.radius, 1e4)
        if not bands:   # the first band also takes |γ| >= R_L with s < s_rays
            z = np.concatenate([z, *(curve(sv, R_L, 1e4, 8) for sv in (0.0, s_rays / 2))])
        z = np.concatenate([z, np.conj(z)])
        ref, kap = reference(z), kappa(z)
        chosen = None
        for size in LAGUERRE_SIZES:
            lag = _Laguerre(a0, a1, h0, h1, size)
            if _score(lag(z), ref, kap) <= NODE_SCORE:
                chosen = lag
                break
        if chosen is None:
            raise ShapeError(f"{where}: Gauss-Laguerre quadrature on the end rays does not "
                             f"converge at |gamma| - |Re gamma| = {lo:g}; the shape may have "
                             "singularities off [0, 1] or grow too fast")
        bands.append((lo, chosen))
        if chosen.size == LAGUERRE_SIZES[0]:
            break
        lo *= BAND_GROWTH
    log("end-ray Gauss-Laguerre: " + ", ".join(
        f"{b.size} nodes for |gamma| - |Re gamma| >= {lo:g}" for lo, b in bands))
    return Routes(zero=zero, jac=jac, bands=bands, a0=a0, a1=a1, h0=h0, h1=h1,
                  reference=reference, kappa=kappa, s_rays=s_rays)


# The end of every fallback ``_outer`` (both routes), and the large-Re alias.
OUTER_TAIL = [
    "    # Phi is real for real gamma: drop the rounding-level imaginary part.",
    "    out.imag[g.imag == 0] = 0.0",
    "    return out",
    "", "",
    "_outer_large = _outer",
]


def _array(name, values):
    lines = [f"{name} = np.array(["]
    lines += [f"    {number(float(v))}," for v in values]
    lines.append("])")
    return lines


def rules_code(jac, bands, a0, a1, h0, h1, prefix=""):
    """The node arrays and ``_end_rays`` of one integrand, every name prefixed by
    ``prefix`` (``_{prefix}JACOBI_X``, ``_{prefix}end_rays``, ...)."""
    out = ["", ""]
    out += _array(f"_{prefix}JACOBI_X", jac[1]) + _array(f"_{prefix}JACOBI_W", jac[2])
    for k, (_, lag) in enumerate(bands):
        out += _array(f"_{prefix}LAG{k}_T0", lag.t0) + _array(f"_{prefix}LAG{k}_W0", lag.w0)
        out += _array(f"_{prefix}LAG{k}_T1", lag.t1) + _array(f"_{prefix}LAG{k}_W1", lag.w1)
    out += [
        "", "",
        f"def _{prefix}end_rays(g, t0, w0, t1, w1):",
        "    # Phi = e^g g^-a0 sum w0 h0(t0/g) - (-1/g)^a1 sum w1 h1(1 + t1/g); in logs so",
        "    # that Re(g) > 700 overflows to +-inf instead of NaN.",
        "    # 1/g by numpy's scaled complex division: |g|**2 would overflow for |g| > 1.3e154.",
        "    u = 1.0 / g",
        "    x = np.multiply.outer(u, t0)",
        f"    h = {wrapped(print_expr(h0, 'x'), 4, 'h = ')}",
        "    i0 = np.broadcast_to(h, x.shape) @ w0",
        "    x = np.multiply.outer(u, t1)",
        "    x.real += 1.0",
        f"    h = {wrapped(print_expr(h1, 'x'), 4, 'h = ')}",
        "    i1 = np.broadcast_to(h, x.shape) @ w1",
        f"    lg = {number(float(a0))} * np.log(u) + np.log(i0)",
        "    # e^{i Im g} apart (its argument reduced exactly): in one exponential with the",
        "    # small phases of u and i0 added, |Im g| >= 1e16 would lose the phase. Real g and",
        "    # Re g > 700 in one exponential (Phi real; +-inf per component, never NaN).",
        "    first = np.exp(1j * g.imag) * np.exp(g.real + lg)",
        "    big = g.real > 700.0",
        "    one = big | (g.imag == 0)",
        "    if one.any():",
        "        first[one] = np.exp(g[one] + lg[one])",
        "    if big.any():",
        "        return np.where(big, first, first - np.exp("
        f"{number(float(a1))} * np.log(-u)) * i1)",
        f"    return first - np.exp({number(float(a1))} * np.log(-u)) * i1",
    ]
    return out


def _code(jac, bands, a0, a1, h0, h1):
    out = rules_code(jac, bands, a0, a1, h0, h1)
    out += [
        "", "",
        "def _outer(g):",
        "    out = np.empty_like(g)",
        "    a = np.abs(g)",
        "    s = a - np.abs(g.real)",
        f"    m = (a < {number(R_L)}) & (s < {number(S_RAYS)})",
        "    if m.any():",
        "        z = g[m]",
        "        out[m] = z * (np.exp(np.multiply.outer(z, _JACOBI_X)) @ _JACOBI_W)",
    ]
    out.append("    rays = ~m")
    for k, (_, _) in enumerate(bands):
        hi = bands[k + 1][0] if k + 1 < len(bands) else None
        cond = "rays" + (f" & (s < {number(hi)})" if hi else "")
        out += [
            f"    m = {cond}",
            "    if m.any():",
            *(["        rays &= ~m"] if hi else []),
            f"        out[m] = _end_rays(g[m], _LAG{k}_T0, _LAG{k}_W0, _LAG{k}_T1, _LAG{k}_W1)",
        ]
    out += OUTER_TAIL
    return "\n".join(out)
