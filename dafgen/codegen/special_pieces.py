"""Φ of a shape of several pieces, some of them Gaussian, through the scaled erfc per piece.

Applies when the shape has more than one piece, every piece is either a Gaussian piece
r̃ = A·e^{−a(ξ−c)²} + B (:func:`dafgen.codegen.special.gaussian_piece`) or a polynomial,
and at least one piece is Gaussian: e.g. a flat-bottomed pothole with Gaussian edges.
Shapes with elementary pieces only keep the elementary closed form; anything else goes
where it went before (end expansion or fallback).

## The formula

Per piece [l, h] (integration by parts, and for a Gaussian piece the completed square of
:mod:`~dafgen.codegen.special`),

    γ∫_l^h e^{γ(1−ξ)} r̃ dξ = r̃(l)e^{γ(1−l)} − r̃(h)e^{γ(1−h)}
                             + U(h)e^{γ(1−h)} − U(l)e^{γ(1−l)} + S,

* polynomial piece P: U(x) = −Σ_{k≥1} P^{(k)}(x) γ^{−k} (finite), S = 0;
* Gaussian piece, t(x) = γ/(2√a) + σ(x), σ(x) = √a(x − c), g(x) = e^{−σ(x)²},
  e(t) = √π erfcx(t), f(t) = 1 − t e(t):
  U(x) = A g(x)[f(t) + σ e(t)] (Re t ≥ 0), A g(x)[f(τ) − σ e(τ)] with τ = −t (Re t < 0);
  S = A√π(γ/√a)·e^{γ(1−c)+γ²/(4a)} only when Re t(l) < 0 ≤ Re t(h).

r̃ is continuous (validate), so the first two terms telescope over the pieces to
r̃(0)e^γ − r̃(1) exactly (the O(1) parts that cancel are never formed), and

    Φ = r̃(0)e^γ − r̃(1) + Σ_j e^{γ(1−x_j)} C_j(γ) + Σ_i S_i,
    C_j = U_left(x_j) − U_right(x_j)   (the piece ending at x_j minus the one starting there),

with the polynomial parts of C_j combined exactly (jumps of the derivatives, sympy at 40
digits) and the Gaussian parts evaluated by the module's own scaled erfc
(:func:`dafgen.codegen.special.erfcx_code`, ≤ 4 ε against mpmath, checked before writing).
Re(γ(1 − x_j)) > 700 goes through logarithms; the straddle exponent is bounded at
generation time (refused above special.MAX_EXPONENT). The terms are summed by decreasing
weight (x_j = 1 and the straddles first, then decreasing x_j), and a term e^{γ(1−x_j)}C_j
is skipped, with all after it, where the bound Σ_{k≥j} e^{Re γ(1−x_k)}B_k (|C_k| ≤ B_k) of
what is left is at most 2^-60 of the sum so far (:func:`runtime_code`): far into the left
half-plane only the terms at ξ = 1 are evaluated (flat pothole with Gaussian edges:
7.5 np.exp per value on the DAF benchmark's points instead of 11.9, with the degree-20
evaluator of 2026-12-15).

## Checks before anything is written

The assembled Φ (moment series about 0 inside its disk, the formula above outside)
against the un-rewritten erf form per piece at adaptive mpmath precision (raised until two
evaluations 20 digits apart agree to 28 digits) out to |γ| = 1e4, and 30-digit quadrature
of Eq. (13) for |γ| ≤ 20: worst error ≤ 8 ε max(1, κ), or ShapeError.
"""

import math

import mpmath
import sympy

from dafgen.codegen import special
from dafgen.codegen.fallback import Fallback
from dafgen.codegen.printer import number
from dafgen.codegen.safe_expr import ShapeError
from dafgen.codegen.symbols import xi


