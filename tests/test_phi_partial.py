"""The partial DAF Φ(γ, s) = γ∫₀^s e^{γ(s−ξ)} r̃(ξ) dξ of every generated module (issue 9 §1).

Bar: |error| ≤ 8·ε·max(1, κ_γ, κ_s)·|Φ|, κ_γ = |γ ∂Φ/∂γ / Φ|, κ_s = |s ∂Φ/∂s / Φ|, on the
stress set of :mod:`partial_stress`, against :class:`reference.PartialReference` (mpmath
quadrature / steepest-descent rays at raised precision, independent of the generator).
The references are cached in ``tests/data/phi_partial_refs.json`` (minutes to compute);
the slow tests recompute a sample of them and check the reference's own two routes
against each other. Conventions: s is the fraction of the shape crossed (time origin:
the contact enters the irregularity at s = 0); γ = λb/v is dimensionless.
"""

import math

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from partial_stress import DATA, SHAPES, load, reference_for, shape_pairs

from dafgen import daf
from dafgen.codegen.shape_file import read_shape
from dafgen.codegen.validate import validate

EPS = 2.220446049250313e-16
BAR = 8.0
REFS = load()


def _errors(name):
    mod = daf(name)
    rows = np.array(REFS[name])
    g = rows[:, 0] + 1j * rows[:, 1]
    s = rows[:, 2]
    ref = rows[:, 3] + 1j * rows[:, 4]
    kappa = np.maximum(1.0, np.maximum(rows[:, 5], rows[:, 6]))
    got = mod.phi_partial(g, s)
    with np.errstate(invalid="ignore", divide="ignore"):
        err = np.where(ref == 0, np.where(got == 0, 0.0, np.inf),
                       np.abs(got - ref) / np.abs(ref) / (kappa * EPS))
    return g, s, got, ref, err


@pytest.mark.parametrize("name", SHAPES)
def test_cache_matches_stress_set(name):
    assert name in REFS, f"no cached references for {name}: run python tests/partial_stress.py"
    rows = np.array(REFS[name])
    pairs = shape_pairs(name)
    assert len(pairs) == len(rows)
    assert np.array_equal(rows[:, 0] + 1j * rows[:, 1], [p[0] for p in pairs])
    assert np.array_equal(rows[:, 2], [p[1] for p in pairs])


@pytest.mark.parametrize("name", SHAPES)
def test_accuracy_bar(name):
    g, s, got, ref, err = _errors(name)
    assert np.all(np.isfinite(got))
    i = int(np.argmax(err))
    assert err[i] <= BAR, (f"{name}: err {err[i]:.3g} x max(1, kappa) eps at gamma={g[i]!r}, "
                           f"s={s[i]!r}: got {got[i]!r}, reference {ref[i]!r}")
    # The stress set really contains the hard places.
    assert np.sum(s == 1.0) >= 10 and np.min(s[s > 0]) < 1e-9 and np.max(s[s < 1]) > 1 - 1e-9
    assert np.max(np.abs(g)) >= 1e4 * 0.999 and np.min(np.abs(g[g != 0])) < 1e-10


@pytest.mark.slow
@pytest.mark.parametrize("name", SHAPES)
def test_cached_references_recomputed(name):
    ref = reference_for(name)
    rows = REFS[name]
    rng = np.random.default_rng(7)
    for i in rng.choice(len(rows), size=6, replace=False):
        gr, gi, s, vr, vi, kg, ks = rows[i]
        v, kg2, ks2 = ref(complex(gr, gi), s)
        assert abs(v - complex(vr, vi)) <= 4 * EPS * abs(v)
        assert abs(max(kg2, ks2, 1) / max(kg, ks, 1) - 1) < 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("name", ["cosine", "trapezoid", "gaussian", "circular_arc"])
def test_reference_rays_agree_with_direct_quadrature(name):
    """The reference's two routes, at points where both apply (|γ| ≥ 200 near iℝ)."""
    ref = reference_for(name)
    for z, s in [(250j, 0.37), (-30 + 220j, 0.9), (400j, 1.0), (300j, 0.021)]:
        with mpmath.workdps(40):
            g = mpmath.mpc(z)
            direct = mpmath.mpc(0)
            rays = mpmath.mpc(0)
            for f, lo, hi in ref.pieces:
                a, b = mpmath.mpf(float(lo)), min(mpmath.mpf(float(hi)), mpmath.mpf(s))
                if b > a:
                    direct += ref._segment_direct(f, g, mpmath.mpf(s), a, b)
                    rays += ref._segment_rays(f, g, mpmath.mpf(s), a, b)
            assert abs(direct - rays) <= 1e-25 * abs(direct)


