"""Accuracy of every generated Φ against independent mpmath references (issue 2, §3).

The bar: normwise relative error ≤ 8·max(1, κ)·ε with κ = |γΦ′/Φ|, on the stress set
of :mod:`stress`. References: the sympy closed form at raised precision (itself checked
against tanh-sinh quadrature of Eq. (13) below), and for the circular arc the exact
Bessel form Φ = π e^{γ/2} I₁(γ/2), which dafgen never uses.
"""

import math

import mpmath
import numpy as np
import pytest
import sympy
from reference import GaussianReference, Reference
from stress import stress_points

from dafgen import daf
from dafgen.codegen.derive import closed_form
from dafgen.codegen.shape_file import read_shape
from dafgen.codegen.symbols import xi
from dafgen.codegen.validate import validate

EPS = 2.220446049250313e-16
BAR = 8.0
ELEMENTARY = ["cosine", "half_sine", "poly2", "poly4", "triangle", "trapezoid", "sin4", "ramp",
              "settlement"]


def _radii(mod):
    return [(complex(b["center"]), b["radius"]) for b in mod.BRANCHES if b["kind"] == "series"]


@pytest.fixture(scope="module", params=ELEMENTARY)
def case(request):
    name = request.param
    valid = validate(read_shape(f"shapes/{name}.py").expr, name)
    cf = closed_form(valid.pieces)
    ref = Reference(cf.expr, [complex(sympy.N(p)) for p in cf.removable], valid.pieces)
    return name, daf(name), ref, [complex(sympy.N(p)) for p in cf.removable]


def _worst(values, points, reference):
    worst, where = 0.0, None
    for z, got in zip(points, values):
        ref, kappa = reference(z)
        if ref == 0:
            err = 0.0 if got == 0 else math.inf
        else:
            err = abs(got - ref) / abs(ref) / (max(1.0, kappa) * EPS)
        if err > worst:
            worst, where = err, (z, got, ref, kappa)
    return worst, where


def test_elementary_shapes_meet_the_bar(case):
    name, mod, ref, removable = case
    z = stress_points(removable, _radii(mod), seed=hash(name) % 1000)
    worst, where = _worst(mod.phi(z), z, ref.phi_and_kappa)
    assert worst <= BAR, f"{name}: err/(max(1,kappa) eps) = {worst:.3g} at {where}"


def test_closed_form_matches_direct_quadrature(case):
    """The derived closed form against tanh-sinh quadrature of Eq. (13) itself."""
    name, mod, ref, _ = case
    rng = np.random.default_rng(3)
    z = 10 ** rng.uniform(-1, 1.5, 12) * np.exp(1j * rng.uniform(0, 2 * np.pi, 12))
    for g in z:
        closed, _ = ref.phi_and_kappa(g)
        quad = ref.phi_quad(g)
        assert abs(closed - quad) <= 1e-25 + 1e-20 * abs(quad), (name, g, closed, quad)


def _bessel(z):
    z = complex(z)
    digits = 40 + int(abs(math.log10(abs(z)))) if z != 0 else 40
    with mpmath.workdps(digits):
        g = mpmath.mpc(z.real, z.imag)
        if g == 0:
            return 0j, 1.0
        f = lambda q: mpmath.pi * mpmath.exp(q / 2) * mpmath.besseli(1, q / 2)  # noqa: E731
        v = f(g)
        return complex(v), float(abs(g * mpmath.diff(f, g) / v))


def test_circular_arc_bessel_route_meets_the_bar():
    """The arc's Bessel route (dafgen/codegen/bessel.py) on the stress set, both sides of
    every seam of its evaluator (the Taylor cells' grid lines and the edges of the Hankel
    bands, |γ| = 2|w|) and the old fallback's band edges, against mpmath's besseli."""
    mod = daf("circular_arc")
    assert mod.CLOSED_FORM is None and "scaled Bessel I1" in mod.METHOD
    z = stress_points((), _radii(mod), seed=11, n=800)
    z = z[np.abs(z) < 1e12]   # mpmath's besseli is slow beyond; the rule is fixed there
    rng = np.random.default_rng(5)
    th = rng.uniform(np.pi / 2, 1.5 * np.pi, 12)
    for edge in (20.0, 22.0, 25.0, 30.0, 40.0, 60.0, 100.0, 250.0, 1000.0):   # |w| bands
        for f in (1 - 1e-9, 1 + 1e-9):
            z = np.concatenate([z, 2 * edge * f * np.exp(1j * th), [2j * edge * f]])
    lines = 4.0 * np.arange(1, 11)                  # cell grid lines, Re w or Im w = 2k
    y = rng.uniform(-40, 40, lines.size)
    for f in (1 - 1e-9, 1 + 1e-9):
        z = np.concatenate([z, -lines * f + 1j * y, y - 40 + 1j * lines * f,
                            -rng.uniform(0, 40, lines.size) - 1j * lines * f])
    a = np.geomspace(2, 1e3, 40)
    z = np.concatenate([z, -a + 1e-9j * a, -a, -a + 1j * rng.uniform(0, 5, 40), 45 * np.exp(
        1j * rng.uniform(np.pi / 2, 1.5 * np.pi, 40)) * (1 + 1e-9), rng.uniform(0, 3, 40)
        + 1j * a])
    worst, where = _worst(mod.phi(z), z, _bessel)
    assert worst <= BAR, f"circular_arc: {worst:.3g} at {where}"


