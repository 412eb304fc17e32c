"""dafgen.Profile: the DAF of a sampled (piecewise-linear) road profile.

References are independent of dafgen's code: Φ(γ, s) of the linear interpolant is
integrated exactly, segment by segment, through the antiderivative of e^{γ(s−ξ)}(A + Bξ) in
mpmath at 50+ digits (no φ-functions, no recursion); that reference is itself checked
against mpmath tanh-sinh quadrature. The accuracy bar is stated relative to
A(γ, s) = Σ_k |T_k(γ)|·|e^{γ(s−ξ_{k+1})}|, the sum of the absolute segment contributions
(module docstring of dafgen.road.profile).
"""

import math

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dafgen import daf
from dafgen.road.profile import Profile, phi1_phi2

EPS = np.finfo(float).eps


# ---------------------------------------------------------------- references
def mp_phi_partial(x, z, gamma, s, dps=50, exact=False):
    """γ ∫₀^s e^{γ(s−ξ)} r̃(ξ) dξ of the linear interpolant of (x, z), exactly, in mpmath.

    ξ = (x − x0)/(x_N − x0), r̃ = z − z0; on each segment r̃ = A + Bξ and
    ∫ e^{γ(s−t)}(A + Bt) dt = −e^{γ(s−t)}[(A + Bt)/γ + B/γ²].
    """
    with mp.workdps(dps):
        X = [mp.mpf(float(v)) for v in x]
        Z = [mp.mpf(float(v)) for v in z]
        b = X[-1] - X[0]
        xi = [(v - X[0]) / b for v in X]
        y = [v - Z[0] for v in Z]
        g = mp.mpc(complex(gamma).real, complex(gamma).imag)
        s = mp.mpf(float(s))
        if g == 0 or s == 0:
            return mp.mpc(0) if exact else 0j

        def F(t, A, B):
            return -mp.exp(g * (s - t)) * ((A + B * t) / g + B / g**2)

        tot = mp.mpc(0)
        for k in range(len(xi) - 1):
            a0, a1 = xi[k], min(xi[k + 1], s)
            if a1 <= a0:
                break
            B = (y[k + 1] - y[k]) / (xi[k + 1] - xi[k])
            A = y[k] - B * xi[k]
            tot += g * (F(a1, A, B) - F(a0, A, B))
        return tot if exact else complex(tot)


def digits_for(gamma, h_min):
    """Working digits: the antiderivative cancels like 1/(γh)² for small γh."""
    a = abs(complex(gamma)) * h_min
    return 50 + (int(2 * -math.log10(a)) if 0 < a < 1 else 0)


def abs_sum(p, gamma, s):
    """A(γ, s): Σ over segments before s of |γ| h (|y_k| + |y_end|) |e^{γ(s − ξ_end)}|."""
    xi, y = p.BREAKPOINTS, p.z - p.z[0]
    k = np.searchsorted(xi, s, side="left")
    ends = np.append(xi[1:k], s) if s > 0 else np.array([])
    if ends.size == 0:
        return 0.0
    starts = xi[:ends.size]
    yend = np.interp(ends, xi, y)
    h = ends - starts
    return float(np.sum(abs(gamma) * h * (np.abs(y[:ends.size]) + np.abs(yend))
                        * np.abs(np.exp(gamma * (s - ends)))))


def random_profile(rng, n, uniform=False):
    x = np.arange(n + 1) * 0.025 if uniform else np.cumsum(rng.uniform(0.2, 1.8, n + 1))
    z = np.cumsum(rng.normal(0, 1e-3, n + 1)) + rng.normal(0, 0.01)
    return Profile.from_samples(x, z)


# ---------------------------------------------------------------- the reference itself
def test_reference_matches_tanh_sinh_quadrature():
    x = np.array([0.0, 0.3, 0.45, 1.1, 1.4])
    z = np.array([0.0, -0.02, -0.035, -0.01, 0.004])
    for g in (-0.7 + 3j, 2.5 - 1j, -4 + 25j):
        for s in (0.5, 1.0):
            with mp.workdps(40):
                G = mp.mpc(g.real, g.imag)
                S = mp.mpf(s)
                X = [mp.mpf(float(v)) for v in x]
                xi = [(v - X[0]) / (X[-1] - X[0]) for v in X]
                y = [mp.mpf(float(v)) - mp.mpf(float(z[0])) for v in z]

                def r(t, xi=xi, y=y):
                    return _interp_mp(t, xi, y)

                pts = [v for v in xi if v < S] + [S]
                q = G * mp.quad(lambda t, G=G, S=S: mp.exp(G * (S - t)) * r(t), pts)
                ref = mp_phi_partial(x, z, g, s, dps=40, exact=True)
                assert abs(ref - q) <= mp.mpf(10) ** -30 * abs(ref)