def classify(valid):
    """Per piece ("gauss", (A, B, a, c)) or ("poly", sympy.Poly), or None when the route
    does not apply (one piece, a piece of another kind, or no Gaussian piece)."""
    if len(valid.pieces) < 2:
        return None
    out = []
    for p in valid.pieces:
        expr = p.expr
        if expr.is_polynomial(xi):
            out.append(("poly", sympy.Poly(expr, xi)))
            continue
        parts = special.gaussian_piece(expr)
        if parts is None:
            return None
        out.append(("gauss", parts))
    if not any(kind == "gauss" for kind, _ in out):
        return None
    return out


def applies(valid):
    return classify(valid) is not None


def _n(v, dps=40):
    return mpmath.mpf(sympy.N(v, dps + 5))


def plan(valid, where):
    """Constants of the formula: breakpoints with their polynomial coefficients D_k and
    Gaussian ends, the Gaussian pieces' straddle data, r̃(0) and r̃(1)."""
    kinds = classify(valid)
    pieces = valid.pieces
    xs = [p.lo for p in pieces] + [pieces[-1].hi]
    with mpmath.workdps(40):
        gauss = []
        for i, (kind, data) in enumerate(kinds):
            if kind != "gauss":
                gauss.append(None)
                continue
            A, B, a, c = (_n(v) for v in data)
            lo, hi = _n(pieces[i].lo), _n(pieces[i].hi)
            ra = mpmath.sqrt(a)
            # Largest Re of the straddle exponent g(1-c) + g^2/(4a) over its strip
            # Re t(l) < 0 <= Re t(h), i.e. 2a(c-h) <= Re g < 2a(c-l).
            top = max(abs(v) * abs(1 - c) + v * v / (4 * a)
                      for v in (2 * a * (c - hi), 2 * a * (c - lo)))
            if top > special.MAX_EXPONENT:
                raise ShapeError(f"{where}: piece {i + 1} is too narrow a Gaussian for the "
                                 f"scaled erfc route (exponent up to {float(top):.3g} > "
                                 f"{special.MAX_EXPONENT:g})")
            ends = {}
            for name, x in (("lo", lo), ("hi", hi)):
                sig = ra * (x - c)
                ends[name] = (float(sig), float(A * mpmath.exp(-sig * sig)))
            gauss.append({"half": float(1 / (2 * ra)), "ends": ends,
                          "asq": float(A * mpmath.sqrt(mpmath.pi) / ra),
                          "c1": float(1 - c), "inv4a": float(1 / (4 * a)), "a": float(a)})
        bps = []
        for j, x in enumerate(xs):
            d = {}
            for side, i in (("left", j - 1), ("right", j)):
                if not 0 <= i < len(pieces) or kinds[i][0] != "poly":
                    continue
                sign = -1 if side == "left" else 1      # C_j = U_left - U_right, U = -sum P^(k)
                poly = kinds[i][1]
                k = 1
                der = poly.diff(xi)
                while not der.is_zero:
                    d[k] = d.get(k, 0) + sign * sympy.N(der.as_expr().subs(xi, x), 45)
                    der = der.diff(xi)
                    k += 1
            coeffs = [0.0] * (max(d) + 1 if d else 1)
            for k, v in d.items():
                coeffs[k] = float(v)
            while len(coeffs) > 1 and coeffs[-1] == 0.0:
                coeffs.pop()
            bps.append({"x": float(_n(x)), "one_minus_x": float(1 - _n(x)),
                        "left": j - 1 if j >= 1 and kinds[j - 1][0] == "gauss" else None,
                        "right": j if j < len(pieces) and kinds[j][0] == "gauss" else None,
                        "poly": coeffs})
        r0 = sympy.N(pieces[0].expr.subs(xi, 0), 45)
        r1 = sympy.N(pieces[-1].expr.subs(xi, 1), 45)
        # exactly 0 for a validated pothole; a 40-digit residue must not be kept
        r0, r1 = (0.0 if abs(v) < 1e-25 else float(v) for v in (r0, r1))
    return {"gauss": gauss, "bps": bps, "r0": r0, "r1": r1}


