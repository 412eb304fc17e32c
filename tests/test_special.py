"""The special-function route (dafgen/codegen/special.py, issue 13): Gaussian pieces in
closed form through a scaled erfc evaluated in the generated module.

References are independent of the generator: mpmath's erfc at 40 digits for the evaluator,
the exact erf form of ``tests/reference.py`` (mpmath, adaptive precision) for Φ.
"""

import math
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy
from reference import GaussianReference

from dafgen.codegen import special
from dafgen.codegen.safe_expr import ShapeError
from dafgen.codegen.shape_file import read_shape
from dafgen.codegen.symbols import xi
from dafgen.codegen.validate import validate

EPS = 2.220446049250313e-16
ROOT = Path(__file__).resolve().parents[1]


def _valid(expr):
    return validate(expr, "<test>")


def test_recognises_the_library_gaussian_exactly():
    parts = special.gaussian_parts(_valid(read_shape(ROOT / "shapes/gaussian.py").expr))
    assert parts is not None
    A, B, a, c = parts
    assert a == sympy.Rational(25, 2) and c == sympy.Rational(1, 2)
    # r̃(0) = r̃(1) = 0 and peak 1 at ξ = ½ (the library normalisation), to 30 digits
    g_end = sympy.exp(-a / 4)
    assert abs(sympy.N(A * g_end + B, 40)) < 1e-30
    assert abs(sympy.N(A + B - 1, 40)) < 1e-30


def test_recognises_another_width_and_depth():
    """σ = 0.15 b, depth 3 (dafgen rescales to peak-to-peak 1): still one Gaussian piece;
    r̃(0) = r̃(1) = 0 forces the centre c = ½ for a single piece."""
    q = sympy.Rational(3, 20)
    r = 3 * (sympy.exp(-(xi - sympy.Rational(1, 2)) ** 2 / (2 * q**2))
             - sympy.exp(-sympy.Rational(1, 4) / (2 * q**2)))
    parts = special.gaussian_parts(_valid(r))
    assert parts is not None
    A, B, a, c = parts
    assert a == 1 / (2 * q**2) and c == sympy.Rational(1, 2)
    assert abs(sympy.N(A + B - 1, 40)) < 1e-25   # dafgen rescales at 30 digits


@pytest.mark.parametrize("expr", [
    (sympy.exp(-20 * (xi - sympy.Rational(1, 2)) ** 2) - sympy.exp(-5)) * (1 + xi),  # A(ξ)
    xi * (sympy.exp(-xi) - sympy.exp(-1)),                               # exponent linear
    sympy.exp(-10 * (xi - sympy.Rational(1, 3)) ** 2) + sympy.exp(-10 * (xi - sympy.Rational(
        2, 3)) ** 2) - sympy.exp(-sympy.Rational(10, 9)) - sympy.exp(-sympy.Rational(40, 9)),
    4 * xi * (1 - xi),                                                   # no exponential
    sympy.Piecewise((1 - sympy.exp(-10 * xi ** 2), xi < sympy.Rational(1, 2)), (
        1 - sympy.exp(-10 * (1 - xi) ** 2), True)),                      # two pieces
])
def test_refuses_what_is_not_one_gaussian_piece(expr):
    assert special.gaussian_parts(_valid(expr)) is None


def _evaluator():
    ns = {"np": np}
    exec(special.runtime_code(special._dummy_consts()), ns)   # noqa: S102
    return ns["_erfcx_f"]