def _interp_mp(t, xi, y):
    for k in range(len(xi) - 1):
        if xi[k] <= t <= xi[k + 1]:
            return y[k] + (y[k + 1] - y[k]) * (t - xi[k]) / (xi[k + 1] - xi[k])
    raise AssertionError("t outside [0, 1]")


# ---------------------------------------------------------------- φ-functions
def test_phi_functions_against_mpmath():
    rng = np.random.default_rng(3)
    r = 10.0 ** rng.uniform(-14, 3, 400)
    th = rng.uniform(np.pi / 2, 3 * np.pi / 2, 400)  # closed left half-plane
    z = r * np.exp(1j * th)
    z = np.concatenate([z, [0.0, 1e-300, -1.0, 1.0j, 0.999, -0.5 + 0.5j]])
    p1, p2 = phi1_phi2(z)
    worst = 0.0
    for zz, a, b in zip(z, p1, p2):
        dps = 60 + (int(-2 * math.log10(abs(zz))) if 0 < abs(zz) < 1 else 0)
        with mp.workdps(dps):  # (e^Z − 1 − Z)/Z² cancels like 1/|Z|²
            Z = mp.mpc(zz.real, zz.imag)
            if Z == 0:
                r1, r2 = mp.mpf(1), mp.mpf(1) / 2
            else:
                r1 = mp.expm1(Z) / Z
                r2 = (mp.expm1(Z) - Z) / Z**2
            e1 = abs(a - complex(r1)) / abs(complex(r1))
            e2 = abs(b - complex(r2)) / abs(complex(r2))
        worst = max(worst, e1, e2)
    assert worst <= 8 * EPS, worst
    assert phi1_phi2(0.0)[0] == 1.0 and phi1_phi2(0.0)[1] == 0.5


# ---------------------------------------------------------------- accuracy
GAMMAS = [1e-9 + 1e-9j, -1e-4 + 1e-3j, -0.3 + 2j, -5 + 40j, 120j, -200 + 3j, -30 + 900j,
          -1e4 + 1j, -2.5 + 1e4j]


@pytest.mark.parametrize("uniform", [False, True])
def test_phi_partial_against_exact_segments(uniform):
    rng = np.random.default_rng(11 + uniform)
    p = random_profile(rng, 40, uniform)
    h_min = float(np.min(np.diff(p.BREAKPOINTS)))
    s_values = np.concatenate([[0.0, 1e-12, 1.0], p.BREAKPOINTS[[1, 7, 20]],
                               rng.uniform(0, 1, 4)])
    worst = 0.0
    for g in GAMMAS:
        got = p.phi_partial(np.full(s_values.shape, g), s_values)
        for s, v in zip(s_values, got):
            ref = mp_phi_partial(p.x, p.z, g, s, dps=digits_for(g, min(h_min, s or 1)))
            A = abs_sum(p, g, s)
            err = abs(v - ref)
            if A == 0:
                assert v == 0
                continue
            worst = max(worst, err / (EPS * A))
    assert worst <= 16, worst


def test_phi_of_ten_thousand_segments():
    """1e4 segments: the sweep's rounding stays a few ε relative to A (measured ≤ 3.4)."""
    rng = np.random.default_rng(5)
    p = random_profile(rng, 10_000)
    q = random_profile(rng, 10_000, uniform=True)  # blocked route (few γ, equal spacing)
    worst = 0.0
    for prof, g, s in ((p, 2000j, 0.37), (q, -3 + 300j, 1.0)):
        ref = mp_phi_partial(prof.x, prof.z, g, s, dps=40)
        got = prof.phi(g) if s == 1.0 else prof.phi_partial(g, s)
        worst = max(worst, abs(got - ref) / (EPS * abs_sum(prof, g, s)))
    assert worst <= 16, worst