def runtime_code(pl):
    """``_outer`` (numpy only) for the plan ``pl``.

    Terms in order of their weight: first the breakpoints at ξ = 1 (weight 1) and the
    straddles, then the others by decreasing x_j with r̃(0)e^γ joined to the one at 0; a
    breakpoint term e^{γ(1−x_j)}C_j and all after it are skipped where their bound
    Σ_{k≥j} e^{Re γ(1−x_k)}·B_k is at most 2^-60 of the sum so far (|C_k| ≤ B_k: per
    Gaussian end |A g|(2 F_MAX + |σ|√π), |e| ≤ √π and |f| ≤ F_MAX on Re t ≥ 0, checked by
    special._check_table; per polynomial part Σ|D_k||γ|^{−k}), so what is skipped is at
    most 2^-60 of the value.
    """
    out = [special.erfcx_code(), "", ""]
    r1 = number(-pl["r1"]) if pl["r1"] else "0.0"
    out += [
        "def _gend(g, half, sig, ag):",
        "    # U(x) at a Gaussian piece's end x (dafgen/codegen/special_pieces.py):",
        "    # t = g/(2 sqrt a) + sig, sig = sqrt(a)*(x - c), ag = A*exp(-sig**2); and Re t >= 0.",
        "    t = g * half + sig",
        "    p = t.real >= 0",
        "    e, f = _erfcx_f(np.where(p, t, -t))",
        "    se = sig * e",
        "    return ag * np.where(p, f + se, f - se)",
        "", "",
        "def _outer(g):",
        "    # Phi = r(0) e^g - r(1) + sum_j e^(g(1 - x_j)) C_j(g) + straddles (module docstring",
        "    # of dafgen/codegen/special_pieces.py); Re(g(1 - x_j)) > 700 in logarithms. The",
        "    # terms with x_j < 1 by decreasing x_j, each (with all after it) skipped where the",
        "    # bound of what is left, sum_k e^(Re(g)(1 - x_k)) B_k, is <= 2^-60 |sum so far|.",
        *(["    u = 1.0 / g"] if any(any(b["poly"]) for b in pl["bps"]) else []),
        f"    out = np.full(g.shape, {r1}, dtype=np.complex128)",
    ]

    def c_lines(b, var, uvar):
        """Lines computing C_j into ``c`` for the breakpoint ``b`` at the values ``var``."""
        lines, terms = [], []
        for side, sign in (("left", "+"), ("right", "-")):
            i = b[side]
            if i is None:
                continue
            gp = pl["gauss"][i]
            sig, ag = gp["ends"]["hi" if side == "left" else "lo"]
            lines.append(f"v{side[0]} = _gend({var}, {number(gp['half'])}, {number(sig)}, "
                         f"{number(ag)})")
            terms.append(f"{sign} v{side[0]}")
        poly = b["poly"]
        if any(poly):
            h = number(poly[-1])
            for k in range(len(poly) - 2, 0, -1):
                h = f"({h}) * {uvar} + {number(poly[k])}" if poly[k] else f"({h}) * {uvar}"
            terms.append(f"+ ({h}) * {uvar}")
        expr = " ".join(terms)
        if not terms:
            return []
        return lines + [f"c = {expr[2:] if expr.startswith('+ ') else expr}"]

    def bound(b):
        """(constant part, polynomial |D_k| list) of the bound B_j of |C_j|."""
        const = 0.0
        for side in ("left", "right"):
            i = b[side]
            if i is None:
                continue
            sig, ag = pl["gauss"][i]["ends"]["hi" if side == "left" else "lo"]
            const += abs(ag) * (2 * special.F_MAX + abs(sig) * math.sqrt(math.pi))
        return const, [abs(v) for v in b["poly"]]

    # 1. the breakpoints at x = 1: weight 1, always
    rest = []
    for b in pl["bps"]:
        lines = c_lines(b, "g", "u")
        if b["one_minus_x"] == 0.0:
            out += ["    " + line for line in lines] + (["    out += c"] if lines else [])
        elif lines or (b["x"] == 0.0 and pl["r0"]):
            rest.append(b)
    # 2. the straddles (Re t(l) < 0 <= Re t(h) of a Gaussian piece)
    for gp in pl["gauss"]:
        if gp is None:
            continue
        lo, hi = gp["ends"]["lo"][0], gp["ends"]["hi"][0]
        out += [
            f"    t = g * {number(gp['half'])}",
            f"    mid = np.flatnonzero(((t + {number(hi)}).real >= 0) & ~((t + {number(lo)})"
            ".real >= 0))",
            "    if mid.size:",
            "        z = g[mid]",
            f"        out[mid] += {number(gp['asq'])} * z * np.exp(z * ({number(gp['c1'])} + "
            f"z * {number(gp['inv4a'])}))",
        ]
    # 3. the others by decreasing x (decreasing weight where Re g < 0), skipped where
    #    negligible; r(0) e^g joins the term at x = 0 (there is always a breakpoint at 0)
    rest.sort(key=lambda b: -b["x"])
    if rest:
        if any(any(b["poly"]) for b in rest):
            out.append("    au = np.abs(u)")
        out += ["    with np.errstate(over='ignore', under='ignore', invalid='ignore'):",
                "        # e^(Re(g)(1 - x_j)) B_j summed from the last; the exponent clipped at "
                "-300",
                "        # (only ever overstates it; exp is 2.5x slower where it underflows)",
                "        gr = g.real"]
        for k, b in enumerate(rest):
            const, poly = bound(b)
            if b["x"] == 0.0:
                const += abs(pl["r0"])
            bnd = number(const)
            if any(poly):
                h = number(poly[-1])
                for q in range(len(poly) - 2, 0, -1):
                    h = f"({h}) * au + {number(poly[q])}" if poly[q] else f"({h}) * au"
                bnd = f"({bnd} + ({h}) * au)"
            out.append(f"        b{k} = np.exp(np.maximum(gr * {number(b['one_minus_x'])}, "
                       f"-300.0)) * {bnd}")
        for k in range(len(rest) - 2, -1, -1):
            out.append(f"        b{k} += b{k + 1}")
        out.append("    m = np.arange(g.size)")
        for k, b in enumerate(rest):
            om = number(b["one_minus_x"])
            lines = c_lines(b, "z", "u[m]")
            if b["x"] == 0.0 and pl["r0"]:
                lines = lines + ([f"c += {number(pl['r0'])}"] if lines else
                                 [f"c = np.full(z.shape, {number(pl['r0'])}, "
                                  "dtype=np.complex128)"])
            if k == 0:
                out += ["    # where bound > 2^-60 |sum so far|, squared; |sum|^2 capped at 1e300 "
                        "(only ever",
                        "    # understates it; an overflow to inf would skip everything)"]
            out += [
                "    a = out[m]",
                f"    m = m[~(b{k}[m] ** 2 <= 7.52316384526264e-37",
                "            * np.minimum(a.real * a.real + a.imag * a.imag, 1e300))]",
                "    if m.size:",
                "        z = g[m]",
                *["        " + line for line in lines],
                f"        w = z * {om}",
                "        big = w.real > 700.0",
                "        if big.any():",
                "            with np.errstate(divide='ignore'):",
                "                out[m] += np.where(big, np.exp(w + np.log(c)), np.exp(w) * c)",
                "        else:",
                "            out[m] += np.exp(w) * c",
            ]
    out += [
        "    # Phi is real for real gamma: drop the rounding-level imaginary part.",
        "    out.imag[g.imag == 0] = 0.0",
        "    return out",
        "", "",
        "_outer_large = _outer",
    ]
    return "\n".join(out)