def test_scaled_erfc_evaluator_against_mpmath():
    """e(t) = √π erfcx(t), f(t) = 1 − t e(t) on Re t ≥ 0: Taylor cells (side 1/2 on
    [0, 7] × [0, 7], mirrored for Im t < 0), both sides of every cell seam and of the seam
    with the asymptotic series (Re t = 7, |Im t| = 7, |t| = 7), the cell corners (where the
    Taylor remainder is largest), the imaginary axis, |t| to 1e200."""
    rng = np.random.default_rng(31)
    w, n, reach = special.CELL, special.NCELL, special.REACH
    assert (w, n, reach) == (0.5, 14, 7.0)       # the layout this docstring describes
    t = [rng.uniform(0, reach, 300) + 1j * rng.uniform(-reach, reach, 300)]
    for k in range(n + 1):                   # seams between cells, both sides
        for d in (-1e-12, 1e-12):
            t.append(rng.uniform(0, reach, 4) + 1j * (k * w + d))
            t.append(rng.uniform(0, reach, 4) - 1j * (k * w + d))
            t.append(max(k * w + d, 0.0) + 1j * rng.uniform(-reach, reach, 6))
    corner = np.array([complex(i * w, j * w) for i in range(n + 1) for j in range(-n, n + 1)])
    t += [corner + d for d in (1e-12 + 1e-12j, 1e-12 - 1e-12j, -1e-12 + 1e-12j, -1e-12 - 1e-12j)]
    t.append(reach * (1 + 1e-12) * np.exp(1j * rng.uniform(-np.pi / 2, np.pi / 2, 30)))
    t.append(1j * rng.uniform(-40, 40, 40))                  # imaginary axis (Re t = 0)
    r = np.geomspace(6, 1e200, 80)
    t.append(r * np.exp(1j * rng.uniform(-np.pi / 2, np.pi / 2, r.size)))
    t = np.concatenate(t)
    t = t[t.real >= 0]
    e, f = _evaluator()(t)
    worst = 0.0
    for tt, ee, ff in zip(t, e, f):
        # f = 1 − t e cancels to ~1/(2t²): 2 log10|t| more digits for the reference
        with mpmath.workdps(40 + int(2 * math.log10(max(1.0, abs(tt))))):
            u = mpmath.mpc(tt.real, tt.imag)
            ex = mpmath.sqrt(mpmath.pi) * mpmath.erfc(u) * mpmath.exp(u * u)
            fx = 1 - u * ex
            err = float(abs(ee - ex) / abs(ex))
            if abs(fx) > 1e-300:      # f ~ 1/(2t^2) underflows beyond |t| ~ 1e154: then 0
                err = max(err, float(abs(ff - fx) / abs(fx)))
            else:
                assert abs(ff) <= 1e-300

            worst = max(worst, err / EPS)
    assert worst <= 4, worst


def test_evaluator_keeps_nan():
    e, f = _evaluator()(np.array([complex(np.nan, 0), complex(0, np.nan), 1 + 1j]))
    assert np.isnan(e[:2]).all() and np.isnan(f[:2]).all() and np.isfinite(e[2])


def test_too_narrow_gaussian_is_refused_with_a_clear_error():
    parts = (sympy.Integer(1), sympy.Integer(0), sympy.Integer(5000), sympy.Rational(1, 2))
    with pytest.raises(ShapeError, match="too narrow for the scaled erfc route"):
        special.constants(parts, "narrow.py")


@pytest.mark.slow
@pytest.mark.parametrize("sigma,scale", [("0.1", 50), ("0.05", 200)])
def test_narrow_gaussian_phi_meets_the_bar(sigma, scale, tmp_path):
    """σ = b/10 and b/20 (normalised like the library's): the Φ of this route (its series
    about 0 inside the disk, the scaled-erfc code outside, as the module would run them),
    against the exact erf form over the closed left half-plane to |γ| = 1e4, the imaginary
    axis to 1e150 and the strip 0 ≤ Re γ ≤ 3. (The whole generated modules, phi_partial
    included, are tested in tests/test_special_narrow.py.)"""
    from dafgen.codegen.moments import ShapeQuadrature

    path = tmp_path / "narrow.py"
    path.write_text('"""Narrow Gaussian."""\n\nfrom sympy import exp\n\nfrom dafgen import xi\n\n'
                    f"r = (exp(-{scale} * (xi - 1 / 2) ** 2) - exp(-{scale} / 4)) / "
                    f"(1 - exp(-{scale} / 4))\n")
    valid = validate(read_shape(path).expr, str(path))
    fb = special.prepare(valid, ShapeQuadrature(valid.pieces), True, lambda m: None)
    ns = {"np": np}
    exec(fb.code, ns)   # noqa: S102
    rng = np.random.default_rng(5)
    a = 10 ** rng.uniform(-3, 4, 150)
    y = 10 ** rng.uniform(0, 150, 30)
    z = np.concatenate([a * np.exp(1j * rng.uniform(np.pi / 2, 1.5 * np.pi, 150)), 1j * a[:60],
                        rng.uniform(0, 3, 60) + 1j * a[60:120], -a[120:], 1j * y, -1j * y])
    inside = np.abs(z) < fb.zero.radius
    got = np.empty_like(z)
    got[inside] = z[inside] * np.exp(z[inside] / 2) * fb.zero.T(z[inside])
    got[~inside] = ns["_outer"](z[~inside])
    ref = GaussianReference(sigma)
    worst = 0.0
    for g, val in zip(z, got):
        want, kappa = ref.phi_and_kappa(g)
        worst = max(worst, abs(val - want) / abs(want) / (max(1, kappa) * EPS))
    assert math.isfinite(worst) and worst <= 8, worst