@pytest.mark.slow
def test_phi_of_ten_thousand_segments_more_points():
    rng = np.random.default_rng(6)
    for uniform in (False, True):
        p = random_profile(rng, 10_000, uniform)
        worst = 0.0
        for g in (-1e-3 + 1e-2j, -0.5 + 30j, -3 + 300j, -20 + 5000j):
            for s in (0.37, 1.0):
                ref = mp_phi_partial(p.x, p.z, g, s, dps=digits_for(g, 1e-4))
                got = p.phi_partial(g, s)
                worst = max(worst, abs(got - ref) / (EPS * abs_sum(p, g, s)))
        assert worst <= 16, worst


def test_pothole_profile_is_relatively_accurate_for_small_gamma():
    """A one-signed profile (a pothole on a level road): A = |Φ| as γ → 0, so the result is
    relatively accurate there (no cancellation between segments)."""
    x = np.linspace(0.0, 0.6, 301)
    z = -0.03 * np.sin(np.pi * x / 0.6) ** 2
    p = Profile.from_samples(x, z)
    for g in (-1e-12 + 1e-12j, -1e-6 + 1e-5j, -0.01 + 0.1j, -0.5 + 0.5j):
        ref = mp_phi_partial(x, z, g, 1.0, dps=digits_for(g, 1 / 300))
        assert abs(p.phi(g) - ref) <= 8 * EPS * abs(ref)


# ---------------------------------------------------------------- identities
def test_phi_partial_identities():
    rng = np.random.default_rng(2)
    p = random_profile(rng, 25)
    g = np.array([-0.4 + 7j, -3 - 2j, -0.01 + 0.2j])
    assert np.array_equal(p.phi_partial(g, 1.0), p.phi(g))
    assert np.all(p.phi_partial(g, 0.0) == 0)
    s = rng.uniform(0, 1, 5)
    a = p.phi_partial(g[:, None], s[None, :])
    assert a.shape == (3, 5)
    assert np.allclose(p.phi_partial(np.conj(g)[:, None], s[None, :]), np.conj(a),
                       rtol=0, atol=1e-15)
    # node values are exactly the sweep's
    nodes = p.phi_nodes(g)
    assert nodes.shape == (3, 26)
    assert np.array_equal(p.phi_partial(g[:, None], p.BREAKPOINTS[None, :]), nodes)
    # ∂Φ/∂s = γ(Φ + r̃(s)) (with ∂/∂s in ξ units), by central differences inside a segment
    s0 = 0.5 * (p.BREAKPOINTS[10] + p.BREAKPOINTS[11])
    hh = 1e-6 * (p.BREAKPOINTS[11] - p.BREAKPOINTS[10])
    fd = (p.phi_partial(g, s0 + hh) - p.phi_partial(g, s0 - hh)) / (2 * hh)
    exact = g * (p.phi_partial(g, s0) + p.shape(s0))
    assert np.allclose(fd, exact, rtol=1e-7, atol=1e-12)


def test_engine_call_pattern():
    """γ shaped (N, 1, p) against s shaped (N, K, 1), as the event engine calls it."""
    rng = np.random.default_rng(9)
    p = random_profile(rng, 300, uniform=True)
    lam = np.array([-1.5 + 12j, -8 + 60j])
    v = np.array([5.0, 12.0, 30.0])
    g = (lam * p.width / v[:, None])[:, None, :]
    s = np.sort(rng.uniform(0, 1, (3, 50, 1)), axis=1)
    out = p.phi_partial(g, s)
    assert out.shape == (3, 50, 2)
    for i, j, k in ((0, 3, 0), (1, 49, 1), (2, 20, 0)):
        ref = mp_phi_partial(p.x, p.z, g[i, 0, k], s[i, j, 0], dps=50)
        assert abs(out[i, j, k] - ref) <= 16 * EPS * abs_sum(p, g[i, 0, k], s[i, j, 0])


def test_repeated_gamma_rows_as_the_engine_passes_them():
    """γ (S, p) with each case's row repeated for its samples, s (S, 1): the distinct rows
    are swept once; the values equal the element-by-element ones."""
    rng = np.random.default_rng(4)
    p = random_profile(rng, 120)
    rows = np.array([[-1 + 10j, -5 + 70j], [-0.5 + 4j, -3 + 35j]])
    g = np.repeat(rows, [30, 20], axis=0)
    s = rng.uniform(0, 1, (50, 1))
    out = p.phi_partial(g, s)
    one = np.array([[p.phi_partial(g[i, j], s[i, 0]) for j in range(2)] for i in range(50)])
    assert np.max(np.abs(out - one)) <= 4 * EPS * np.max(np.abs(one))  # SIMD vs scalar


