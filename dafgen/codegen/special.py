"""Φ in closed form with a special function: Gaussian pieces, through a scaled erfc.

Applies to one analytic piece r̃(ξ) = A·e^{−a(ξ−c)²} + B on [0, 1] (a > 0; A, B, a, c
constants, found exactly by sympy: one ``exp`` of a quadratic polynomial in ξ, linear in
that exponential). Completing the square in Eq. (13),

    γ∫₀¹ e^{γ(1−ξ)} e^{−a(ξ−c)²} dξ = γ √π/(2√a) e^{γ(1−c)+γ²/(4a)} [erf t₁ − erf t₀],
    t₀ = −s₀ + γ/(2√a),  t₁ = t₀ + √a,  s₀ = √a·c,  s₁ = √a·(1−c).

Printed as it stands this overflows (e^{γ²/(4a)}) and cancels (erf t₁ − erf t₀, and the
end terms against B(e^γ − 1)), so it is rewritten, with g₀ = e^{−as₀²/a}, g₁ = e^{−as₁²/a}
(the Gaussian at the ends), e(t) = √π·erfcx(t) and f(t) = 1 − t·e(t) (both for Re t ≥ 0,
where |e| ≤ √π and f ~ 1/(2t²) is small), as::

    Φ = r̃(0)e^γ − r̃(1) + A g₁·[f(t₁) + s₁e(t₁)]            (Re t₁ ≥ 0; else τ = −t₁:
                                                             A g₁·[f(τ) − s₁e(τ)])
        + e^γ A g₀·[s₀e(t₀) − f(t₀)]                        (Re t₀ ≥ 0; else τ = −t₀:
                                                             −e^γ A g₀·[f(τ) + s₀e(τ)])
        + A √π (γ/√a) e^{γ(1−c)+γ²/(4a)}                    (only when Re t₀ < 0 ≤ Re t₁).

The terms B(e^γ − 1) and the leading parts ±A g·1 of γ·(end terms) cancel analytically
(that is what f is for); no exponential is larger than e^{Re γ} or e^{max E} over the
straddle strip (refused when that could overflow), and Re γ > 700 goes through logarithms.

scipy.special.wofz is NOT used: it is off by up to ~170 ulps for 3 ≲ |z| ≲ 7 (measured
against mpmath), far above the bar. e and f are evaluated by the generated module itself:
for 0 ≤ Re t < 7, |Im t| < 7 by degree-20 Taylor polynomials about the centres
((i + ½) + (j + ½)i)/2 of a grid of cells of side ½ on [0, 7] × [0, 7] (conjugate symmetry
for Im t < 0), coefficients from mpmath at 40 digits through the exact recurrence
(k+1)e_{k+1} = 2t_c e_k + 2e_{k−1}; the truncation error falls like (2ρ²)^{k/2}/√k! with
the cell radius ρ, so cells of side ½ (ρ = √2/4) need degree 20 where unit cells needed 30
(worst 2.3 ε, measured below with the cell corners; degree 18 misses the 4 ε check), and one
coefficient row is gathered per Horner step (a (degree, n) gather does not stay in cache;
1.5x faster for the same degree). For
|t| ≥ 7 (the rest of Re t ≥ 0) by the asymptotic series e = (1 − f)/t,
f = Σ_{k≥1} (−1)^{k+1} (2k−1)!! (2t²)^{−k}, with fewer terms for larger |t| (no division per
term; the Laplace continued fraction that covered 6 ≤ Re t, |t| < 7 before 2026-12-15
cost 24 divisions per value). Both are checked against mpmath here before anything is
written; the assembled Φ is self-checked against 30-digit quadrature of Eq. (13).
"""


import mpmath
import numpy as np
import sympy