class _ExactPieces(special.AdaptiveExact):
    """Φ and κ from the un-rewritten form per piece at adaptive mpmath precision: a Gaussian
    piece by its erf difference (taken as an erfc difference on the side where erfc is
    small), a polynomial piece by its finite integration-by-parts sum; the precision is
    raised until two evaluations 20 digits apart agree to 28 digits."""

    def __init__(self, valid):
        self.kinds = classify(valid)
        self.pieces = [(sympy.N(p.lo, 80), sympy.N(p.hi, 80)) for p in valid.pieces]
        self.data = []
        for kind, d in self.kinds:
            if kind == "gauss":
                self.data.append([sympy.N(v, 80) for v in d])
            else:
                ders, q = [], d
                while not q.is_zero:
                    ders.append(q)
                    q = q.diff(xi)
                self.data.append(ders)

    def _value(self, g, dps):
        with mpmath.workdps(dps):
            g = mpmath.mpc(g)
            total = mpmath.mpc(0)
            for (kind, _), data, (lo, hi) in zip(self.kinds, self.data, self.pieces):
                lo, hi = mpmath.mpf(str(lo)), mpmath.mpf(str(hi))
                if kind == "gauss":
                    A, B, a, c = (mpmath.mpf(str(v)) for v in data)
                    ra = mpmath.sqrt(a)
                    tl = ra * (lo - c) + g / (2 * ra)
                    th = ra * (hi - c) + g / (2 * ra)
                    if tl.real >= 0:
                        d = mpmath.erfc(tl) - mpmath.erfc(th)
                    elif th.real <= 0:
                        d = mpmath.erfc(-th) - mpmath.erfc(-tl)
                    else:
                        d = mpmath.erf(th) - mpmath.erf(tl)
                    total += (g * A * mpmath.sqrt(mpmath.pi) / (2 * ra)
                              * mpmath.exp(g * (1 - c) + g * g / (4 * a)) * d)
                    total += B * (mpmath.exp(g * (1 - lo)) - mpmath.exp(g * (1 - hi)))
                else:
                    for k, q in enumerate(data):
                        f = sympy.lambdify(xi, q.as_expr(), "mpmath")
                        total += (mpmath.exp(g * (1 - lo)) * f(lo)
                                  - mpmath.exp(g * (1 - hi)) * f(hi)) / g**k
            return total


