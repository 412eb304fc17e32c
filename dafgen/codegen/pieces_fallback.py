"""Φ of a shape of several pieces, some with no elementary closed form: per-piece r̃′ rules.

Applies when the shape has more than one piece, has no elementary closed form, and is not
taken by :mod:`~dafgen.codegen.special_pieces` (Gaussian and polynomial pieces): e.g. a
flat-bottomed pothole with circular-arc (quarter-ellipse) edges. Every piece needs only
algebraic ends and an analytic continuation along the end rays, as for the single-piece
fallback (:mod:`~dafgen.codegen.fallback`).

## The formula

Integrating Eq. (13) by parts on each piece [l, h] (width w = h − l) and substituting
ξ = l + wη,

    γ∫_l^h e^{γ(1−ξ)} r̃ dξ = r̃(l)e^{γ(1−l)} − r̃(h)e^{γ(1−h)} + e^{γ(1−h)} J(γw),
    J(z) = ∫₀¹ e^{z(1−η)} f(η) dη,   f(η) = d/dη r̃(l + wη) = w·r̃′(l + wη).

r̃ is continuous (validate) and r̃(0) = 0, so the end values telescope exactly to −r̃(1)
(= −END_LEVEL, exact) and are never formed:

    Φ(γ) = −r̃(1) + Σ_pieces e^{γ(1−h)} J(γw).

A piece with f ≡ 0 (a flat bottom) contributes nothing. J = Φ_f(z)/z, Φ_f the DAF of f
on [0, 1], is evaluated by the single-piece fallback's three rules, chosen per piece by
:func:`dafgen.codegen.fallback.routes` for f (whose end exponents may lie in (−1, 0): the
√ end of an arc gives f ~ η^{−1/2}): the moment series about 0 (J = e^{z/2}T(z)), the
Gauss–Jacobi rule with f's end weight near the negative real axis, and the end rays
elsewhere (divided by z). Re γ > 700 goes through logarithms per term.

## Checks before anything is written

Each piece's rules are chosen against 30-digit quadrature of f and a 64-node end-ray
reference (fallback.routes). The assembled Φ (the moment series of the whole shape about 0
inside its disk, the formula above outside) is then checked against 30-digit quadrature
of Eq. (13) of the whole shape for |γ| ≤ 40, and beyond against the same formula with
every J from its reference, summed at 40 digits: worst error ≤ 8 ε max(1, κ), or
ShapeError.
"""

import mpmath
import numpy as np
import sympy

from dafgen.codegen import fallback, special, special_pieces
from dafgen.codegen.fallback import BAR, R_L, S_RAYS, Fallback, _score
from dafgen.codegen.moments import ShapeQuadrature
from dafgen.codegen.pieces import Piece
from dafgen.codegen.printer import horner, number
from dafgen.codegen.safe_expr import ShapeError
from dafgen.codegen.symbols import xi

S_RAYS_TRIES = (S_RAYS, 20.0, 30.0, 40.0)   # where a piece's end rays start (fallback.routes)
NEAR = 40.0       # |γ| up to which the whole-shape quadrature is the reference


def applies(valid):
    return len(valid.pieces) > 1 and not special_pieces.applies(valid)


def _zero(expr):
    """True when ``expr`` is identically 0 on [0, 1] (exactly, or to 40 digits at 9 points)."""
    if sympy.simplify(expr) == 0:
        return True
    vals = [sympy.N(expr.subs(xi, sympy.Rational(k, 10)), 40) for k in range(1, 10)]
    return all(v.is_number and abs(v) < 1e-35 for v in vals)