def test_shape_slope_and_levels():
    x = np.array([2.0, 2.5, 3.0, 4.0])
    z = np.array([0.1, 0.08, 0.12, 0.15])
    p = Profile.from_samples(x, z)
    assert p.start == 2.0 and p.width == 2.0 and p.SCALE == 1.0
    assert p.END_LEVEL == pytest.approx(0.05, abs=1e-16)
    assert list(p.BREAKPOINTS) == [0.0, 0.25, 0.5, 1.0]
    assert p.shape(0.0) == 0.0
    assert p.shape(0.25) == pytest.approx(-0.02, abs=1e-16)
    assert p.shape(-0.5) == 0.0 and p.shape(1.5) == p.END_LEVEL
    # slope per ξ: Δy/Δξ; right-hand at a breakpoint, left-hand at 1
    assert p.slope(0.0) == pytest.approx(-0.02 / 0.25)
    assert p.slope(0.25) == pytest.approx(0.04 / 0.25)
    assert p.slope(1.0) == pytest.approx(0.03 / 0.5)
    assert p.slope(1.2) == 0.0 and p.slope(-0.1) == 0.0
    assert p.feature() == (2.0, 1.0, 2.0, p)
    assert p.height(2.25) == pytest.approx(0.09)


# ---------------------------------------------------------------- convergence to a library shape
def test_sampled_cosine_converges_to_the_library_cosine():
    """A cosine pothole sampled at n + 1 points: Φ → Φ_cosine like h² (interpolation error).

    Errors are absolute (r̃ has peak 1): at 1001 samples they are ≤ 1.8e-6 for |γ| ≤ 80,
    measured order 2.00.
    """
    cos = daf("cosine")
    g = np.array([-0.5 + 3j, -2 + 20j, -10 + 80j, -0.1 + 1j])
    errs = []
    ns = [100, 200, 400, 1000]
    for n in ns:
        x = np.linspace(0.0, 1.0, n + 1)
        p = Profile.from_samples(x, -0.5 + 0.5 * np.cos(2 * np.pi * x))  # r̃ = −cosine shape
        errs.append(np.max(np.abs(p.phi(g) + cos.phi(g))))
    order = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert 1.98 < order < 2.02, (order, errs)
    assert errs[-1] < 1.8e-6  # 1001 samples


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize("x, z, match", [
    ([0, 1, 1, 2], [0, 0, 0, 0], r"x\[2\] = 1.0 m after x\[1\] = 1.0 m \(repeated position"),
    ([0, 2, 1], [0, 0, 0], r"strictly increasing: x\[2\].*positions go backwards"),
    ([0, 1, 2], [0, float("nan"), 0], r"z\[1\] is nan"),
    ([0, float("inf")], [0, 0], r"x\[1\] is inf"),
    ([0.0], [0.0], "at least 2 samples"),
    ([0, 1, 2], [0, 1], "same length"),
    ([[0, 1]], [[0, 1]], "1-dimensional"),
    (["a", "b"], [0, 1], "must be numbers, not strings"),
    # issue 20: the Vehicle's input rule (dafgen.checks.finite_array)
    ([0, 0.5, 1], [0, -0.01 + 1j, 0], "must be real; it has non-zero imaginary parts"),
    (["0", "0.5", "1"], [0, -0.01, 0], "must be numbers, not strings"),
    ([0, 0.5, 1], ["0", "-0.01", "0"], "must be numbers, not strings"),
    ([0, 0.5, 1], [False, True, False], "not booleans"),
    ([0, 0.5, 1], [0, None, 0], "None"),
])
def test_bad_samples(x, z, match):
    with pytest.raises(ValueError, match=match) as exc:
        Profile.from_samples(x, z)
    assert "\n" not in str(exc.value)


def test_bad_arguments():
    p = Profile.from_samples([0, 1, 2], [0, -0.01, 0])
    with pytest.raises(ValueError, match=r"s must be in \[0, 1\]"):
        p.phi_partial(-1 + 1j, 1.5)
    with pytest.raises(ValueError, match=r"s must be in \[0, 1\]"):
        p.phi_partial(-1 + 1j, float("nan"))
    with pytest.raises(ValueError, match="gamma contains NaN"):
        p.phi(complex("nan"))