from dafgen.codegen.erfcx import (  # noqa: F401  (table names re-exported for the tests)
    ASYMPTOTIC_BANDS,
    CELL,
    DEGREE,
    E_CELLS,
    F_MAX,
    NCELL,
    REACH,
    TABLE_DPS,
    _e_cell,
    _real_row,
    _row,
    _tuple,
    erfcx_code,
    erfcx_table,
)
from dafgen.codegen.fallback import BAR, EPS, R_S_CANDIDATES, Fallback, _score
from dafgen.codegen.printer import number
from dafgen.codegen.safe_expr import ShapeError
from dafgen.codegen.series import SCORE_SLACK, choose_radius
from dafgen.codegen.symbols import xi

MAX_EXPONENT = 600.0     # refuse shapes whose straddle exponent could exceed this
OUTER_ESTIMATE = 2.0     # error of the outer formula over max(1, kappa) eps (for the series radius)


def _constant(expr, where):
    """``expr`` if it does not depend on ξ (checked at 40 digits on seven points), else None."""
    expr = sympy.simplify(expr)
    if not expr.has(xi):
        return expr
    vals = [sympy.N(expr.subs(xi, sympy.Rational(k, 7)), 40) for k in range(1, 8)]
    if any(not v.is_number for v in vals):
        return None
    if max(abs(v - vals[0]) for v in vals) > 1e-35 * max(1, abs(vals[0])):
        return None
    return expr.subs(xi, sympy.Rational(1, 2))


def gaussian_parts(valid):
    """(A, B, a, c) as sympy numbers when r̃ = A e^{−a(ξ−c)²} + B on one piece [0, 1], else
    None. Found from r̃''/r̃' = 1/(ξ − c) − 2a(ξ − c), which sympy reduces to a rational
    function exactly when r̃ is such a Gaussian; A and B are then checked to be constants."""
    if len(valid.pieces) != 1:
        return None
    p = valid.pieces[0]
    if p.lo != 0 or p.hi != 1:
        return None
    return gaussian_piece(p.expr)


def gaussian_piece(r):
    """(A, B, a, c) when the expression ``r`` is A e^{−a(ξ−c)²} + B (a > 0), else None."""
    if not r.has(sympy.exp):
        return None
    r1 = sympy.diff(r, xi)
    rho = sympy.cancel(sympy.powsimp(sympy.expand(sympy.diff(r1, xi) / r1), combine="exp"))
    if rho.has(sympy.exp) or not rho.is_rational_function(xi):
        return None
    num, den = sympy.fraction(sympy.together(rho))
    den = sympy.Poly(den, xi)
    if den.degree() != 1:
        return None
    c = -den.all_coeffs()[1] / den.all_coeffs()[0]
    pq = sympy.Poly(sympy.cancel(rho * (xi - c)), xi) if sympy.cancel(
        rho * (xi - c)).is_polynomial(xi) else None
    if pq is None or pq.degree() != 2:
        return None
    a = -pq.all_coeffs()[0] / 2
    if sympy.expand(pq.as_expr() - (1 - 2 * a * (xi - c) ** 2)) != 0 or not sympy.N(a) > 0:
        return None
    g = sympy.exp(-a * (xi - c) ** 2)
    A = _constant(r1 / (-2 * a * (xi - c) * g), "A")
    if A is None:
        return None
    B = _constant(r - A * g, "B")
    if B is None or not all(v.is_number for v in (A, B, a, c)):
        return None
    return A, B, a, c


PANEL_SIGMAS = 0.9   # phi_partial's Taylor panels: widest panel 0.9/sqrt(a) (~1.3 sigma)
REFINE_A = 20        # phi_partial's closed-form refinement for a > REFINE_A (sigma < 0.158 b)


def wants_refine(valid):
    """True when phi_partial gets the closed form where it holds (``_pp_refine``): narrow
    Gaussians, a > REFINE_A. The panels' loss grows like e^{a(s-c)^2} against κ_s ~ 2a s|s-c|
    (worst 11 x the bar unit at a = 50; 1.3 at the library's a = 12.5, where the refinement
    would only cost time: phi_partial 1.4-2.2 x slower on the bench layouts)."""
    return float(sympy.N(gaussian_parts(valid)[2])) > REFINE_A