class _Piece:
    """One piece: its interval, f(η) = w r̃′(l + wη), and the rules chosen for f."""

    def __init__(self, k, piece, log, where):
        self.k = k
        self.lo, self.hi = piece.lo, piece.hi
        self.w = piece.hi - piece.lo
        self.lo_f = float(sympy.N(piece.lo, 30))
        self.hi_f = float(sympy.N(piece.hi, 30))
        self.w_f = float(sympy.N(self.w, 30))
        # f(η) = w r̃′(l + wη), written in the same symbol xi (it plays η here)
        f = sympy.diff(piece.expr, xi).subs(xi, piece.lo + self.w * xi) * self.w
        self.f = sympy.simplify(f)
        self.flat = _zero(self.f)
        if self.flat:
            return
        self.quadrature = ShapeQuadrature([Piece(lo=sympy.Integer(0), hi=sympy.Integer(1),
                                                 expr=self.f)])
        say = lambda m: log(f"piece {k} [{self.lo_f:.6g}, {self.hi_f:.6g}]: {m}")  # noqa: E731
        name = f"{where}: piece {k} on [{self.lo_f:.6g}, {self.hi_f:.6g}]"
        # The rays from the piece's start may pass near a branch point of r̃ before it
        # (the far end of an arc edge): then they start further from the real axis.
        for k_try, s_rays in enumerate(S_RAYS_TRIES):
            try:
                self.rt = fallback.routes(self.f, self.quadrature, False, say, name,
                                          integrable=True, s_rays=s_rays)
                break
            except ShapeError as exc:
                if k_try + 1 == len(S_RAYS_TRIES):
                    raise
                say(f"{str(exc).split(': ')[-1]}; trying the end rays from |z| - |Re z| = "
                    f"{S_RAYS_TRIES[k_try + 1]:g}")

    # J(z) = Φ_f(z)/z by the chosen rules (double precision, the generator's own copy of
    # what the generated code does), and by the references
    def j_ref(self, z):
        """J at the points z (1-d): 30-digit quadrature of f for |z| ≤ R_L, else the
        64-node end-ray reference (fallback.routes), as mpmath numbers."""
        out = []
        near = np.abs(z) <= R_L
        far = self.rt.reference(z[~near]) if (~near).any() else []
        it = iter(far)
        for v, n in zip(z, near):
            if n:
                with mpmath.workdps(30):
                    g = mpmath.mpc(v.real, v.imag)
                    # Φ_f/γ: the quadrature's sum without its leading γ
                    q = self.quadrature
                    out.append(mpmath.fsum(w * r * mpmath.exp(g * (1 - x)) for x, w, r in
                                           zip(q.nodes, q.weights, q.values)))
            else:
                out.append(mpmath.mpc(complex(next(it)) / complex(v)))
        return out

    def code(self):
        """``_P{k}_j(z)``: J(z) for a 1-d complex z, and the rules' arrays."""
        rt = self.rt
        p = f"P{self.k}_"
        out = fallback.rules_code(rt.jac, rt.bands, rt.a0, rt.a1, rt.h0, rt.h1, prefix=p)
        zero = rt.zero
        x = "zz * zz" if zero.even else "zz"
        out += [
            "", "",
            f"def _{p}j(z):",
            f"    # J(z) = integral_0^1 exp(z (1 - eta)) f(eta) d eta, f = w r'(l + w eta) on "
            f"piece {self.k}",
            "    # (dafgen/codegen/pieces_fallback.py): series, Gauss-Jacobi, end rays / z.",
            "    out = np.empty_like(z)",
            "    a = np.abs(z)",
            f"    m = a < {number(zero.radius)}",
            "    if m.any():",
            "        zz = z[m]",
            f"        x = {x}",
            *("        " + line for line in horner("t", "x", zero.coeffs)),
            "        out[m] = np.exp(0.5 * zz) * t",
            "    rest = ~m",
            "    s = a - np.abs(z.real)",
            f"    m = rest & (a < {number(R_L)}) & (s < {number(rt.s_rays)})",
            "    if m.any():",
            "        rest &= ~m",
            f"        out[m] = np.exp(np.multiply.outer(z[m], _{p}JACOBI_X)) @ _{p}JACOBI_W",
        ]
        for k, _ in enumerate(rt.bands):
            hi = rt.bands[k + 1][0] if k + 1 < len(rt.bands) else None
            cond = "rest" + (f" & (s < {number(hi)})" if hi else "")
            out += [
                f"    m = {cond}",
                "    if m.any():",
                *(["        rest &= ~m"] if hi else []),
                "        zz = z[m]",
                f"        out[m] = _{p}end_rays(zz, _{p}LAG{k}_T0, _{p}LAG{k}_W0, _{p}LAG{k}_T1, "
                f"_{p}LAG{k}_W1) / zz",
            ]
        out += ["    return out"]
        return out


def runtime_code(parts, end_level):
    """The code of every piece's J and of ``_outer``/``_outer_large`` (numpy only)."""
    out = []
    live = [p for p in parts if not p.flat]
    for p in live:
        out += p.code()

    def term(p, big):
        z = "g" if p.w_f == 1.0 else f"g * {number(p.w_f)}"
        e = "" if p.hi_f == 1.0 else f"g * {number(1.0 - p.hi_f)}"
        if big:
            return f"np.exp({e + ' + ' if e else ''}np.log(_P{p.k}_j({z})))"
        return f"_P{p.k}_j({z})" if not e else f"np.exp({e}) * _P{p.k}_j({z})"

    out += ["", "",
            "def _outer(g):",
            "    # Phi = -r(1) + sum over the pieces of exp(g (1 - h)) J(g w) (the end values",
            "    # telescope; dafgen/codegen/pieces_fallback.py). Flat pieces add nothing.",
            f"    out = np.full(g.shape, {number(-end_level)}, dtype=np.complex128)"]
    out += [f"    out += {term(p, False)}" for p in live]
    out += fallback.OUTER_TAIL[:3] + ["", "",
                                      "def _outer_large(g):",
                                      "    # Re(g) > 700: each term in logarithms (finite "
                                      "where representable, else +-inf); where",
                                      "    # two overflowing terms meet (inf - inf), the "
                                      "first piece's term, by far the largest.",
                                      f"    first = {term(live[0], True)}",
                                      "    out = first.copy()"]
    out += [f"    out += {term(p, True)}" for p in live[1:]]
    out += ["    bad = np.isnan(out)",
            "    out[bad] = first[bad]",
            "    # a term that overflowed inside (inf/z, inf*0) gives NaN: +-inf per component",
            "    # in the direction _SIGN0*exp(i Im g) of the leading term e^g (odd-input rule)",
            "    bad = np.flatnonzero(np.isnan(out.real) | np.isnan(out.imag))",
            "    if bad.size:",
            "        ph = _SIGN0 * np.exp(1j * g.imag[bad])",
            "        out.real[bad] = np.where(ph.real == 0, 0.0, np.copysign(np.inf, ph.real))",
            "        out.imag[bad] = np.where(ph.imag == 0, 0.0, np.copysign(np.inf, ph.imag))",
            "    out.imag[g.imag == 0] = 0.0",
            "    return out"]
    return "\n".join(out)


