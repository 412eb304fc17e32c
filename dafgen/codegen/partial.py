"""The partial DAF Φ(γ, s) = γ ∫₀^s e^{γ(s−ξ)} r̃(ξ) dξ (0 ≤ s ≤ 1), data and self-check.

Φ(γ, 1) = Φ(γ) and Φ(γ, 0) = 0. One route serves every shape (elementary or not); all
its data are computed here at 50 digits from the shape's own pieces:

* **Panels.** [0, 1] is cut at every breakpoint and into panels [a, a + w] short enough
  that the Taylor series of the piece about a converges fast on the panel (w ≤ 1/8, and
  w ≤ R/3 where R is the distance to an algebraic end). With r̃(a + wθ) = Σ_k c_k w^k θ^k
  (Cauchy integrals at 50 digits, checked against the shape at real points),

      γ ∫_a^{a+t} e^{γ(a+t−ξ)} r̃(ξ) dξ = γ t Σ_k C_k (t/w)^k φ_{k+1}(γ t),   C_k = c_k w^k k!,

  with the exponential-integrator functions φ_k(z) = Σ_j z^j/(j+k)!, which are entire:
  no removable singularity appears anywhere, and at small s the head panel is the small-s
  series Φ(γ, s) → 0 like s^{m+1}. Φ(γ, s) = e^{γ(s−a)} Φ(γ, a) + (partial panel), and
  the prefix values Φ(γ, a) at the panel starts are computed once per γ.
* **φ_k** are evaluated by their stable recurrences: upward φ_{k+1} = (φ_k − 1/k!)/z from
  φ_0 = e^z for orders k ≤ |z|, downward φ_k = z φ_{k+1} + 1/k! from a Taylor series of the
  top order for orders k > |z|.
* **Near s = 1** (d = 1 − s ≤ d_t and |Re γ| d ≤ ½) the tail form
  Φ(γ, s) = e^{−γd} Φ(γ) − γ d Σ_k Q_k (d/d_t)^k φ_{k+1}(−γd) (Taylor of r̃ about 1) uses the
  module's own ``phi``, so the digits Φ(γ) keeps near the end are not lost to cancellation.
* **Algebraic ends** r̃ ≈ ξ^{α₀}, (1 − ξ)^{α₁} (the circular arc): panels shrink
  geometrically toward the end down to S_END, and the last stretch uses the end series
  Σ_k h_k ξ^{k+α} with fractional φ_{k+α+1} (downward recurrence only, so |γ|·S_END ≤ 1.5:
  larger |γ| is refused with a ValueError, never answered unverified). An end that is
  analytic (integer exponent) uses the plain Taylor tail even when the other end is
  algebraic (√ξ·(1 − ξ)).
* **Small calls** (up to SMALL_PAIRS pairs) take a plain-complex path in the generated
  module: the same routes and data one pair at a time, panel-start values once per
  distinct γ; the gate (:func:`self_check`) measures it as well as the array path.
"""

import math
from dataclasses import dataclass

import mpmath
import numpy as np
import sympy

from dafgen.codegen.fallback import _exponent  # end exponent alpha of r ~ c t^alpha
from dafgen.codegen.printer import number
from dafgen.codegen.safe_expr import ShapeError
from dafgen.codegen.symbols import xi

DPS = 50
H_MAX = mpmath.mpf(1) / 8      # widest panel
CAUCHY_N = 128
N_COEFF = 64
TRUNC = 1e-18                  # Taylor tail below TRUNC x scale of the panel's coefficients
NOISE = 1e-35                  # coefficients below NOISE x the largest are exact zeros
S_END = mpmath.mpf(10) ** -9   # algebraic ends: end series on [0, S_END] and [1 - S_END, 1]
Z_FRAC = 1.5                   # fractional-order phi: downward recurrence needs |z| < 1.5
TAIL_RE = 0.5                  # tail form where |Re gamma| d <= TAIL_RE
EPS = 2.220446049250313e-16
SMALL_PAIRS = 64               # small-call path up to this many pairs (<= 16 panels)
SMALL_PAIRS_MANY = 8           # ... and with more panels