def panel_width(valid):
    """Widest Taylor panel of phi_partial for a Gaussian piece: 0.9/√a (σ = 1/√(2a)), so
    that the panels' series converge as they do for a = 50 with the default 1/8 (a = 200,
    σ = b/20, needs 1/16; the default fails to converge there)."""
    a = gaussian_parts(valid)[2]
    return float(PANEL_SIGMAS / sympy.sqrt(sympy.N(a, 30)))


def applies(valid):
    return gaussian_parts(valid) is not None


def runtime_code(consts):
    """The code of ``_erfcx_f`` and ``_outer`` (numpy only) for the constants ``consts``."""
    out = [erfcx_code(), ""]
    for key in ("A", "AG0", "AG1", "R0", "R1", "RA", "S0", "S1", "C1", "INV4A", "ASQ", "B0"):
        out.append(f"_G_{key} = {number(consts[key])}")
    out += [
        "", "",
        "def _gauss(g):",
        "    # Phi outside the series disk: the scaled erfc form (module docstring of",
        "    # dafgen/codegen/special.py). The e^g side only where it can reach 2^-60 of the",
        "    # rest (its size is at most e^Re(g) * _G_B0); Re(g) > 700 in logarithms.",
        "    t0 = g * (0.5 / _G_RA) - _G_S0",
        "    t1 = t0 + _G_RA",
        "    p0 = t0.real >= 0",
        "    p1 = t1.real >= 0",
        "    sg = np.where(p1, 1.0, -1.0)",
        "    e1, f1 = _erfcx_f(t1 * sg)",
        "    # AG1*(f1 + S1*e1) (Re t1 >= 0), AG1*(f1 - S1*e1) (else: e1, f1 at -t1)",
        "    out = (_G_AG1 * _G_S1 * sg) * e1",
        "    out += _G_AG1 * f1",
        *(["    out -= _G_R1"] if consts["R1"] else []),
        "    mid = np.flatnonzero(p1 & ~p0)",
        "    if mid.size:",
        "        z = g[mid]",
        "        out[mid] += _G_ASQ * z * np.exp(z * (_G_C1 + z * _G_INV4A))",
        "    with np.errstate(over='ignore', invalid='ignore', under='ignore'):",
        "        # e^Re(g) * B0 <= 2^-60 |out|, squared (no hypot); the exponent clipped at -300",
        "        # (only ever overstates e^Re(g); exp is 2.5x slower where it underflows) and",
        "        # |out|^2 capped at 1e300 (only ever understates it: an overflow to inf beside an",
        "        # infinite e^(2 Re g) would skip the e^g side where it is all of Phi)",
        "        need = ~(np.exp(np.maximum(2.0 * g.real, -300.0)) * (_G_B0 * _G_B0)",
        "                 <= 7.52316384526264e-37",
        "                 * np.minimum(out.real * out.real + out.imag * out.imag, 1e300))",
        "    m = np.flatnonzero(need)",
        "    if m.size:",
        "        z = g[m]",
        "        sq = np.where(p0[m], 1.0, -1.0)",
        "        e0, f0 = _erfcx_f(t0[m] * sq)",
        "        # AG0*(S0*e0 - f0) (Re t0 >= 0), -AG0*(f0 + S0*e0) (else: e0, f0 at -t0)",
        "        end0 = (_G_AG0 * _G_S0 * sq) * e0",
        "        end0 -= _G_AG0 * f0",
        *(["        end0 += _G_R0"] if consts["R0"] else []),
        "        big = z.real > 700.0",
        "        if big.any():",
        "            with np.errstate(divide='ignore'):",
        "                side = np.where(big, np.exp(z + np.log(end0)), np.exp(z) * end0)",
        "        else:",
        "            side = np.exp(z) * end0",
        "        out[m] += side",
        "    return out",
        "", "",
        "def _outer(g):",
        "    out = _gauss(g)",
        "    # Phi is real for real gamma: drop the rounding-level imaginary part.",
        "    out.imag[g.imag == 0] = 0.0",
        "    return out",
        "", "",
        "_outer_large = _outer",
    ]
    return "\n".join(out)