def test_gaussian_special_route_meets_the_bar():
    """The scaled-erfc route (dafgen/codegen/special.py) against the exact erf form
    (``GaussianReference``, mpmath, which shares no code with the generator): the stress
    set, both sides of the series circle, and the γ where t₀ = γ/(2√a) − √a/2 or
    t₁ = t₀ + √a crosses a seam of the evaluator (Re t = 0, Re t = 6, |Im t| = 7)."""
    mod = daf("gaussian")
    assert mod.CLOSED_FORM is None and "special function" in mod.METHOD
    z = stress_points((), _radii(mod), seed=17, n=800)
    rng = np.random.default_rng(8)
    ra = math.sqrt(12.5)
    seams = []
    for s in (-ra / 2, ra / 2):          # t = γ/(2√a) + s
        for t in [1j * v for v in rng.uniform(-40, 40, 20)] + list(6 + 1j * rng.uniform(
                -7, 7, 20)) + list(rng.uniform(0, 6, 20) + 7j) + list(-6 + 1j * rng.uniform(
                -7, 7, 20)):
            for f in (1 - 1e-9, 1 + 1e-9):
                seams.append(2 * ra * (t * f - s))
    seams = np.array(seams)
    seams = seams[(seams.real <= 3) & (np.abs(seams) > 2.5)]
    th = rng.uniform(np.pi / 2, 1.5 * np.pi, 30)
    r0 = _radii(mod)[0][1]
    z = np.concatenate([z, seams, r0 * (1 + 1e-9) * np.exp(1j * th),
                        r0 * (1 - 1e-9) * np.exp(1j * th)])
    a = np.geomspace(2, 1e4, 40)
    z = np.concatenate([z, -a, -a + 1e-9j * a, 1j * a, rng.uniform(0, 3, 40) + 1j * a])
    worst, where = _worst(mod.phi(z), z, GaussianReference("0.2").phi_and_kappa)
    assert worst <= BAR, f"gaussian: {worst:.3g} at {where}"


def test_gaussian_reference_matches_direct_quadrature():
    """The erf reference itself against tanh-sinh quadrature of Eq. (13)."""
    valid = validate(read_shape("shapes/gaussian.py").expr, "gaussian")
    f = sympy.lambdify(sympy.Symbol("xi"), valid.pieces[0].expr, "mpmath")
    ref = GaussianReference("0.2")
    for z in (0.5 + 0.3j, -7 + 20j, 2.5 + 60j, -40 + 1j, 1e-3j):
        with mpmath.workdps(40):
            g = mpmath.mpc(z)
            n = int(abs(z) / 3) + 1
            quad = complex(g * mpmath.quad(lambda t, g=g: mpmath.exp(g * (1 - t)) * f(t),
                                           mpmath.linspace(0, 1, n + 1)))
        assert abs(ref.phi_and_kappa(z)[0] - quad) <= 1e-30 + 1e-25 * abs(quad), z


@pytest.mark.parametrize("name", [*ELEMENTARY, "circular_arc", "gaussian"])
def test_phi_api_contract(name):
    mod = daf(name)
    assert mod.phi(0) == 0 and mod.phi(0j) == 0 and mod.phi(np.zeros(3)).tolist() == [0, 0, 0]
    scalar = mod.phi(1.5j)
    assert isinstance(scalar, np.complex128) and np.ndim(scalar) == 0
    grid = mod.phi(np.ones((2, 3, 4)) * (-1 + 2j))
    assert grid.shape == (2, 3, 4) and grid.dtype == np.complex128
    assert mod.phi(np.array([], dtype=complex)).shape == (0,)
    out = mod.phi(np.array([np.nan, complex(np.nan, 1.0), 1 + 1j]))
    assert np.isnan(out[0]) and np.isnan(out[1]) and np.isfinite(out[2])
    # No overflow and no NaN up to Re γ = 700; signed infinities (never NaN) beyond.
    im = np.linspace(-50, 50, 7)
    with np.errstate(all="raise"):
        fine = mod.phi(700 + 1j * im)
    assert np.all(np.isfinite(fine))
    with np.errstate(over="ignore", invalid="ignore"):
        huge = mod.phi(np.array([720 + 3j, 1e4 + 1j, 1e4 + 0j, 800 - 2j]))
    assert not np.any(np.isnan(huge.real)) and not np.any(np.isnan(huge.imag))
    assert np.all(np.isinf(huge.real) | np.isinf(huge.imag) | (np.abs(huge) > 1e300))
    # Φ is real for real γ and Φ(conj γ) = conj Φ(γ).
    g = np.array([-3.0, -40.0, 2.0, -1e3])
    assert np.all(mod.phi(g + 0j).imag == 0)
    z = np.array([-2 + 5j, -30 + 7j, 1 + 100j])
    assert np.allclose(mod.phi(np.conj(z)), np.conj(mod.phi(z)), rtol=1e-14, atol=0)