@dataclass
class Panel:
    a: float
    w: float
    coeffs: list      # C_k = c_k w^k k!, floats


@dataclass
class EndSeries:
    width: float      # S_END (head) or d_t (tail)
    alpha: float
    coeffs: list      # H_k = h_k Gamma(k+alpha+1) width^(k+alpha)
    analytic: bool
    raw: list         # h_k width^(k+alpha)


@dataclass
class PartialData:
    breakpoints: tuple
    panels: list
    head: EndSeries | None
    tail: EndSeries
    gamma_max: float | None
    pieces_source: list


def _cauchy(f, center, radius, n=CAUCHY_N, count=N_COEFF):
    """Taylor coefficients of f about ``center`` from n points on a circle, at DPS digits."""
    with mpmath.workdps(DPS + 10):
        c = mpmath.mpf(center)
        rho = mpmath.mpf(radius)
        roots = [mpmath.expjpi(2 * (mpmath.mpf(j) + mpmath.mpf(1) / 2) / n) for j in range(n)]
        vals = [f(c + rho * u) for u in roots]
        conj = [mpmath.conj(u) for u in roots]
        out = []
        for k in range(count):
            out.append(mpmath.re(mpmath.fsum(vals) / n / rho**k))
            vals = [v * u for v, u in zip(vals, conj)]
        return out


def _truncate(c, w, where):
    """Number of terms: the tail Σ_{j≥K}|c_j| w^j below TRUNC x the panel's scale."""
    with mpmath.workdps(DPS):
        mags = [abs(v) * mpmath.mpf(w) ** k for k, v in enumerate(c)]
        top = max(mags)
        if top == 0:
            return 1
        first = next(m for m in mags if m > top * mpmath.mpf(10) ** -30)
        scale = min(top, first)
        tail = mpmath.mpf(0)
        for k in range(len(mags) - 1, -1, -1):
            tail += mags[k]
            if tail > TRUNC * scale:
                if k + 1 >= len(mags) - 4:
                    raise ShapeError(f"{where}: Taylor series of the shape does not converge "
                                     f"on a panel of width {float(w):.3g}")
                return k + 1
        return 1


def _check_series(f, a, w, c, where, alpha=0, mirror=False):
    """The truncated series must reproduce the shape at real points of the panel."""
    with mpmath.workdps(DPS):
        scale = max(abs(f(a + mpmath.mpf(w) * t / 8)) for t in range(9)) or 1
        for t in range(1, 9):
            x = mpmath.mpf(w) * t / 8
            arg = a - x if mirror else a + x
            ser = x ** alpha * mpmath.fsum(ck * x**k for k, ck in enumerate(c))
            if abs(ser - f(arg)) > 4 * TRUNC * scale:
                raise ShapeError(f"{where}: Taylor series about {float(a):.6g} disagrees with "
                                 f"the shape at {float(arg):.6g}")


def _panel(f, a, w, radius, where, unscaled_noise=False):
    c = _cauchy(f, a, radius)
    k = _truncate(c, w, where)
    c = c[:k]
    _check_series(f, a, w, c, where)
    with mpmath.workdps(DPS):
        scaled = [ck * mpmath.mpf(w) ** j * mpmath.factorial(j) for j, ck in enumerate(c)]
        # Rounding noise of the Cauchy sums (1e-50 relative) is an exact zero. With
        # ``unscaled_noise`` the test is on c_k w^k (the term's size on the panel), not on
        # C_k = c_k w^k k!: a narrow Gaussian's panel at an end has C_40 ~ 1e43 C_1, and
        # the k! rule zeroed the slope term that is all of Φ(γ, s) at small s.
        size = ([abs(ck) * mpmath.mpf(w) ** j for j, ck in enumerate(c)] if unscaled_noise
                else [abs(v) for v in scaled])
        top = max(size)
        coeffs = [float(v) if m > NOISE * top else 0.0 for v, m in zip(scaled, size)]
    return Panel(a=float(a), w=float(w), coeffs=coeffs)


