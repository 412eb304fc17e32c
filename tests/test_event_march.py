"""The marched partial DAF of the whole-event sampling pass (dafgen.vehicle.event._phi_march,
_phi_near) against phi_partial at every sample, against mpmath quadrature of
Φ(γ, s) = γ ∫₀^s e^{γ(s−ξ)} r̃(ξ) dξ, and the engine's extremes with the march against the
same engine evaluating phi_partial at every sample (the previous path).

Conventions as in dafgen.vehicle.event: SI units, F positive when the tire unloads, t from the first
contact's entry.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest

import dafgen.vehicle.event as ev
import dafgen.vehicle.event_phi as event_phi
from dafgen import daf, models
from dafgen.vehicle.event import WholeEvent, _phi_march, _phi_near

MARCHED = ["cosine", "half_sine", "triangle", "trapezoid", "gaussian", "poly2", "poly4", "sin4"]
LAM = np.array([-0.0358 + 15.28j, -6.76 + 98.8j, -30.0 + 300.0j, -1e-3 + 2.0j, -50.0 + 0.0j,
                -400.0 + 0.0j])


def _segments(mod, bv, rng):
    """Sampling-pass layout: one segment per piece of the shape, uniform samples at most
    h = 2π/(8 max|λ|) apart in t and at least 8, s clipped to the piece (as the engine)."""
    bp = np.asarray(mod.BREAKPOINTS, dtype=float)
    h = 2 * np.pi / (8 * np.max(np.abs(LAM)))
    s_all, j_all = [], []
    for lo, hi in zip(bp[:-1], bp[1:], strict=True):
        cnt = max(int(np.ceil((hi - lo) * bv / h)) + 1, 8 + int(rng.integers(0, 5)))
        j = np.arange(cnt)
        s_all.append(np.clip(lo + (hi - lo) * (j / (cnt - 1)), lo, hi))
        j_all.append(j)
    return np.concatenate(s_all), np.concatenate(j_all)


@pytest.mark.parametrize("name", MARCHED)
def test_march_matches_phi_partial_at_every_sample(name):
    mod = daf(name)
    rng = np.random.default_rng(5)
    worst = 0.0
    for bv in 10 ** np.linspace(-3.5, 0.7, 25):  # b/v [s]: |γ| from 1e-6 to 2e3
        gamma = (LAM * bv)[None, :]
        s, j = _segments(mod, bv, rng)
        case = np.zeros(s.size, dtype=int)
        phi1 = np.asarray(mod.phi(gamma), dtype=complex)
        got = _phi_march(mod, gamma, case, s, j, phi1)
        ref = np.asarray(mod.phi_partial(np.repeat(gamma, s.size, axis=0), s[:, None]))
        starts = np.flatnonzero(j == 0)
        scale = np.maximum.reduceat(np.abs(ref), starts, axis=0)  # per segment and mode
        seg = np.cumsum(j == 0) - 1
        worst = max(worst, float(np.max(np.abs(got - ref) / scale[seg])))
    assert worst <= 2e-13, worst


def _phi_mp(gamma, s):
    with mpmath.workdps(40):
        g = mpmath.mpc(gamma.real, gamma.imag)
        sm = mpmath.mpf(s)
        f = lambda x: mpmath.exp(g * (sm - x)) * mpmath.sin(mpmath.pi * x) ** 2  # noqa: E731
        return complex(g * mpmath.quad(f, mpmath.linspace(0, sm, 6)))


def test_march_matches_quadrature():
    """An independent reference: mpmath quadrature of Φ(γ, s) for the cosine shape."""
    mod = daf("cosine")
    gamma = np.array([[-0.05 + 1.5j, -2.0 + 40.0j, -6.5 + 98.0j, -30.0 + 0.0j]])
    cnt = 23
    j = np.arange(cnt)
    s = j / (cnt - 1)
    got = _phi_march(mod, gamma, np.zeros(cnt, int), s, j, np.asarray(mod.phi(gamma)))
    worst = 0.0
    for k in range(gamma.shape[1]):
        ref = np.array([_phi_mp(gamma[0, k], float(x)) for x in s])
        worst = max(worst, float(np.max(np.abs(got[:, k] - ref)) / np.max(np.abs(ref))))
    assert worst <= 1e-13, worst


def test_failed_check_falls_back_to_phi_partial(monkeypatch):
    """A segment whose marched middle/end values miss phi_partial's by more than the
    tolerance is evaluated by phi_partial at every sample (tolerance 0 forces that)."""
    mod = daf("triangle")
    rng = np.random.default_rng(2)
    gamma = (LAM * 0.03)[None, :]
    s, j = _segments(mod, 0.03, rng)
    case = np.zeros(s.size, dtype=int)
    ref = np.asarray(mod.phi_partial(np.repeat(gamma, s.size, axis=0), s[:, None]))
    monkeypatch.setattr(event_phi, "_MARCH_TOL", 0.0)  # (where _phi_march reads it)
    got = _phi_march(mod, gamma, case, s, j, np.asarray(mod.phi(gamma)))
    inner = (s != 0.0) & (s != 1.0)  # there the identities Φ(γ,0)=0, Φ(γ,1)=Φ(γ) are used
    assert np.array_equal(got[inner], ref[inner])


@pytest.mark.parametrize("name", ["cosine", "triangle", "gaussian"])
def test_phi_near_matches_phi_partial(name):
    mod = daf(name)
    rng = np.random.default_rng(9)
    bp = np.asarray(mod.BREAKPOINTS)
    n = 400
    bv = 10 ** rng.uniform(-3, 0.5, n)
    gamma = LAM[None, :] * bv[:, None]
    piece = rng.integers(0, bp.size - 1, n)
    lo, hi = bp[piece], bp[piece + 1]
    step = np.minimum((hi - lo) / 7, 2 * np.pi / (8 * np.max(np.abs(LAM))) / bv)
    s0 = lo + rng.uniform(0, 1, n) * (hi - lo - step)
    s = s0 + rng.uniform(0, 1, n) * step
    P0 = np.asarray(mod.phi_partial(gamma, s0[:, None]))
    ref = np.asarray(mod.phi_partial(gamma, s[:, None]))
    got = _phi_near(mod, gamma, P0, s0, s)
    scale = np.maximum(np.abs(ref), np.abs(P0))
    assert np.max(np.abs(got - ref) / scale) <= 1e-12


@pytest.mark.parametrize("vname,shape", [("half_car", "cosine"), ("quarter_car", "half_sine"),
                                         ("golden_car", "triangle"), ("half_car", "gaussian")])
def test_extremes_with_march_equal_the_phi_partial_path(vname, shape):
    """Every extreme of the whole event, marched Φ against phi_partial at every sample and
    every refinement iterate (the engine with the march switched off), ≤ 1e-9 relative."""
    veh = getattr(models, vname)()
    rng = np.random.default_rng(17)
    n = 120
    b, v = rng.uniform(0.05, 3.0, n), rng.uniform(2.0, 40.0, n)
    r = veh.pothole(shape, 0.02, b, v)
    w = r._whole()
    assert all(f["march"] for f in w.features)
    new = w.extremes()
    old = WholeEvent(w.terms, [ev.Feature(np.zeros(n), np.full(n, -0.02), b, daf(shape))], v)
    for f in old.features:
        f["march"] = False
    ref = old.extremes()
    for key in ("window_max", "window_min", "passage_max", "passage_min"):
        scale = np.max(np.abs(np.stack([ref["window_max"], ref["window_min"]])), axis=0)
        assert np.max(np.abs(new[key] - ref[key]) / scale) <= 1e-9, key


def test_march_only_where_the_shape_is_cheap_and_smooth():
    """Generated modules march; a moving average (each shape value a quadrature), a profile
    and the circular arc (unbounded edge slope, no tire damping here) keep phi_partial; a
    module may decide itself (EVENT_MARCH)."""
    import types

    qc = models.quarter_car(c2=0.0)  # no tire damping, so the arc is accepted
    hc = models.half_car()
    assert qc.pothole("cosine", 0.02, 0.5, 10.0)._whole().features[0]["march"]
    assert not qc.pothole("circular_arc", 0.02, 0.5, 10.0)._whole().features[0]["march"]
    fp = hc.pothole("triangle", 0.02, 0.4, [10.0], footprint=0.25)._whole()
    assert not fp.features[0]["march"]
    mod = daf("cosine")
    off = types.SimpleNamespace(**{k: getattr(mod, k) for k in (
        "phi", "phi_partial", "shape", "slope", "BREAKPOINTS", "END_LEVEL", "EXPRESSION")},
        EVENT_MARCH=False)
    w = WholeEvent(hc.modal_terms(), [ev.Feature(0.0, -0.02, 0.5, off)], np.array([10.0]))
    assert not w.features[0]["march"]
    ref = hc.pothole("cosine", 0.02, 0.5, 10.0)._whole().extremes()
    got = w.extremes()
    assert np.allclose(got["window_max"], ref["window_max"], rtol=1e-12, atol=0)


def test_equal_segments_are_marched_once_with_the_same_values():
    """The axles of one case cross a feature on identical s grids: such segments share one
    march (and its checks); the values must be those of the segments marched alone, and
    segments of other cases or other grids must not be mixed up."""
    mod = daf("triangle")
    rng = np.random.default_rng(12)
    gamma = np.stack([LAM * 0.05, LAM * 0.4])  # two cases
    s, j = _segments(mod, 0.05, rng)
    s2, j2 = _segments(mod, 0.4, rng)
    phi1 = np.asarray(mod.phi(gamma))
    # case 0 twice (two axles), case 1 once with its own grid, case 0's grid under case 1
    S = np.concatenate([s, s, s2, s])
    J = np.concatenate([j, j, j2, j])
    C = np.concatenate([np.zeros(s.size, int), np.zeros(s.size, int), np.ones(s2.size, int),
                        np.ones(s.size, int)])
    got = _phi_march(mod, gamma, C, S, J, phi1)
    alone = [_phi_march(mod, gamma, np.full(x.size, cc), x, jj, phi1)
             for x, jj, cc in ((s, j, 0), (s2, j2, 1), (s, j, 1))]
    want = np.concatenate([alone[0], alone[0], alone[1], alone[2]])
    assert np.array_equal(got, want)
    ref = np.asarray(mod.phi_partial(gamma[C], S[:, None]))
    assert np.max(np.abs(got - ref)) <= 1e-12 * np.max(np.abs(ref))