@pytest.mark.slow
def test_reference_slope_identity():
    """∂Φ/∂s = γ(Φ + r̃(s)), used for κ_s, checked on the reference by a difference."""
    ref = reference_for("half_sine")
    with mpmath.workdps(40):
        for z, s in [(3 - 4j, 0.3), (-20 + 2j, 0.71), (0.5j, 0.05)]:
            h = mpmath.mpf(10) ** -12
            v = ref._value(z, s, 40)
            up, down = ref._value(z, mpmath.mpf(s) + h, 40), ref._value(z, mpmath.mpf(s) - h, 40)
            d = (up - down) / 2 / h
            assert abs(d - mpmath.mpc(z) * (v + ref.shape(s))) <= 1e-20 * abs(d)


# --- contract -------------------------------------------------------------------------

@pytest.mark.parametrize("name", SHAPES)
def test_constants(name):
    mod = daf(name)
    valid = validate(read_shape(f"shapes/{name}.py").expr, name)
    expected = sorted({float(p.lo) for p in valid.pieces} | {1.0})
    assert mod.BREAKPOINTS == tuple(expected)
    assert mod.BREAKPOINTS[0] == 0.0 and mod.BREAKPOINTS[-1] == 1.0
    # END_LEVEL = r̃(1) of the validated (normalized) shape: 0 for a pothole
    end = float(valid.end_level)
    assert mod.END_LEVEL == end and abs(float(mod.shape(1.0)) - end) <= 1e-15
    assert mod.FUNCTIONS == ("phi", "phi_partial")


@pytest.mark.parametrize("name", SHAPES)
def test_bad_s(name):
    mod = daf(name)
    for bad in (-0.1, 1.0000001, float("nan"), [0.5, -1e-300]):
        with pytest.raises(ValueError, match=r"s must be in \[0, 1\]"):
            mod.phi_partial(1j, bad)


@pytest.mark.parametrize("name", ["cosine", "trapezoid", "circular_arc", "gaussian"])
def test_broadcasting(name):
    mod = daf(name)
    rng = np.random.default_rng(2)
    g = (-rng.uniform(0, 3, (4, 1, 3)) + 1j * rng.uniform(-50, 50, (4, 1, 3)))
    s = rng.uniform(0, 1, (4, 5, 1))
    out = mod.phi_partial(g, s)
    assert out.shape == (4, 5, 3) and out.dtype == np.complex128
    one = np.array([[[mod.phi_partial(g[i, 0, k], s[i, j, 0]) for k in range(3)]
                     for j in range(5)] for i in range(4)])
    # Same values up to rounding (numpy's vector and scalar exp may differ by an ulp).
    assert np.all(np.abs(out - one) <= 1e-13 * np.maximum(1, np.abs(one)))
    assert isinstance(mod.phi_partial(1j, 0.5), np.complex128)
    assert mod.phi_partial(np.zeros((0,)), 0.5).shape == (0,)


_gamma = st.builds(lambda a, t: a * np.exp(1j * t), st.floats(1e-8, 1e4),
                   st.floats(np.pi / 2, 1.5 * np.pi))


@pytest.mark.parametrize("name", SHAPES)
@settings(max_examples=40, deadline=None)
@given(g=_gamma)
def test_ends_exact(name, g):
    mod = daf(name)
    assert mod.phi_partial(g, 1.0) == mod.phi(g)
    assert mod.phi_partial(g, 0.0) == 0


@pytest.mark.parametrize("name", SHAPES)
@settings(max_examples=40, deadline=None)
@given(g=_gamma, s=st.floats(0.0, 1.0))
def test_conjugate_symmetry(name, g, s):
    mod = daf(name)
    a = mod.phi_partial(np.conj(g), s)
    b = np.conj(mod.phi_partial(g, s))
    # Both sides meet the bar against the same (conjugate) value: 2 x 8 eps max(1, kappa).
    h = 1e-7
    kg = abs(mod.phi_partial(g * (1 + h), s) - mod.phi_partial(g, s)) / h
    ks = abs(s * g * (mod.phi_partial(g, s) + mod.shape(s)))
    scale = max(abs(b), kg, ks)
    assert abs(a - b) <= 2 * BAR * EPS * scale * 1.5


@pytest.mark.parametrize("name", ["cosine", "poly4", "sin4", "gaussian", "circular_arc"])
@settings(max_examples=30, deadline=None)
@given(g=st.complex_numbers(max_magnitude=10.0).filter(lambda z: z.real <= 0),
       s=st.floats(0.05, 0.95))
def test_slope_identity(name, g, s):
    """∂Φ/∂s = γ(Φ(γ, s) + r̃(s)) by central differences (smooth shapes)."""
    mod = daf(name)
    h = 1e-5
    d = (mod.phi_partial(g, s + h) - mod.phi_partial(g, s - h)) / (2 * h)
    expect = g * (mod.phi_partial(g, s) + mod.shape(s))
    assert abs(d - expect) <= 1e-7 * (1 + abs(g)) ** 3


def test_cache_file_exists():
    assert DATA.exists() and set(SHAPES) <= set(REFS), \
        "run python tests/partial_stress.py to compute the references"
    assert math.isfinite(sum(len(v) for v in REFS.values()))