def _end_series(expr, at_one, alpha, width, where):
    """Σ_k h_k t^{k+α}, t = ξ (head) or 1 − ξ (tail), scaled for t ≤ width."""
    t = sympy.Symbol("t", positive=True)
    e = expr.subs(xi, 1 - t) if at_one else expr.subs(xi, t)
    if alpha:
        e = sympy.simplify(sympy.powsimp(sympy.expand_power_base(e, force=True) / t**alpha,
                                         force=True))
    f = sympy.lambdify(t, e, "mpmath")
    g = sympy.lambdify(xi, expr, "mpmath")
    radius = min(8 * width, mpmath.mpf(1) / 4) if alpha else 2 * width
    c = _cauchy(f, 0, radius)
    k = _truncate(c, width, where)
    c = c[:k]
    with mpmath.workdps(DPS):
        a = mpmath.mpf(1) if at_one else mpmath.mpf(0)
        scale = max(abs(g(a - width * j / 8 if at_one else width * j / 8)) for j in range(9)) or 1
        for j in range(1, 9):
            x = mpmath.mpf(width) * j / 8
            ser = x ** alpha * mpmath.fsum(ck * x**i for i, ck in enumerate(c))
            if abs(ser - g(1 - x if at_one else x)) > 4 * TRUNC * scale:
                raise ShapeError(f"{where}: end series at {int(at_one)} disagrees with the shape")
        top = max(abs(ck) * mpmath.mpf(width) ** i for i, ck in enumerate(c))
        c = [ck if abs(ck) * mpmath.mpf(width) ** i > NOISE * top else 0 for i, ck in enumerate(c)]
        coeffs = [float(ck * mpmath.gamma(i + alpha + 1) * mpmath.mpf(width) ** (i + alpha))
                  for i, ck in enumerate(c)]
        raw = [float(ck * mpmath.mpf(width) ** (i + alpha)) for i, ck in enumerate(c)]
    return EndSeries(width=float(width), alpha=float(alpha), coeffs=coeffs,
                     analytic=float(alpha) == int(alpha), raw=raw)


def prepare(valid, where="<shape>", algebraic=False, h_max=None):
    """Panels, end series and breakpoints of Φ(γ, s) for a validated shape.

    ``algebraic``: the shape is on the fallback route for algebraic ends (its end
    exponents are read from sympy's leading terms); otherwise both ends are analytic.
    ``h_max``: a narrower widest panel than H_MAX (a narrow Gaussian, whose Taylor series
    needs panels of a fixed width in units of σ; see special.panel_width); it also
    switches the panels' noise rule to the unscaled sizes (see ``_panel``).
    """
    wmax = H_MAX if h_max is None else min(H_MAX, mpmath.mpf(h_max))
    where = f"{where}: partial DAF"
    pieces = valid.pieces
    first, last = pieces[0].expr, pieces[-1].expr
    a0 = a1 = sympy.Integer(0)
    if algebraic:
        s = sympy.Symbol("s", positive=True)
        try:
            a0 = _exponent(first, xi)
            a1 = _exponent(last.subs(xi, 1 - s), s)
        except ValueError as exc:
            raise ShapeError(f"{where}: {exc}") from None
    sing0 = not a0.is_integer
    sing1 = not a1.is_integer
    panels = []
    with mpmath.workdps(DPS):
        for i, piece in enumerate(pieces):
            f = sympy.lambdify(xi, piece.expr, "mpmath")
            lo = mpmath.mpf(sympy.N(piece.lo, DPS + 10))
            hi = mpmath.mpf(sympy.N(piece.hi, DPS + 10))
            if i == 0 and sing0:
                lo = S_END
            if i == len(pieces) - 1 and sing1:
                hi = 1 - S_END
            if not (sing0 or sing1):
                n = int(mpmath.ceil((hi - lo) / wmax - mpmath.mpf(10) ** -30))
                edges = [lo + (hi - lo) * j / n for j in range(n + 1)]
            else:
                edges = [lo]
                while edges[-1] < hi - mpmath.mpf(10) ** -40:
                    a = edges[-1]
                    dist = min(a if sing0 else mpmath.inf, (1 - a) if sing1 else mpmath.inf)
                    w = min(wmax, dist / 3)
                    edges.append(hi if a + w > hi - w / 4 else a + w)
            for a, b in zip(edges[:-1], edges[1:]):
                w = b - a
                dist = min(a if sing0 else mpmath.inf, (1 - a) if sing1 else mpmath.inf)
                radius = min(2 * w, 0.8 * dist)
                panels.append(_panel(f, a, w, radius, where, unscaled_noise=h_max is not None))
    head = _end_series(first, False, a0, S_END, where) if sing0 else None
    d_t = S_END if sing1 else mpmath.mpf(panels[-1].w)     # analytic end: the last panel
    # An end that is analytic (integer exponent, e.g. (1 - xi)**1 of sqrt(xi)*(1 - xi)) gets
    # the plain Taylor series (alpha = 0): the template sums it in integer orders.
    tail = _end_series(last, True, a1 if sing1 else sympy.Integer(0), d_t, where)
    bps = [float(sympy.N(p.lo, 30)) for p in pieces] + [1.0]
    gmax = float(Z_FRAC / S_END) if (sing0 or sing1) else None
    return PartialData(breakpoints=tuple(bps), panels=panels, head=head, tail=tail,
                       gamma_max=gmax, pieces_source=list(pieces))