def test_library_gaussian_far_out_follows_the_end_expansion():
    """|γ| from 1e20 to 1e300 off the right half-plane: Φ = −r̃′(1)/γ + e^γ r̃′(0)/γ + O(γ⁻²)
    (integration by parts, r̃(0) = r̃(1) = 0), with r̃′ from sympy at 40 digits; the
    relative O(1/γ) rest is below 1e-19 here. Error relative to the size of the two terms
    (on the imaginary axis they may cancel: κ ~ |γ| there, and the bar would allow far
    more; before the fix of r̃(1)'s 40-digit residue Φ was ~1e-42 at |γ| = 1e300)."""
    from dafgen import daf

    mod = daf("gaussian")
    expr = validate(read_shape(ROOT / "shapes/gaussian.py").expr, "gaussian").pieces[0].expr
    d0, d1 = (complex(sympy.N(sympy.diff(expr, xi).subs(xi, v), 40)) for v in (0, 1))
    rng = np.random.default_rng(9)
    a = 10 ** rng.uniform(20, 300, 60)
    th = rng.uniform(np.pi / 2, 1.5 * np.pi, 60)
    z = np.concatenate([a * np.exp(1j * th), -a, 1j * a, -1j * a])
    with np.errstate(under="ignore"):
        want = (np.exp(z) * d0 - d1) / z
        size = (np.abs(np.exp(z) * d0) + abs(d1)) / np.abs(z)   # the two terms' size
    got = mod.phi(z)
    rel = np.abs(got - want) / size
    assert rel.max() <= 4 * EPS, (rel.max(), z[np.argmax(rel)])


def test_e_gamma_side_is_kept_where_the_squares_overflow():
    """σ = 0.03 b (a = 1/(2σ²) ≈ 556, inside the route's exponent limit): at Re γ = 450…550,
    in the straddle strip, |Φ| ~ e^{360} so |out|² overflows, and e^{2 Re γ} overflows too;
    the skip test of the e^γ side (e^{Re γ}B₀ ≤ 2^-60 |out|) compared inf with inf and
    dropped a side that is 20 % of Φ there (error ~1e10 × the bar). The side's test now caps
    |out|² at 1e300. Against the exact erf form of tests/reference.py (mpmath)."""
    sig = sympy.Rational(3, 100)
    low = sympy.exp(-1 / (8 * sig**2))
    r = (sympy.exp(-(xi - sympy.Rational(1, 2)) ** 2 / (2 * sig**2)) - low) / (1 - low)
    parts = special.gaussian_parts(_valid(r))
    ns = {"np": np}
    exec(special.runtime_code(special.constants(parts, "narrow.py")), ns)   # noqa: S102
    z = np.array([450.0, 500.0, 550.0, 500 + 40j, 520 - 300j, 300.0, -400 + 30j])
    with np.errstate(all="ignore"):
        got = ns["_outer"](z.astype(complex))
    ref = GaussianReference("0.03")
    worst = 0.0
    for g, val in zip(z, got):
        want, kappa = ref.phi_and_kappa(g)
        worst = max(worst, abs(val - want) / abs(want) / (max(1, kappa) * EPS))
    assert math.isfinite(worst) and worst <= 8, worst
