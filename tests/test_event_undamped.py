"""Whole-event extremes with undamped modes (Re λ = 0), and the floors of
dafgen.vehicle.harmonics.signed_extremes, against dense sampling and independent DOP853 integration.

Conventions: SI units; F is the paper's Eq. (2) dynamic contact force, positive when the
tire unloads; ``force(t)`` / event times from the first contact's entry, τ of the harmonic
form from the start of its stretch.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dafgen import models
from dafgen.vehicle.harmonics import signed_extremes
from dafgen.vehicle.response import _signed_extremes_any
from dafgen.vehicle.simulation import simulate


def _dense(c, lam, off, t_max, n):
    t = np.linspace(0.0, t_max, n)
    F = off + np.real(np.exp(np.multiply.outer(t, lam)) @ c)
    return F.max(), F.min()


def test_undamped_half_car_whole_event_against_time_integration():
    """c_s = 0 (and no tire damping): every mode undamped. The window extremes (first entry
    to T_p, two passages and the free stretch between them) against dense samples of a
    DOP853 integration; event_peak is the larger of them and the after-T_p sum bound."""
    hc = models.half_car(c_s=(0.0, 0.0))
    assert np.all(hc.eigenvalues.real == 0)
    b, v = 0.5, 10.0
    r = hc.pothole("cosine", 0.01, b, v)
    w = r._whole()
    ext = w.extremes()
    T_p = float(r.passage_time)
    # dense grid with every event time (one-sided limits) and a fine grid
    ev = w.event_times()[0]
    t = np.unique(np.concatenate([np.linspace(0.0, T_p, 40001), ev]))
    sim = simulate(hc, "cosine", 0.01, b, v, t_after=0.1, t_eval=np.zeros(1), t_event=t)
    F = sim.event_force
    scale = np.max(np.abs(F))
    assert np.max(np.abs(r.force(t) - F)) <= 1e-8 * scale  # the engine's force itself
    for o in range(F.shape[1]):
        hi, lo = F[:, o].max(), F[:, o].min()
        assert ext["window_max"][0, o] >= hi - 1e-9 * scale
        assert ext["window_max"][0, o] <= hi + 1e-6 * scale
        assert ext["window_min"][0, o] <= lo + 1e-9 * scale
        assert ext["window_min"][0, o] >= lo - 1e-6 * scale
    bound = np.sum(r.amplitude, axis=-1)  # after T_p: Σ|c| per contact (approached)
    win = np.maximum(ext["window_max"][0], -ext["window_min"][0])
    assert np.allclose(r.event_peak, np.maximum(win, bound), rtol=1e-12, atol=0)
    assert np.all(np.isfinite(r.passage_peak))


def test_undamped_finite_stretch_against_dense_sampling():
    lam = np.array([25.0j, 61.3j, -3.0 + 40.0j])
    rng = np.random.default_rng(4)
    c = rng.normal(size=(5, 3)) + 1j * rng.normal(size=(5, 3))
    off = rng.normal(size=5)
    tmx = rng.uniform(0.2, 3.0, 5)
    fmax, tmax, fmin, tmin = signed_extremes(c, lam, off, tmx)
    for k in range(5):
        hi, lo = _dense(c[k], lam, off[k], tmx[k], 400_001)
        sc = np.sum(np.abs(c[k])) + abs(off[k])
        assert hi - 1e-9 * sc <= fmax[k] <= hi + 1e-6 * sc
        assert lo + 1e-9 * sc >= fmin[k] >= lo - 1e-6 * sc
        assert 0.0 <= tmax[k] <= tmx[k] and 0.0 <= tmin[k] <= tmx[k]


def test_undamped_infinite_horizon_is_refused_by_the_search():
    with pytest.raises(ValueError, match="finite tau_max"):
        signed_extremes(np.ones((1, 2), complex), np.array([3.0j, -1.0 + 5.0j]))
    with pytest.raises(ValueError, match="Re λ ≤ 0"):
        signed_extremes(np.ones((1, 1), complex), np.array([0.1 + 5.0j]), tau_max=[1.0])


def test_mixed_undamped_and_damped_after_the_passage():
    """Two undamped modes (incommensurate frequencies) and two damped ones over t ≥ 0: the
    supremum is the larger of the early maximum (while the damped part is still large) and
    the undamped sum bound Σ|c_u| + offset, which the force approaches again and again but
    never attains. Dense samples over a long horizon never exceed the result, and come close
    to it."""
    lam = np.array([20.0j, 20.0j * np.sqrt(2.0), -2.0 + 50.0j, -0.7 + 13.0j])
    rng = np.random.default_rng(8)
    c = rng.normal(size=(6, 4)) + 1j * rng.normal(size=(6, 4))
    c[:3, 2:] *= 4.0  # the early maximum wins
    c[3:, 2:] *= 0.01  # the undamped sum bound wins
    off = rng.normal(size=6) * 0.1
    fmax, tmax, fmin, tmin = _signed_extremes_any(c, lam, off)
    bound = np.sum(np.abs(c[:, :2]), axis=1)
    for k in range(6):
        hi, lo = _dense(c[k], lam, off[k], 200.0, 4_000_001)
        sc = np.sum(np.abs(c[k])) + abs(off[k])
        assert fmax[k] >= hi - 1e-12 * sc and fmin[k] <= lo + 1e-12 * sc
        assert fmax[k] <= hi + 2e-3 * sc and fmin[k] >= lo - 2e-3 * sc
        assert fmax[k] >= off[k] + bound[k] and fmin[k] <= off[k] - bound[k]
        if np.isinf(tmax[k]):  # the bound: approached, not attained
            assert fmax[k] == pytest.approx(off[k] + bound[k], rel=0, abs=1e-12 * sc)
        else:  # attained at tmax, above the bound
            at = off[k] + np.real(np.sum(c[k] * np.exp(tmax[k] * lam)))
            assert at == pytest.approx(fmax[k], rel=0, abs=1e-12 * sc)
            assert fmax[k] > off[k] + bound[k]
    assert np.all(np.isfinite(tmax[:3])) and np.sum(np.isinf(tmax[3:])) >= 2


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(-1.5, 1.5), st.floats(-1.5, 1.5),
       st.booleans())
def test_floors_give_the_exact_extreme_wherever_it_beats_them(seed, fh, fl, finite):
    """signed_extremes with floors: every value returned is a value of F at the returned
    time; it equals the floor-free extreme wherever that beats the floor."""
    rng = np.random.default_rng(seed)
    lam = np.array([-0.05 + 15.0j, -6.5 + 98.0j, -1.0 + 0.0j])
    c = rng.normal(size=(8, 3)) + 1j * rng.normal(size=(8, 3))
    off = rng.normal(size=8) * 0.2
    tmx = rng.uniform(0.1, 4.0, 8) if finite else None
    ref = signed_extremes(c, lam, off, tmx)
    scale = np.sum(np.abs(c), axis=1)
    floor_hi, floor_lo = ref[0] + fh * scale * 0.3, ref[2] + fl * scale * 0.3
    got = signed_extremes(c, lam, off, tmx, floor_hi=floor_hi, floor_lo=floor_lo)
    for val, t, r, beats in ((got[0], got[1], ref[0], ref[0] > floor_hi),
                             (got[2], got[3], ref[2], ref[2] < floor_lo)):
        at = off + np.real(np.sum(c * np.exp(np.where(np.isinf(t), 0.0, t)[:, None] * lam),
                                  axis=1))
        fin = np.isfinite(t)
        assert np.allclose(val[fin], at[fin], rtol=0, atol=1e-12 * scale[fin].max())
        assert np.all(np.abs(val[beats] - r[beats]) <= 1e-12 * scale[beats])
    assert np.all(got[0] <= ref[0] + 1e-12 * scale) and np.all(got[2] >= ref[2] - 1e-12 * scale)