def _taylor_terms(k_top, z_max):
    """Terms J so that Σ_j z^j/(j+k_top)! is converged to 1e-18 for |z| <= z_max."""
    j, term = 0, 1.0
    while term > 1e-18:
        j += 1
        term *= z_max / (k_top + j)
    return j + 1


def _array(values, indent=0):
    """``np.array([...])`` source, wrapped so no line exceeds 100 characters."""
    items = [number(v) for v in values]
    one = f"np.array([{', '.join(items)}])"
    if len(one) + indent + 24 <= 100:
        return one
    pad = " " * (indent + 4)
    lines, line = [], pad
    for item in items:
        if len(line) + len(item) + 2 > 100:
            lines.append(line.rstrip())
            line = pad
        line += item + ", "
    lines.append(line.rstrip())
    return "np.array([\n" + "\n".join(lines) + "\n" + " " * indent + "])"


def _ints(values):
    """A tuple literal of ints, wrapped within 100 characters."""
    text = _array([float(v) for v in values]).replace("np.array([", "(").replace("])", ")")
    return text.replace(".0,", ",").replace(".0\n", "\n").replace(".0)", ",)")


def _breakpoints(values):
    """The ``BREAKPOINTS = (...)`` statement and its comment, within 100 characters."""
    items = [number(b) for b in values]
    note = "# xi where the slope may jump, ends included"
    one = f"BREAKPOINTS = ({', '.join(items)},)   {note}"
    if len(one) <= 100:
        return one
    lines, line = [], "   "
    for item in items:
        if len(line) + len(item) + 2 > 100:
            lines.append(line.rstrip())
            line = "   "
        line += " " + item + ","
    lines.append(line.rstrip())
    return note + "\nBREAKPOINTS = (\n" + "\n".join(lines) + "\n)"


def graded_tail(data):
    """Index (as text) of the first panel of the geometric run toward an algebraic end at 1
    (panel widths falling to the end), or None (an analytic end at 1). Over that run the
    prefix recurrence is compensated (template ``_prefix``, ``_carry``, the small-call
    path): e^{γw} = 1 + expm1(γw) and the small increments are summed apart from the value
    they correct. The plain product gathered one rounding per panel: 8.4 ε over the ~60
    panels toward the √ end of an arc edge on [0.8, 1] (the generator's gate refused it)."""
    panels = data.panels
    if data.tail.analytic or len(panels) < 2:
        return None
    q = len(panels) - 1
    while q > 0 and panels[q - 1].w > panels[q].w:
        q -= 1
    return str(q) if q < len(panels) - 1 else None