def test_shape_slope_self_check_refuses_a_wrong_module():
    """The generator's gate on shape()/slope() (issue 11 A) catches a wrong piece."""
    from dafgen.codegen import selfcheck

    valid = validate(read_shape("shapes/triangle.py").expr, "triangle")
    code = open("generated/triangle.py").read()
    module = selfcheck.load(code)
    e_r, e_d = selfcheck.shape_and_slope(module, valid, where="triangle")
    assert e_r <= 1e-15 and e_d <= 1e-15
    for fn in ("shape", "slope"):
        tampered = code.replace(f"def {fn}(xi):", f"def {fn}(xi):\n    xi = xi * 1.000001", 1)
        with pytest.raises(ValueError, match="shape\\(\\)/slope\\(\\) disagree"):
            selfcheck.shape_and_slope(selfcheck.load(tampered), valid, where="triangle")


def _bar_errors(got, rows):
    ref = rows[:, 3] + 1j * rows[:, 4]
    kappa = np.maximum(1.0, np.maximum(rows[:, 5], rows[:, 6]))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(ref == 0, np.where(got == 0, 0.0, np.inf),
                        np.abs(got - ref) / np.abs(ref) / (kappa * EPS))


@pytest.mark.parametrize("name", SHAPES)
def test_accuracy_bar_every_route(name):
    # The generated code takes different routes by call layout: a table of panel-start
    # values per distinct gamma (gamma broadcast against many s), prefixes carried per pair
    # (every gamma distinct), coefficients gathered per pair (few pairs per panel) or panel
    # by panel (>= 512 pairs per panel per block). Each must meet the bar on the stress set
    # against the cached mpmath references.
    mod = daf(name)
    rows = np.array(REFS[name])
    g = rows[:, 0] + 1j * rows[:, 1]
    s = rows[:, 2]
    n = g.size
    # gamma (n, 1) x s (1, n): the table route; the diagonal holds the stress pairs.
    grid = mod.phi_partial(g[:, None], s[None, :])
    err = _bar_errors(grid[np.arange(n), np.arange(n)], rows)
    assert np.max(err) <= BAR, f"{name}: table route err {np.max(err):.3g}"
    # Every gamma distinct, one full block (65536 pairs) of which >= 512 per panel lie past
    # the first panel start: the panel-by-panel route. The stress pairs come first; the
    # filler pairs (stress gammas, s uniform in [0.01, 0.99]) only fill the block.
    block = 65536
    rng = np.random.default_rng(4)
    gg = np.resize(g, block)
    ss = np.concatenate([s, rng.uniform(0.01, 0.99, block - n)])
    assert np.sum(ss >= mod._PP_A[0]) >= 512 * mod._PP_A.size
    got = mod.phi_partial(gg, ss)[:n]
    err = _bar_errors(got, rows)
    assert np.max(err) <= BAR, f"{name}: panel-by-panel route err {np.max(err):.3g}"
    # One pair per call (plain scalars) and calls of a few pairs: the small-call path
    # (plain complex arithmetic, panel-start values shared per distinct gamma).
    one = np.array([mod.phi_partial(complex(z), float(x)) for z, x in zip(g, s)])
    err = _bar_errors(one, rows)
    assert np.max(err) <= BAR, f"{name}: scalar call err {np.max(err):.3g}"
    k = mod._SMALL
    few = np.concatenate([mod.phi_partial(g[i:i + k], s[i:i + k]) for i in range(0, n, k)])
    err = _bar_errors(few, rows)
    assert np.max(err) <= BAR, f"{name}: small-call err {np.max(err):.3g}"


@pytest.mark.parametrize("name", SHAPES)
def test_small_calls_take_the_small_path(name):
    """Engine-sized calls (γ (1, K, p) × s) go through the small-call path and agree with the
    array path on the same pairs; NaN γ in a small call still gives NaN."""
    mod = daf(name)
    rng = np.random.default_rng(9)
    k = min(10, mod._SMALL // 4)          # 4 gammas x k values of s: one small call
    g = (-rng.uniform(0, 30, (1, 1, 4)) + 1j * rng.uniform(-200, 200, (1, 1, 4)))
    s = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, k - 2)]).reshape(1, k, 1)
    calls = []
    real = mod._partial_1
    mod._partial_1 = lambda *a: calls.append(1) or real(*a)
    try:
        small = mod.phi_partial(g, s)
    finally:
        mod._partial_1 = real
    assert len(calls) == 4 * k and small.shape == (1, k, 4)
    big = mod.phi_partial(np.broadcast_to(g, (32, k, 4)), np.broadcast_to(s, (32, k, 4)))[0]
    assert np.all(np.abs(small[0] - big) <= 1e-13 * np.maximum(np.abs(big), 1e-300))
    assert np.all(small[0, 0] == 0) and np.array_equal(small[0, 1], mod.phi(g[0, 0]))
    assert np.isnan(mod.phi_partial(np.array([np.nan, 1j]), 0.5)[0])