PP_K = 2.0   # phi_partial: closed form where its terms sum to <= PP_K max(1, kappa_s) |value|


def partial_code(consts):
    """The code of ``_pp_refine`` (numpy only): Φ(γ, s) by the same scaled-erfc form with the
    upper limit s, replacing the Taylor panels' value where its terms do not cancel.

    With t_s = t₀ + √a·s, σ_s = √a(s − c) (signed), g_s = e^{−σ_s²}:

        Φ(γ, s) = r̃(0)e^{γs} − r̃(s) + A g_s·[f(t_s) + σ_s e(t_s)]      (Re t_s ≥ 0; else
                  τ = −t_s: A g_s·[f(τ) − σ_s e(τ)]) + e^{γs}·(the t₀ term of Φ)
                  + A√π(γ/√a)·e^{γ(s−c)+γ²/(4a)}                          (Re t₀ < 0 ≤ Re t_s).

    A g_s and r̃(s) are formed from the nearer end where s is far from c (s < c/2:
    A g₀ e^{x₀}, r̃(0) + A g₀ expm1(x₀), x₀ = a s(2c − s); s > (1+c)/2: the same from 1 with
    x₁ = a(1 − s)(1 + s − 2c)), else directly (s − c is exact there, Sterbenz), so that
    their rounding stays within the shape's own condition number in s. The Taylor panels
    lose digits exactly where |Φ(γ, s)| ≪ max r̃ (large |γ| near the imaginary axis:
    Φ ≈ −r̃(s)); there these terms do not cancel, and the closed form is taken wherever the
    sum of their magnitudes is at most PP_K·max(1, κ_s)·|Φ|, κ_s = |sγ(Φ + r̃(s))/Φ| (the
    exact ∂Φ/∂s = γ(Φ + r̃(s)); κ_s ≤ κ, so the error, ≲ 2.2 ε × that ratio plus rounding,
    stays within the bar 8 ε max(1, κ)); the generator's gate measures the result.
    """
    out = ["", ""]
    for key in ("CC", "AA", "BB", "LO", "HI"):
        out.append(f"_G_{key} = {number(consts[key])}")
    out += [
        f"_PP_K = {number(PP_K)}   # closed form where sum |terms| <= _PP_K*max(1, kappa_s)|Phi|",
        "", "",
        "def _pp_closed(g, x):",
        "    # (Phi(gamma, s), sum of the magnitudes of its terms, r(s)) by the scaled erfc form",
        "    # with upper limit s (dafgen/codegen/special.py, partial_code), 0 < s < 1,",
        "    # Re(g*s) <= 600.",
        "    t0 = g * (0.5 / _G_RA) - _G_S0",
        "    ts = t0 + _G_RA * x",
        "    sg = _G_RA * x - _G_S0",
        "    d = x - _G_CC",
        "    ag = _G_A * np.exp(-_G_AA * d * d)",
        "    rs = ag + _G_BB",
        "    lo = np.flatnonzero(x < _G_LO)",
        "    if lo.size:",
        "        u = x[lo]",
        "        x0 = _G_AA * u * (2.0 * _G_CC - u)",
        "        ag[lo] = _G_AG0 * np.exp(x0)",
        "        rs[lo] = _G_R0 + _G_AG0 * np.expm1(x0)",
        "    hi = np.flatnonzero(x > _G_HI)",
        "    if hi.size:",
        "        u = x[hi]",
        "        x1 = _G_AA * (1.0 - u) * (1.0 + u - 2.0 * _G_CC)",
        "        ag[hi] = _G_AG1 * np.exp(x1)",
        "        rs[hi] = _G_R1 + _G_AG1 * np.expm1(x1)",
        "    p0 = t0.real >= 0",
        "    p1 = ts.real >= 0",
        "    e1, f1 = _erfcx_f(np.where(p1, ts, -ts))",
        "    se = sg * e1",
        "    out = ag * np.where(p1, f1 + se, f1 - se) - rs",
        "    size = np.abs(ag) * (np.abs(f1) + np.abs(se)) + np.abs(rs)",
        "    mid = np.flatnonzero(p1 & ~p0)",
        "    if mid.size:",
        "        z = g[mid]",
        "        v = _G_ASQ * z * np.exp(z * (d[mid] + z * _G_INV4A))",
        "        out[mid] += v",
        "        size[mid] += np.abs(v)",
        "    e0, f0 = _erfcx_f(np.where(p0, t0, -t0))",
        "    s0e = _G_S0 * e0",
        "    w = np.exp(g * x)",
        "    out += w * (_G_AG0 * np.where(p0, s0e - f0, -(f0 + s0e)) + _G_R0)",
        "    size += np.abs(w) * (abs(_G_AG0) * (np.abs(f0) + np.abs(s0e)) + abs(_G_R0))",
        "    return out, size, rs",
        "", "",
        "def _pp_refine(g, x, out):",
        "    # phi_partial's values (1-d pairs g, x; out written in place) replaced by the closed",
        "    # form where its terms do not cancel (size <= _PP_K * |value|); s = 0 and s = 1",
        "    # (phi itself) and non-finite or zero gamma are left as they are.",
        "    with np.errstate(all='ignore'):",
        "        m = np.flatnonzero((x > 0.0) & (x < 1.0) & (g != 0) & np.isfinite(g)",
        "                           & (g.real * x <= 600.0))",
        "        if m.size:",
        "            v, size, rs = _pp_closed(g[m], x[m])",
        "            # err ~ 2.2 eps * size/|Phi| against the bar 8 eps * max(1, kappa), and",
        "            # kappa >= kappa_s = |s*gamma*(Phi + r(s))/Phi| (dPhi/ds = gamma*(Phi + r))",
        "            ks = np.abs(x[m] * g[m] * (v + rs))",
        "            ok = size <= _PP_K * np.maximum(np.abs(v), ks)",
        "            out[m[ok]] = v[ok]",
    ]
    return "\n".join(out)