def _reference_double(live, end_level, g):
    """Φ from every piece's J reference, in double precision (for κ: two digits suffice)."""
    out = np.full(g.shape, -end_level, dtype=complex)
    for p in live:
        out += np.exp(g * (1 - p.hi_f)) * np.array([complex(v) for v in p.j_ref(g * p.w_f)])
    return out


def prepare(valid, quadrature, symmetric, log, where="<shape>"):
    """Per-piece rules, the series about 0 and the check of the assembled Φ; or ShapeError."""
    where = f"{where}: several-piece fallback route"
    parts = [_Piece(k, p, log, where) for k, p in enumerate(valid.pieces)]
    if all(p.flat for p in parts):
        raise ShapeError(f"{where}: r is constant on every piece")
    end_level = float(sympy.N(valid.end_level, 30))
    end_mp = mpmath.mpf(sympy.N(valid.end_level, 40))
    code = runtime_code(parts, end_level)
    ns = {"np": np}
    exec(code, ns)   # noqa: S102 - the code that will be written
    outer = ns["_outer"]
    live = [p for p in parts if not p.flat]

    zero, pts = special.zero_and_check_points(quadrature, symmetric, log, 2027, 28)
    rng = np.random.default_rng(2028)
    # every piece's own seams: |gamma w| at its series radius, R_L, and its band edges
    for p in live:
        for edge in (p.rt.zero.radius, R_L, *(lo for lo, _ in p.rt.bands)):
            for f in (1 - 1e-9, 1 + 1e-9):
                a = edge * f / p.w_f
                if a > zero.radius:
                    pts = np.concatenate([pts, a * np.exp(1j * rng.uniform(np.pi / 2, np.pi,
                                                                           4))])
    # and where the pieces' series and Jacobi rules serve: |gamma| up to R_L/w
    a = rng.uniform(zero.radius, min(4 * NEAR, R_L / min(p.w_f for p in live)), 60)
    pts = np.concatenate([pts, a * np.exp(1j * rng.uniform(np.pi / 2, 1.5 * np.pi, a.size)),
                          rng.uniform(0, 3, 20) + 1j * a[:20]])
    pts = pts[np.abs(pts) >= zero.radius]
    got = outer(pts)
    near = np.abs(pts) <= NEAR
    ref = np.empty(pts.shape, complex)
    kap = np.empty(pts.shape)
    if near.any():
        zn = pts[near]
        ref[near] = [complex(quadrature.phi(complex(v), dps=30)) for v in zn]
        phi, dphi = quadrature.phi_and_slope_float(zn)
        kap[near] = np.abs(zn * dphi / phi)
    far = ~near
    if far.any():
        zf = pts[far]
        terms = [p.j_ref(zf * p.w_f) for p in live]
        vals = []
        with mpmath.workdps(40):
            for i, g in enumerate(zf):
                gm = mpmath.mpc(g.real, g.imag)
                vals.append(-end_mp + mpmath.fsum(mpmath.exp(gm * (1 - mpmath.mpf(p.hi_f)))
                                                  * terms[j][i] for j, p in enumerate(live)))
        ref[far] = [complex(v) for v in vals]
        kap[far] = fallback._kappa(lambda z: _reference_double(live, end_level, z), zf)
    worst = _score(got, ref, kap)
    log(f"self-check against 30-digit quadrature (|gamma| <= {NEAR:g}) and per-piece "
        f"references summed at 40 digits (to |gamma| = 1e4): worst error {worst:.2g} x "
        "max(1, kappa) eps")
    if not worst <= BAR:
        raise ShapeError(f"{where}: misses the accuracy bar ({worst:.3g} > {BAR} x max(1, "
                         "kappa) eps); not generating it")
    method = (f"no elementary closed form, {len(parts)} pieces: moment series for |gamma| < "
              f"{zero.radius:.3g}; beyond, the end values telescoped and each piece's "
              "integral of r' by its own series, Gauss-Jacobi rule or end rays")
    meta = {"kind": '"several-piece fallback"', "pieces": str(len(parts)),
            "flat_pieces": str(len(parts) - len(live)),
            "jacobi_nodes": "(" + ", ".join(str(p.rt.jac[0]) for p in live) + ",)",
            "laguerre_bands": "(" + ", ".join(
                "(" + ", ".join(f"({number(lo)}, {b.size})" for lo, b in p.rt.bands) + ",)"
                for p in live) + ",)"}
    return Fallback(zero=zero, code=code, method=method, meta=meta)