def context(data):
    """Template variables for the phi_partial section of the generated module."""
    kmax = max(len(p.coeffs) for p in data.panels)
    tail_k = len(data.tail.coeffs)
    k_int = max(kmax, tail_k if data.tail.analytic else 1)
    jt = [_taylor_terms(k, k) for k in range(k_int + 1)]
    nfact = k_int + max(jt) + 2
    inv_fact = [1.0 / math.factorial(k) for k in range(nfact)]
    ends = []
    for name, es in (("head", data.head), ("tail", data.tail)):
        if es is None:
            continue
        if es.analytic:
            ends.append({"name": name, "width": number(es.width), "alpha": "0.0",
                         "analytic": True, "coeffs": _array(es.coeffs), "inv_gamma": None,
                         "terms": str(len(es.coeffs)), "taylor": None,
                         "raw": _array(es.raw),
                         "fact": _array([float(math.factorial(k))
                                         for k in range(len(es.raw))])})
        else:
            k = len(es.coeffs)
            jn = _taylor_terms(es.alpha + k, Z_FRAC)
            with mpmath.workdps(30):
                ig = [float(1 / mpmath.gamma(es.alpha + 1 + i)) for i in range(k + jn + 1)]
            ends.append({"name": name, "width": number(es.width), "alpha": number(es.alpha),
                         "analytic": False, "coeffs": _array(es.coeffs),
                         "inv_gamma": _array(ig), "terms": str(k), "taylor": str(jn)})
    return {
        "qt": graded_tail(data),
        "breakpoints_code": _breakpoints(data.breakpoints),
        "panel_a": _array([p.a for p in data.panels]),
        "panel_w": _array([p.w for p in data.panels]),
        "panel_c": [_array(p.coeffs, indent=4) for p in data.panels],
        "inv_fact": _array(inv_fact),
        "taylor_terms": _ints(jt),
        "taylor_terms_1": _ints([_taylor_terms(k, 1.0) for k in range(k_int + 1)]),
        # J for |z| <= min(2**b, k), b = 0..ceil(log2(k_int)): fewer terms when the call's
        # largest |z| is small (the same convergence rule as taylor_terms).
        "taylor_bands": [_ints([_taylor_terms(k, min(2.0 ** b, max(k, 1)))
                                for b in range(max(1, math.ceil(math.log2(max(k_int, 2)))) + 1)])
                         for k in range(k_int + 1)],
        "ends": {e["name"]: e for e in ends},
        "gamma_max": number(data.gamma_max) if data.gamma_max else None,
        "tail_re": number(TAIL_RE),
        # Calls of up to this many pairs take the small-call path (plain complex arithmetic
        # per pair; measured faster than the array path up to about 64 pairs with 8 panels,
        # only for a few pairs with the arc's 120 panels).
        "small": str(SMALL_PAIRS if len(data.panels) <= 16 else SMALL_PAIRS_MANY),
    }