def series_about_zero(quadrature, outer_error, symmetric):
    """(branch, score) of the moment series about 0: the LARGEST radius of R_S_CANDIDATES
    whose estimated error is within SCORE_SLACK of the best (choose_radius takes the
    smallest, right where the outer formula is cheap; here one outer value costs ~6 series
    values, so a wider disk is faster at no cost in accuracy: library gaussian, radius
    7.66 instead of 2, estimate 4.4 instead of 4.2 x max(1, kappa) eps)."""
    _, _, table = choose_radius(quadrature, 0, R_S_CANDIDATES, outer_error, symmetric)
    best = min(max(s, o) for _, s, o in table)
    radius = max(r for r, s, o in table if max(s, o) <= SCORE_SLACK * best)
    zero, score, _ = choose_radius(quadrature, 0, [radius], outer_error, symmetric)
    return zero, score


def _check_table(where):
    """e and f of the generated code against mpmath on the cells, the seam and the CF bands."""
    ns = {"np": np}
    exec(runtime_code(_dummy_consts()), ns)   # noqa: S102 - our own generated code
    rng = np.random.default_rng(13)
    r = np.concatenate([rng.uniform(0, REACH + 3, 300), np.geomspace(REACH, 1e6, 120)])
    th = rng.uniform(-np.pi / 2, np.pi / 2, r.size)
    th[::7] = np.pi / 2
    th[1::7] = -np.pi / 2
    th[2::7] = 0.0
    t = r * np.exp(1j * th)
    t.real = np.maximum(t.real, 0.0)
    # the cell corners, where the Taylor remainder is largest (|h| = sqrt(2)/4); with unit
    # cells degree 26 passed the random points at 2.5 eps but was 7.6 eps off there
    corner = np.array([complex((i + di) * CELL, (j + dj) * CELL) for i in range(NCELL)
                       for j in range(NCELL) for di in (1e-12, 1 - 1e-12)
                       for dj in (1e-12, 1 - 1e-12)])
    t = np.concatenate([t, corner, np.conj(corner)])
    edge = rng.uniform(0, REACH, 40)       # both sides of the cell/series seams
    t = np.concatenate([t, REACH * (1 - 1e-12) + 1j * edge, REACH * (1 + 1e-12) + 1j * edge,
                        edge + 1j * REACH * (1 - 1e-12), edge + 1j * REACH * (1 + 1e-12),
                        REACH * np.exp(1j * rng.uniform(0, np.pi / 2, 40)) * (1 + 1e-12)])
    e, f = ns["_erfcx_f"](t)
    worst = 0.0
    with mpmath.workdps(TABLE_DPS):
        sp = mpmath.sqrt(mpmath.pi)
        for tt, ee, ff in zip(t, e, f):
            u = mpmath.mpc(tt.real, tt.imag)
            ex = sp * mpmath.erfc(u) * mpmath.exp(u * u)
            fx = 1 - u * ex
            worst = max(worst, float(abs(ee - ex) / abs(ex)), float(abs(ff - fx) / abs(fx)))
    grid = np.concatenate([np.linspace(0, 30, 301)[:, None] + 1j * np.linspace(-60, 60, 601)]
                          ).ravel()
    fmax = float(np.max(np.abs(ns["_erfcx_f"](grid)[1])))
    if not fmax <= F_MAX:
        raise ShapeError(f"{where}: max |f| on Re t >= 0 is {fmax:.3g} > F_MAX = {F_MAX}")
    if not worst <= 4 * EPS:
        raise ShapeError(f"{where}: the scaled erfc evaluator misses 4 eps ({worst:.3g})")
    return worst / EPS


