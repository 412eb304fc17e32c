"""Measure a rendered module's ``phi`` before it is written.

The rendered code is executed in a fresh namespace and compared, on a quick stress set,
with the exact closed form evaluated by mpmath at a precision raised to absorb the
cancellation (60 digits, plus the digits lost near 0, near a removable point, and for
large |γ|). It is an internal gate, not the test suite's independent reference: it
decides between candidate layouts and refuses code that misses the bar.
"""

import math
import types

import mpmath
import numpy as np
import sympy

from dafgen.codegen.symbols import gamma

EPS = 2.220446049250313e-16


def load(code, name="_candidate"):
    """The rendered module text as a module object."""
    module = types.ModuleType(name)
    exec(compile(code, f"<generated {name}>", "exec"), module.__dict__)  # our own output
    return module


class ClosedReference:
    """Φ and κ from the exact closed form at raised precision."""

    def __init__(self, cf):
        expr = cf.expr
        self.f = sympy.lambdify(gamma, expr, "mpmath")
        self.df = sympy.lambdify(gamma, sympy.diff(expr, gamma), "mpmath")
        self.poles = [complex(sympy.N(p)) for p in cf.removable]
        self.order = int(cf.denominator.degree())

    def __call__(self, z):
        z = complex(z)
        if z == 0:
            return 0j, 1.0
        extra = self.order * max(0.0, -math.log10(abs(z))) + max(0.0, math.log10(abs(z)))
        extra += sum(2 * max(0.0, -math.log10(abs(z - p))) for p in self.poles if z != p)
        with mpmath.workdps(int(60 + extra)):
            g = mpmath.mpc(z.real, z.imag)
            v = self.f(g)
            return complex(v), float(abs(g * self.df(g) / v))


def worst(module, points, reference):
    """Worst err / (max(1, κ) ε) of ``module.phi`` over ``points``."""
    values = module.phi(np.asarray(points))
    out = 0.0
    for z, got in zip(points, values):
        ref, kappa = reference(z)
        if ref == 0:
            err = 0.0 if got == 0 else math.inf
        else:
            err = abs(got - ref) / abs(ref) / (max(1.0, kappa) * EPS)
        out = max(out, err if err == err else math.inf)
    return out


def quick_points(removable, radii, seed=1):
    """A small stress set: near 0, around each disk edge, near each removable point,
    the imaginary axis and log-uniform |γ| over the closed left half-plane."""
    rng = np.random.default_rng(seed)
    a = 10 ** rng.uniform(-10, 4, 60)
    pts = [a * np.exp(1j * rng.uniform(np.pi / 2, 1.5 * np.pi, 60)),
           1j * 10 ** rng.uniform(-10, 8, 20),
           rng.uniform(0, 3, 10) + 1j * rng.uniform(-30, 30, 10)]
    for p in [0j, *removable]:
        d = 10 ** rng.uniform(-12, -1, 8)
        pts.append(p + d * np.exp(1j * rng.uniform(0, 2 * np.pi, 8)))
    for c, r in radii:
        f = 1 + rng.choice([-1, 1], 12) * 10 ** rng.uniform(-9, -2, 12)
        pts.append(c + r * f * np.exp(1j * rng.uniform(0, 2 * np.pi, 12)))
    z = np.concatenate(pts)
    return z[z.real <= 3.0]


def near_zero_points():
    radii = np.geomspace(1e-9, 3.0, 12)
    theta = np.concatenate([np.linspace(np.pi / 2, 1.5 * np.pi, 9), [0.0, 0.3, -0.3]])
    z = (radii[:, None] * np.exp(1j * theta)[None, :]).ravel()
    return z[z.real <= 3.0]


SHAPE_TOL = 1e-12    # a wrong piece or branch is off by far more; rounding by far less