# ---------------------------------------------------------------- moving average (footprint)
def test_moving_average_phi_against_mpmath():
    """Φ and Φ(·, s) of the piecewise-quadratic moving average, against mpmath quadrature
    of the average written from the exact antiderivative of the samples' interpolant."""
    rng = np.random.default_rng(21)
    x = np.cumsum(rng.uniform(0.02, 0.05, 25))
    z = np.cumsum(rng.normal(0, 1e-3, 25))
    p = Profile.from_samples(x, z)
    L = 0.12
    a = p.moving_average(L)
    with mp.workdps(30):
        X = [mp.mpf(float(v)) for v in x]
        Y = [mp.mpf(float(v)) - mp.mpf(float(z[0])) for v in z]
        C = [mp.mpf(0)]
        for k in range(len(X) - 1):
            C.append(C[-1] + (X[k + 1] - X[k]) * (Y[k] + Y[k + 1]) / 2)

        def R(u):
            if u <= X[0]:
                return mp.mpf(0)
            if u >= X[-1]:
                return C[-1] + Y[-1] * (u - X[-1])
            k = max(i for i in range(len(X) - 1) if X[i] <= u)
            m = (Y[k + 1] - Y[k]) / (X[k + 1] - X[k])
            return C[k] + Y[k] * (u - X[k]) + m * (u - X[k]) ** 2 / 2

        Lm = mp.mpf(L)
        x0 = mp.mpf(float(a.x[0]))
        b = mp.mpf(float(a.x[-1])) - x0

        def rL(xi):
            u = x0 + b * xi
            return (R(u + Lm / 2) - R(u - Lm / 2)) / Lm

        nodes = [(mp.mpf(float(v)) - x0) / b for v in a.x]
        worst = 0.0
        for g, s in ((-0.4 + 3j, 1.0), (-3 + 40j, 0.37), (250j, 1.0)):
            G, S = mp.mpc(g.real, g.imag), mp.mpf(s)
            pts = [v for v in nodes if v < S] + [S]
            ref = complex(G * mp.quad(lambda t, G=G, S=S: mp.exp(G * (S - t)) * rL(t),
                                      pts))
            got = a.phi(g) if s == 1.0 else a.phi_partial(g, s)
            worst = max(worst, abs(got - ref) / (EPS * max(abs(g), 1) * np.max(np.abs(
                a.z - a.z[0]))))
    assert worst <= 16, worst


# ---------------------------------------------------------------- properties
@st.composite
def two_profiles_and_gamma(draw):
    n = draw(st.integers(1, 30))
    steps = draw(st.lists(st.floats(0.01, 1.0), min_size=n, max_size=n))
    x = np.concatenate([[0.0], np.cumsum(steps)])
    za = np.array(draw(st.lists(st.floats(-0.05, 0.05), min_size=n + 1, max_size=n + 1)))
    zb = np.array(draw(st.lists(st.floats(-0.05, 0.05), min_size=n + 1, max_size=n + 1)))
    g = complex(draw(st.floats(-50, 0)), draw(st.floats(-200, 200)))
    s = draw(st.floats(0.0, 1.0))
    return x, za, zb, g, s


@settings(max_examples=80, deadline=None)
@given(two_profiles_and_gamma())
def test_phi_partial_properties(case):
    """Linear in the heights, conjugate-symmetric in γ, a constant offset does nothing, and a
    straight ramp r̃ = cξ has Φ(γ, s) = c(e^{γs} − 1 − γs)/γ (closed form, γ ≠ 0)."""
    x, za, zb, g, s = case
    pa, pb = Profile.from_samples(x, za), Profile.from_samples(x, zb)
    pab = Profile.from_samples(x, za + zb)
    a, b, ab = pa.phi_partial(g, s), pb.phi_partial(g, s), pab.phi_partial(g, s)
    bound = 64 * EPS * (abs_sum(pa, g, s) + abs_sum(pb, g, s) + abs_sum(pab, g, s)) + 1e-300
    assert abs(ab - (a + b)) <= bound
    assert abs(pa.phi_partial(np.conj(g), s) - np.conj(a)) <= bound
    shifted = Profile.from_samples(x, za + 3.0)
    assert abs(shifted.phi_partial(g, s) - a) <= bound + 64 * EPS * 3 * abs(g)
    ramp = Profile.from_samples(x, 0.02 * (x - x[0]) / (x[-1] - x[0]))
    if abs(g * s) > 1e-3:
        expect = 0.02 * (np.expm1(g * s) - g * s) / g
        assert abs(ramp.phi_partial(g, s) - expect) <= 1e-13 * max(1.0, abs(g)) * 0.02