def _dummy_consts():
    return {k: 1.0 for k in ("A", "AG0", "AG1", "R0", "R1", "RA", "S0", "S1", "C1", "INV4A",
                             "ASQ", "B0")}


def constants(parts, where):
    A, B, a, c = parts
    with mpmath.workdps(40):
        Am, Bm, am, cm = (mpmath.mpf(sympy.N(v, 45)) for v in (A, B, a, c))
        ra = mpmath.sqrt(am)
        g0 = mpmath.exp(-am * cm**2)
        g1 = mpmath.exp(-am * (1 - cm) ** 2)
        # Largest real part of the straddle exponent E = g(1-c) + g^2/(4a) over the strip
        # where Re t0 < 0 <= Re t1, i.e. 2a(c-1) <= Re g < 2ac (Re g^2 <= (Re g)^2).
        x = [2 * am * (cm - 1), 2 * am * cm]
        top = max(abs(v) * abs(1 - cm) + v * v / (4 * am) for v in x)
        if top > MAX_EXPONENT:
            raise ShapeError(f"{where}: the Gaussian is too narrow for the scaled erfc route "
                             f"(exponent up to {float(top):.3g} > {MAX_EXPONENT:g})")
        # |e^g side| <= e^Re(g) (|r(0)| + |A g0| (max|f| + s0 max|e|)) over Re t >= 0, with
        # |e| <= sqrt(pi) (|erfcx| <= 1 there) and max|f| measured (F_MAX, doubled).
        b0 = abs(Am * g0 + Bm) + abs(Am * g0) * (2 * F_MAX + ra * cm * mpmath.sqrt(mpmath.pi))
        # r(0), r(1): exactly 0 for a validated shape; the 40-digit residue (~1e-42) of
        # A g + B must not be kept, or it would be all of Phi at |gamma| ~ 1e300.
        r0, r1 = (Am * g + Bm for g in (g0, g1))
        r0, r1 = (0.0 if abs(v) < 1e-25 else float(v) for v in (r0, r1))
        return {"CC": float(cm), "AA": float(am), "BB": float(Bm), "LO": float(cm / 2),
                "HI": float((1 + cm) / 2),
                "B0": float(2 * b0), "A": float(Am), "AG0": float(Am * g0), "AG1": float(Am * g1),
                "R0": r0, "R1": r1, "RA": float(ra),
                "S0": float(ra * cm), "S1": float(ra * (1 - cm)), "C1": float(1 - cm),
                "INV4A": float(1 / (4 * am)), "ASQ": float(Am * mpmath.sqrt(mpmath.pi) / ra)}


