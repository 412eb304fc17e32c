"""The pieces of the faster whole-event search (dafgen/event.py), each against an
independent reference: the Hermite start of the refinement against a cubic whose maximum is
known in closed form; the shared Φ evaluation of the axles (one phi_partial call for samples
of equal s, carried by ∂Φ/∂s = γ(Φ + r̃)) against mpmath quadrature of Φ(γ, s); the derivative
dF/dt the search uses against central differences of the force at raised resolution.

Conventions as in dafgen.vehicle.event: SI units, F positive when the tire unloads, t from the first
contact's entry.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dafgen import daf, models
from dafgen.vehicle.event import _hermite_max, _phi_shared


@settings(max_examples=200, deadline=None)
@given(root=st.floats(0.02, 0.98), other=st.floats(1.2, 50.0), scale=st.floats(0.1, 1e4),
       a=st.floats(-5.0, 5.0), H=st.floats(1e-4, 3.0))
def test_hermite_start_is_exact_for_a_cubic(root, other, scale, a, H):
    # f′(t) = −scale·(u − root)(u + other), u = (t − a)/H: f′ > 0 at a, < 0 at a + H, and f
    # is a cubic, so its Hermite interpolant is f itself: the maximum is at u = root.
    def f(u):
        return -scale * (u ** 3 / 3 + (other - root) * u ** 2 / 2 - root * other * u) * H

    def fp(u):
        return -scale * (u - root) * (u + other)

    A, B = np.array([a]), np.array([a + H])
    x = _hermite_max(A, B, np.array([f(0.0)]), np.array([f(1.0)]),
                     np.array([fp(0.0)]), np.array([fp(1.0)]))
    assert abs(x[0] - (a + H * root)) <= 1e-11 * H + 4e-16 * abs(a)
    assert A[0] < x[0] < B[0]


def _phi_mp(gamma, s):
    """Φ(γ, s) = γ ∫₀^s e^{γ(s−ξ)} r̃(ξ) dξ for the cosine r̃ = (1 − cos 2πξ)/2, mpmath."""
    with mpmath.workdps(40):
        g = mpmath.mpc(gamma.real, gamma.imag)
        sm = mpmath.mpf(s)

        def integrand(x):
            return mpmath.exp(g * (sm - x)) * (1 - mpmath.cos(2 * mpmath.pi * x)) / 2

        val = g * mpmath.quad(integrand, mpmath.linspace(0, sm, 5))
        return complex(val)


def test_shared_phi_matches_quadrature():
    mod = daf("cosine")
    rng = np.random.default_rng(7)
    gamma = np.array([[-0.3 + 12j, -2.0 + 40j], [-0.05 + 1.5j, -6.5 + 98j]])  # (cases, p)
    base = np.sort(rng.uniform(0, 1, 6))
    # the same s of two axles up to rounding (1e-14 apart), plus distinct ones
    s = np.concatenate([base, base + 1e-14, base[:2] + 3e-10, [0.0, 1.0]])
    s = np.clip(s, 0.0, 1.0)
    case = rng.integers(0, 2, s.size)
    case[: 2 * base.size] = np.tile(np.arange(base.size) % 2, 2)
    Phi = _phi_shared(mod, gamma, case, s, True)
    worst = 0.0
    for n in range(s.size):
        for k in range(gamma.shape[1]):
            ref = _phi_mp(gamma[case[n], k], float(s[n]))
            scale = abs(gamma[case[n], k]) * max(float(s[n]), 1e-300)  # |Φ| ≤ |γ| s max r̃
            worst = max(worst, abs(Phi[n, k] - ref) / scale)
    assert worst <= 1e-12, worst


@pytest.mark.parametrize("vname", ["half_car", "quarter_car"])
def test_search_derivative_matches_differences_of_the_force(vname):
    """dF/dt from one Φ evaluation (the ODE form) against central differences of F(t)."""
    veh = getattr(models, vname)()
    r = veh.pothole("cosine", 0.02, np.array([0.4, 2.0]), np.array([8.0, 25.0]))
    w = r._whole()
    c = np.repeat(np.arange(w.N), 50)
    t_end = w.end_time()
    u = np.tile(np.linspace(0.013, 0.987, 50), w.N)
    t = u * t_end[c]
    ev = w.event_times()
    # keep samples away from event times (the derivative jumps there)
    near = np.min(np.abs(t[:, None] - ev[c]), axis=1) < 1e-3 * t_end[c]
    c, t = c[~near], t[~near]
    F, dF = w._evaluate(c, t, t, deriv=True)
    d = 1e-6 * t_end[c]
    Fp = w._evaluate(c, t + d, t)
    Fm = w._evaluate(c, t - d, t)
    fd = (Fp - Fm) / (2 * d[:, None])
    scale = np.max(np.abs(dF))
    assert np.max(np.abs(fd - dF)) <= 1e-6 * scale
    assert np.allclose(F, w._evaluate(c, t, t), rtol=0, atol=1e-12 * np.max(np.abs(F)))


@pytest.mark.parametrize("vname,n,speeds,footprint", [
    ("half_car", 400, (4.0, 11.0, 33.0), None), ("quarter_car", 150, (2.5, 20.0), None),
    ("half_car", 300, (6.0, 30.0), 0.25), ("quarter_car", 150, (3.0, 25.0), 0.1)])
def test_pruned_profile_search_against_dense_force(vname, n, speeds, footprint):
    """Sampled profiles (piecewise linear; with a footprint, their moving average, piecewise
    quadratic): segments whose chord bound cannot beat the best
    end value are skipped (``_can_beat``); the extremes must still match dense sampling of
    force(t) (20 per smallest segment duration, both one-sided limits at every node), and
    most segments must actually be skipped."""
    from dafgen.road.profile import Profile
    from dafgen.road.road import traverse

    veh = getattr(models, vname)()
    rng = np.random.default_rng(11 + n)
    x = np.cumsum(rng.uniform(0.01, 0.04, n))
    z = np.cumsum(rng.normal(0.0, 1e-3, n))
    z[n // 2:n // 2 + 8] -= 0.03  # a pothole in the rough road
    prof = Profile.from_samples(x, z)
    try:  # the general engine (roads of profiles only may take dafgen.road.profile_event)
        res = traverse(veh, prof, np.array(speeds), footprint=footprint, engine="general")
    except TypeError:
        res = traverse(veh, prof, np.array(speeds), footprint=footprint)
    w = res._whole()
    assert w._linear
    ext = w.extremes()
    ev = w.event_times()
    T = w.end_time()
    kept = []
    for k in range(len(speeds)):
        e = ev[k]
        seg = np.diff(e)
        inner = np.linspace(0.0, 1.0, 22)[1:-1]
        t = np.concatenate([(e[:-1, None] + seg[:, None] * inner[None, :]).ravel(), e,
                            np.maximum(e - 1e-13 * T[k], 0.0)])
        t = np.unique(t[(t >= 0) & (t <= T[k])])
        tt = np.zeros((w.N, t.size))
        tt[k] = t  # force(t) takes one row of times per case
        F = w.force(tt)[k]
        for o in range(F.shape[1]):
            hi, lo = np.max(F[:, o]), np.min(F[:, o])
            scale = np.max(np.abs(F[:, o]))
            assert ext["window_max"][k, o] >= hi - 1e-10 * scale
            assert ext["window_min"][k, o] <= lo + 1e-10 * scale
            # dense sampling misses at most a tiny curvature term on segments this short
            assert ext["window_max"][k, o] <= hi + 1e-5 * scale
            assert ext["window_min"][k, o] >= lo - 1e-5 * scale
        L = seg[None, :]
        mid = (e[:-1] + 0.5 * seg)[None, :]
        cc = np.full(L.shape, k)
        on = w._on_index(cc.ravel(), mid.ravel()).reshape(L.shape) >= 0
        kept.append(np.count_nonzero(w._can_beat(cc, e[None, :-1], L, mid, on)) /
                    np.count_nonzero(on))
    assert max(kept) < 0.5, kept