def _exact_evaluator(expr):
    """x -> expr(x) at 50 digits: the expression compiled for mpmath (lambdify), checked
    against sympy's own substitution at five points; sympy's substitution (40x slower) if
    they disagree beyond 1e-45 or the compiled form fails."""
    from dafgen.codegen.symbols import xi

    def by_subs(x):
        with mpmath.workdps(50):
            return mpmath.mpf(sympy.N(expr.subs(xi, x), 50))

    try:
        compiled = sympy.lambdify(xi, expr, "mpmath")

        def fast(x):
            with mpmath.workdps(50):
                return mpmath.mpf(mpmath.re(compiled(mpmath.mpf(x))))

        with mpmath.workdps(50):
            for t in ("0.0123", "0.31", "0.5", "0.777", "0.99"):
                x = mpmath.mpf(t)
                want = by_subs(x)
                if not abs(fast(x) - want) <= mpmath.mpf(10) ** -45 * max(1, abs(want)):
                    return by_subs
        return fast
    except Exception:       # a form lambdify cannot compile: the substitution route
        return by_subs


def shape_and_slope(module, valid, per_piece=200, where="<shape>"):
    """Compare the module's ``shape`` and ``slope`` with the source expression.

    ``valid.expr`` (the normalized source expression, branches and all) is evaluated by
    sympy/mpmath at 50 digits at ``per_piece`` points inside each piece, at every
    breakpoint and 1e-9…1e-4 to both sides of it; the slope reference is a one-sided
    difference of that expression (step 1e-28, toward the inside of the piece the point
    belongs to; the right-hand side at a breakpoint, the left at ξ = 1, as ``slope``
    documents). A disagreement beyond 1e-12 × max(1, |value|) is an error naming the
    point. Returns the worst relative disagreement of (shape, slope).
    """
    exact = _exact_evaluator(valid.expr)

    points = []      # (x, direction of the one-sided difference)
    bps = [sympy.N(p.lo, 40) for p in valid.pieces] + [sympy.Integer(1)]
    for piece in valid.pieces:
        lo, hi = float(sympy.N(piece.lo, 30)), float(sympy.N(piece.hi, 30))
        for t in (np.arange(per_piece) + 0.5) / per_piece:
            points.append((lo + (hi - lo) * t, 1))
    for b_exact in bps:
        b = float(b_exact)
        for d in (1e-9, 1e-6, 1e-4):
            if b - d > 0:
                points.append((b - d, -1))
            if b + d < 1:
                points.append((b + d, 1))
        # At the breakpoint itself the slope is compared only where the float is the exact
        # breakpoint: float(1/3) lies below 1/3, so the exact slope there is the left one
        # while ``slope`` (which compares with the same float) returns the right one; the
        # points 1e-9 to either side check both one-sided slopes.
        exact_float = sympy.nsimplify(sympy.Float(b, 40) - b_exact) == 0
        points.append((b, (-1 if b == 1.0 else 1) if exact_float else 0))
    xs = np.array([p[0] for p in points])
    shape = module.shape(xs)
    slope = module.slope(xs)
    worst_shape = worst_slope = 0.0
    with mpmath.workdps(50):
        h = mpmath.mpf(10) ** -28
        for (x, direction), got_r, got_d in zip(points, shape, slope):
            xm = mpmath.mpf(x)
            r = exact(xm)
            if direction == 0:          # a breakpoint that is not a float: value only
                e_r = float(abs(got_r - r) / max(1, abs(r)))
                worst_shape = max(worst_shape, e_r)
                if not e_r <= SHAPE_TOL:
                    raise ValueError(f"{where}: generated shape() disagrees with the source "
                                     f"expression at xi = {x!r}: {got_r!r} vs {float(r)!r}")
                continue
            d = (exact(xm + direction * h) - r) / (direction * h)
            if not mpmath.isfinite(d) or abs(d) > 1e12:
                continue            # an infinite end slope (algebraic end): not comparable
            e_r = float(abs(got_r - r) / max(1, abs(r)))
            e_d = float(abs(got_d - d) / max(1, abs(d)))
            worst_shape, worst_slope = max(worst_shape, e_r), max(worst_slope, e_d)
            if not (e_r <= SHAPE_TOL and e_d <= SHAPE_TOL):
                raise ValueError(f"{where}: generated shape()/slope() disagree with the source "
                                 f"expression at xi = {x!r}: shape {got_r!r} vs {float(r)!r}, "
                                 f"slope {got_d!r} vs {float(d)!r}")
    return worst_shape, worst_slope