@pytest.mark.parametrize("name", [*ELEMENTARY, "circular_arc", "gaussian"])
def test_shape_and_slope(name):
    mod = daf(name)
    x = np.linspace(-0.5, 1.5, 4001)
    r = mod.shape(x)
    # 0 before the shape, END_LEVEL after it (0 for a pothole, 1 for ramp and settlement)
    assert np.all(r[x < 0] == 0) and np.all(r[x > 1] == mod.END_LEVEL)
    assert mod.END_LEVEL == (1.0 if name in ("ramp", "settlement") else 0.0)
    assert abs(r.max() - r.min() - 1) < 1e-6
    assert mod.shape(0.0) == 0 and abs(mod.shape(1.0) - mod.END_LEVEL) < 1e-15
    inside = (x > 0.001) & (x < 0.999)
    h = 1e-6
    fd = (mod.shape(x[inside] + h) - mod.shape(x[inside] - h)) / (2 * h)
    slope = mod.slope(x[inside])
    ok = np.abs(fd - slope) < 1e-5 * np.maximum(1, np.abs(slope))
    # Kinks (breakpoints) may disagree within h of the kink.
    assert ok.mean() > 0.995, name


def test_scalar_fast_path_meets_the_bar(case):
    """A scalar goes through plain complex arithmetic: same bar, same branches."""
    name, mod, ref, removable = case
    z = stress_points(removable, _radii(mod), seed=99, n=150)
    values = [mod.phi(complex(v)) for v in z]
    assert all(isinstance(v, np.complex128) for v in values)
    worst, where = _worst(values, z, ref.phi_and_kappa)
    assert worst <= BAR, f"{name} (scalar): {worst:.3g} at {where}"


def test_small_arrays_take_the_scalar_path_and_keep_their_shape(case):
    name, mod, ref, removable = case
    z = stress_points(removable, _radii(mod), seed=5, n=40)[:8].reshape(2, 4)
    small = mod.phi(z)
    assert small.shape == (2, 4) and small.dtype == np.complex128
    assert np.array_equal(small.ravel(), np.array([mod.phi(complex(v)) for v in z.ravel()]))
    worst, where = _worst(small.ravel(), z.ravel(), ref.phi_and_kappa)
    assert worst <= BAR, (name, worst, where)


# --- odd inputs (issue 11 E): one rule for phi and phi_partial of every shape -----------

ALL = [*ELEMENTARY, "circular_arc", "gaussian"]
INF = math.inf


def _r_exact(name, s):
    """r̃(s) from the shape file's own pieces at 30 digits (not the generated shape())."""
    valid = validate(read_shape(f"shapes/{name}.py").expr, name)
    with mpmath.workdps(30):
        for p in valid.pieces:
            if float(sympy.N(p.lo)) <= s <= float(sympy.N(p.hi)):
                return float(sympy.N(p.expr.subs(xi, sympy.Float(s, 30)), 30))
    raise ValueError(s)


@pytest.mark.parametrize("name", ALL)
def test_odd_inputs_are_type_errors(name):
    mod = daf(name)
    bad_gamma = [None, "1+2j", b"1", True, np.array([True, False]), ["1j"],
                 np.array([1j, None], dtype=object), np.ma.masked_array([1j, 2j], [True, False])]
    for bad in bad_gamma:
        for call in (lambda b: mod.phi(b), lambda b: mod.phi_partial(b, 0.5)):
            with pytest.raises(TypeError, match=r"gamma must be a number or an array of "
                                                r"numbers; got ") as info:
                call(bad)
            assert "\n" not in str(info.value)
    for bad in [None, "0.5", np.array([0.5 + 0j]), np.array([True]), 0.5j,
                np.ma.masked_array([0.5], [True])]:
        with pytest.raises(TypeError, match=r"phi_partial: s must be a number or an array "
                                            r"of numbers; got "):
            mod.phi_partial(1j, bad)
    # numbers of every numeric kind are accepted
    assert mod.phi(np.int64(0)) == 0 and mod.phi(np.float32(0.0)) == 0
    assert mod.phi_partial(np.array([0, 0]), np.array([1, 0])).tolist() == [0, 0]