class AdaptiveExact:
    """Φ(γ) (``phi``) and (Φ, κ) (``phi_and_kappa``) of a subclass's ``_value(z, dps)`` at
    adaptive mpmath precision: doubled until two evaluations 20 digits apart agree to 28
    digits; κ = |γΦ′/Φ| from a central difference at 40 more digits."""

    def phi(self, z, dps=40):
        while True:
            v1, v2 = self._value(z, dps), self._value(z, dps + 20)
            if abs(v1 - v2) <= mpmath.mpf(10) ** -28 * abs(v2):
                return v2, dps + 20
            dps *= 2

    def phi_and_kappa(self, z):
        v, dps = self.phi(z)
        with mpmath.workdps(dps + 40):
            h = mpmath.mpf(10) ** -15 * max(1, abs(z))
            g = mpmath.mpc(z)
            d = (self._value(g + h, dps + 40) - self._value(g - h, dps + 40)) / (2 * h)
            return complex(v), float(abs(g * d / v))


class _ExactErf(AdaptiveExact):
    """Φ and κ from the erf form at adaptive mpmath precision: erf t₁ − erf t₀ taken as an
    erfc difference on the side where erfc is small, mpmath having no exponent range limit;
    the cancellations the runtime form avoids analytically are paid for in digits (the
    precision is raised until two evaluations 20 digits apart agree to 28 digits)."""

    def __init__(self, parts):
        self.parts = [sympy.N(v, 80) for v in parts]

    def _value(self, g, dps):
        with mpmath.workdps(dps):
            A, B, a, c = (mpmath.mpf(str(v)) for v in self.parts)
            g = mpmath.mpc(g)
            ra = mpmath.sqrt(a)
            t0 = -ra * c + g / (2 * ra)
            t1 = t0 + ra
            if t0.real >= 0:          # erf difference as erfc on the side where it is small
                d = mpmath.erfc(t0) - mpmath.erfc(t1)
            elif t1.real <= 0:
                d = mpmath.erfc(-t1) - mpmath.erfc(-t0)
            else:
                d = mpmath.erf(t1) - mpmath.erf(t0)
            i = (mpmath.sqrt(mpmath.pi) / (2 * ra) * mpmath.exp(g * (1 - c) + g * g / (4 * a))
                 * d)
            return g * A * i + B * mpmath.expm1(g)


def zero_and_check_points(quadrature, symmetric, log, seed, n):
    """The series about 0 (:func:`series_about_zero`, the outer form's error taken as
    OUTER_ESTIMATE) and the self-check points outside it: ``n`` magnitudes from its radius
    to 1e4 at random angles of the left half-plane, on the imaginary axis, next to and on
    the negative real axis, and in the strip 0 ≤ Re γ ≤ 3."""
    def outer_error(z, phi, dphi):
        return np.full(np.shape(z), OUTER_ESTIMATE)

    zero, score = series_about_zero(quadrature, outer_error, symmetric)
    log(f"series about 0: radius {zero.radius:.3g}, {len(zero.coeffs)} terms, estimated "
        f"error {score:.2g} x max(1, kappa) eps")
    rng = np.random.default_rng(seed)
    mags = np.geomspace(zero.radius, 1e4, n)
    pts = mags * np.exp(1j * rng.uniform(np.pi / 2, np.pi, mags.size))
    pts = np.concatenate([pts, 1j * mags, -mags + 1e-3j * mags, -mags,
                          rng.uniform(0, 3, mags.size) + 1j * mags])
    return zero, pts