class Reference:
    """Φ(γ, s) and its condition numbers by quadrature of the defining integral.

    Split at the breakpoints and into sub-intervals of phase ≤ 3, each done by a 40-node
    Gauss–Legendre rule (tanh-sinh for a shape with an algebraic end, whose branch point
    may lie just beyond s); in
    the left half-plane the integrand is negligible (e^{−150}) further than 150/|Re γ|
    below s. The precision is raised until two evaluations 15 digits apart agree to 25
    digits. It is the generator's gate, not the test suite's reference
    (``tests/reference.py``).
    """

    def __init__(self, pieces, singular=(False, False), width=None):
        self.pieces = [(sympy.lambdify(xi, p.expr, "mpmath"), p.lo, p.hi) for p in pieces]
        self.singular = singular
        self.width = width     # sub-intervals at most this wide (a narrow Gaussian)
        self._rules = {}

    def _rule(self, dps):
        if dps not in self._rules:
            with mpmath.workdps(dps):
                self._rules[dps] = mpmath.mp.gauss_quadrature(40, "legendre")
        return self._rules[dps]

    def _integrals(self, g, s, dps, slope=False):
        nodes, weights = self._rule(dps)
        with mpmath.workdps(dps):
            g = mpmath.mpc(g)
            s = mpmath.mpf(s)
            i0 = i1 = mpmath.mpc(0)
            for f, lo, hi in self.pieces:
                a, b = mpmath.mpf(sympy.N(lo, dps)), mpmath.mpf(sympy.N(hi, dps))
                b = min(b, s)
                if g.real < 0:
                    a = max(a, s - 150 / abs(g.real))
                if b <= a:
                    continue
                n = max(1, int(abs(g) * float(b - a) / 3))
                if self.width:
                    n = max(n, int(math.ceil(float(b - a) / self.width)))
                pts = mpmath.linspace(a, b, n + 1)
                for lo_, hi_ in zip(pts[:-1], pts[1:]):
                    if any(self.singular):   # an algebraic end, maybe just beyond s
                        i0 += mpmath.quad(lambda t, f=f: mpmath.exp(g * (s - t)) * f(t),
                                          [lo_, hi_])
                        if slope:
                            i1 += mpmath.quad(
                                lambda t, f=f: (s - t) * mpmath.exp(g * (s - t)) * f(t),
                                [lo_, hi_])
                        continue
                    half, mid = (hi_ - lo_) / 2, (hi_ + lo_) / 2
                    for x, w in zip(nodes, weights):
                        t = mid + half * x
                        v = w * half * mpmath.exp(g * (s - t)) * f(t)
                        i0 += v
                        if slope:
                            i1 += (s - t) * v
            return g * i0, i0 + g * i1

    def __call__(self, g, s):
        """(Φ, max(1, κ_γ, κ_s)) at the exact double values g, s."""
        g, s = complex(g), float(s)
        if g == 0 or s == 0:
            return 0j, 1.0
        dps = 30 + int(2 * max(0.0, math.log10(abs(g))))
        while True:
            v1, _ = self._integrals(g, s, dps)
            v2, _ = self._integrals(g, s, dps + 15)
            if abs(v1 - v2) <= mpmath.mpf(10) ** -25 * abs(v2) or dps > 400:
                break
            dps *= 2
        _, d2 = self._integrals(g, s, dps, slope=True)
        with mpmath.workdps(dps):
            r_s = self._shape(s)
            gm = mpmath.mpc(g)
            k_g = abs(gm * d2 / v2)
            k_s = abs(s * gm * (v2 + r_s) / v2)
        return complex(v2), float(max(1, k_g, k_s))

    def _shape(self, s):
        for f, lo, hi in self.pieces:
            if float(sympy.N(lo)) <= s <= float(sympy.N(hi)):
                return mpmath.re(f(mpmath.mpf(s)))
        raise ValueError(s)


def check_points(breakpoints, seed=3):
    """A small stress set of (γ, s) pairs for the generator's gate."""
    rng = np.random.default_rng(seed)
    a = 10 ** rng.uniform(-10, 2.5, 24)
    g = list(a * np.exp(1j * rng.uniform(np.pi / 2, 1.5 * np.pi, 24)))
    g += list(1j * 10 ** rng.uniform(-6, 2.5, 6)) + [-1e4, 2j * np.pi + 1e-9, 4j * np.pi, 300j]
    pairs = []
    for k, z in enumerate(g):
        ss = [1.0, 10 ** rng.uniform(-12, -1), rng.uniform(0, 1), 1 - 10 ** rng.uniform(-10, -1)]
        b = breakpoints[1 + k % (len(breakpoints) - 1)]
        ss.append(min(1.0, b * (1 + rng.choice([-1, 1]) * 10 ** rng.uniform(-12, -3))))
        pairs += [(z, v) for v in ss]
    return pairs


def self_check(module, data, pairs=None, pieces=None, width=None, reference=None):
    """Worst err / (max(1, κ_γ, κ_s) ε) of ``module.phi_partial`` over ``pairs``
    (``width``: the reference's widest sub-interval, for a narrow Gaussian; ``reference``:
    the reference class, :class:`Reference` by default — the generator's gate passes
    :class:`dafgen.codegen.partial_gate.FastReference`, which gives the same doubles)."""
    pairs = pairs or check_points(data.breakpoints)
    ref = (reference or Reference)(pieces if pieces is not None else data.pieces_source,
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
                err = abs(val - r) / abs(r) / (kappa * EPS)
            worst = max(worst, err if err == err else math.inf)
    return worst