@pytest.mark.parametrize("name", ALL)
def test_infinite_and_nan_gamma(name):
    mod = daf(name)
    # |γ| → ∞ with Re γ bounded above: Φ → −r̃(1) = −END_LEVEL, Φ(γ, s) → −r̃(s).
    left = [complex(-INF, 0), complex(-INF, 5.0), complex(0, INF), complex(0, -INF),
            complex(-3, INF), complex(-INF, -INF), complex(2.0, INF)]
    out = mod.phi(np.array(left))
    E = mod.END_LEVEL
    assert np.all(out == -E), out
    assert mod.phi(-INF) == -E and mod.phi(complex(0, INF)) == -E
    for s in (0.0, 1e-3, 0.3, 0.5, 0.77, 1.0):
        want = -_r_exact(name, s)
        got = mod.phi_partial(np.array(left), s)
        assert np.all(np.abs(got - want) <= 1e-15), (s, got, want)
        assert np.all(got.imag == 0)
        # the rule is the limit: Φ(γ, s) + r̃(s) ~ −r̃′(s)/γ, so at γ = −1e4 and s inside
        # (every |r̃′| ≤ 5 there) the value is already within 1e-3 of it
        if 0.1 < s < 0.9:
            assert abs(mod.phi_partial(-1e4, s) - want) <= 1e-3
    # Re γ = +inf, Im γ finite: infinite in the direction e^{i Im γ s} (r̃ > 0 near 0).
    assert mod._SIGN0 == 1.0 and mod._NZ0 == 0.0
    assert mod.phi(INF) == complex(INF, 0) and mod.phi(700.0).real > 1e250
    v = mod.phi(np.array([complex(INF, 1.0), complex(INF, 2.0), complex(INF, -4.0)]))
    assert v.tolist() == [complex(INF, INF), complex(-INF, INF), complex(-INF, INF)]
    assert mod.phi_partial(complex(INF, 3.0), 0.5) == complex(INF, INF)   # cos 1.5, sin 1.5
    assert mod.phi_partial(complex(INF, 3.0), 0.0) == 0
    # No limit, or NaN in: NaN.
    for z in (complex(INF, INF), complex(INF, -INF), complex(np.nan, INF), np.nan,
              complex(1.0, np.nan)):
        assert np.isnan(mod.phi(z)) and np.isnan(mod.phi(np.array([z, 1j]))[0])
        assert np.isnan(mod.phi_partial(z, 0.4))
    # Finite values beside odd ones are untouched (up to the last bit: a call of <= 8 finite
    # values takes the plain-complex path, one with an odd value the array path).
    z = np.array([-1 + 2j, -INF, np.nan, -0.5 - 30j])
    for got, want in ((mod.phi(z)[[0, 3]], mod.phi(z[[0, 3]])),
                      (mod.phi_partial(z, 0.3)[[0, 3]], mod.phi_partial(z[[0, 3]], 0.3))):
        assert np.all(np.abs(got - want) <= 1e-15 * np.abs(want)), (got, want)


def test_circular_arc_at_huge_gamma():
    """|γ| ≥ 1.35e154 used to give exactly 0 (|γ|² overflowed in the end rays). Against
    the exact Bessel form at the exact double γ = iy (π e^{iy/2} i J₁(y/2)), relative to
    the envelope π·(4/(π y))^{1/2} of |Φ| (κ ~ |γ| makes the normwise bar vacuous here)."""
    mod = daf("circular_arc")
    ys = [1.3e154, 1.4e154, 3.3e170, 1e200, 2.5e250, 1e300, 1.7e308]
    got = mod.phi(np.array([complex(0, y) for y in ys] + [complex(0, -y) for y in ys]))
    for k, y in enumerate(ys):
        with mpmath.workdps(40 + int(math.log10(y))):
            x = mpmath.mpf(y) / 2
            ref = complex(mpmath.pi * mpmath.expj(x) * 1j * mpmath.besselj(1, x))
        env = math.pi * math.sqrt(4 / math.pi) / math.sqrt(y)     # no overflow at 1.7e308
        assert abs(ref) > 1e-3 * env
        assert abs(got[k] - ref) <= 1e-13 * env, (y, got[k], ref)
        assert abs(got[k + len(ys)] - ref.conjugate()) <= 1e-13 * env