def panel_width(valid):
    """Widest Taylor panel of phi_partial: special.PANEL_SIGMAS/√a of the narrowest
    Gaussian piece (capped at partial.H_MAX by partial.prepare)."""
    a = max(float(sympy.N(d[2])) for kind, d in classify(valid) if kind == "gauss")
    return special.PANEL_SIGMAS / a**0.5


def prepare(valid, quadrature, symmetric, log, where="<shape>"):
    """Series about 0 and the per-piece scaled-erfc form outside; checked, or ShapeError."""
    where = f"{where}: special-function route, several pieces (scaled erfc)"
    if classify(valid) is None:
        raise ShapeError(f"{where}: not pieces that are Gaussian or polynomial")
    pl = plan(valid, where)
    kinds = [k for k, _ in classify(valid)]
    log(f"pieces: {', '.join(kinds)}")
    werr = special._check_table(where)
    log(f"scaled erfc evaluator (Taylor cells + asymptotic series) against mpmath: worst "
        f"{werr:.2g} eps")
    code = runtime_code(pl)
    zero = special.series_and_check(code, quadrature, symmetric, _ExactPieces(valid), log,
                                    where, "the erf form per piece")
    method = (f"closed form with a special function per piece (scaled erfc, evaluated "
              f"in-module): moment series for |gamma| < {zero.radius:.3g}; beyond, the erfc "
              "form per piece, the end values telescoped so that nothing cancels or overflows")
    meta = {"kind": '"special function"', "route": '"scaled erfc, several pieces"',
            "pieces": f"({', '.join(repr(k) for k in kinds)},)",
            "taylor_cells": str(special.NCELL * special.NCELL),
            "taylor_degree": str(special.DEGREE)}
    return Fallback(zero=zero, code=code, method=method, meta=meta)