def series_and_check(code, quadrature, symmetric, exact, log, where, what):
    """The series about 0 for the outer ``code`` (its ``_outer``, executed here), then the
    self-check of ``_outer`` against ``exact.phi_and_kappa`` (an erf form at adaptive
    precision, to |γ| = 1e4) and 30-digit quadrature (|γ| ≤ 20); ShapeError naming
    ``where`` if the bar is missed. Returns the series about 0."""
    ns = {"np": np}
    exec(code, ns)   # noqa: S102 - the code that will be written
    outer = ns["_outer"]

    zero, pts = zero_and_check_points(quadrature, symmetric, log, 2024, 24)
    ref = [exact.phi_and_kappa(complex(v)) for v in pts]
    worst = _score(outer(pts), np.array([v for v, _ in ref]), np.array([k for _, k in ref]))
    # and the unchanged quadrature check where 30 digits suffice (|gamma| <= 20)
    near = pts[np.abs(pts) <= 20]
    qref = np.array([complex(quadrature.phi(complex(v), dps=30)) for v in near])
    qk = np.array([exact.phi_and_kappa(complex(v))[1] for v in near])
    worst = max(worst, _score(outer(near), qref, qk))
    log(f"self-check against {what} at adaptive precision (to |gamma| = 1e4) and 30-digit "
        f"quadrature (|gamma| <= 20): worst error {worst:.2g} x max(1, kappa) eps")
    if not worst <= BAR:
        raise ShapeError(f"{where}: misses the accuracy bar ({worst:.3g} > {BAR} x max(1, "
                         "kappa) eps); not generating it")
    return zero


def prepare(valid, quadrature, symmetric, log, where="<shape>"):
    """Series about 0 and the scaled-erfc closed form outside; checked, or ShapeError."""
    where = f"{where}: special-function route (scaled erfc)"
    parts = gaussian_parts(valid)
    if parts is None:
        raise ShapeError(f"{where}: not a Gaussian piece A*exp(-a*(xi-c)**2) + B")
    A, B, a, c = parts
    log(f"Gaussian piece: A = {float(sympy.N(A)):.17g}, B = {float(sympy.N(B)):.17g}, "
        f"a = {float(sympy.N(a)):.17g}, c = {float(sympy.N(c)):.17g}")
    consts = constants(parts, where)
    werr = _check_table(where)
    log(f"scaled erfc evaluator (Taylor cells + asymptotic series) against mpmath: worst "
        f"{werr:.2g} eps")
    code = runtime_code(consts)
    if wants_refine(valid):      # phi_partial's closed form (build.py wires the call)
        code += "\n" + partial_code(consts)
    zero = series_and_check(code, quadrature, symmetric, _ExactErf(parts), log, where,
                            "the erf form")
    method = (f"closed form with a special function (scaled erfc, evaluated in-module): "
              f"moment series for |gamma| < {zero.radius:.3g}; beyond, the erfc form "
              "rewritten so that nothing cancels or overflows")
    meta = {"kind": '"special function"', "route": '"scaled erfc"',
            "gaussian": f"({consts['A']!r}, {float(sympy.N(a))!r}, {float(sympy.N(c))!r})",
            "taylor_cells": str(NCELL * NCELL), "taylor_degree": str(DEGREE)}
    return Fallback(zero=zero, code=code, method=method, meta=meta)
