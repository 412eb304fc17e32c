"""Signed extremes of decaying harmonic sums (dafgen.vehicle.harmonics) against dense sampling."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dafgen import models
from dafgen.vehicle.harmonics import signed_extremes


def _dense(c, lam, off, t_max, n=400_001):
    t = np.linspace(0.0, t_max, n)
    F = off + np.real(np.exp(np.multiply.outer(t, lam)) @ c)
    return F.max(), F.min()


def test_half_car_slow_body_modes_against_dense_sampling():
    """The half-car's body modes decay at 0.04 1/s while the axle modes decay at 6.5 1/s:
    the multi-rate search leaves the axle modes out late, and must still be exact."""
    veh = models.half_car()
    lam = veh.eigenvalues
    rng = np.random.default_rng(3)
    c = (rng.normal(size=(6, lam.size)) + 1j * rng.normal(size=(6, lam.size)))
    c[:, :2] *= 0.05  # body modes small, so the maximum is early, the search long
    fmax, tmax, fmin, tmin = signed_extremes(c * 1e4, lam)
    for k in range(6):
        hi, lo = _dense(c[k] * 1e4, lam, 0.0, 12.0, n=1_200_001)
        scale = max(hi, -lo)
        assert fmax[k] >= hi - 1e-9 * scale and fmax[k] <= hi + 1e-6 * scale
        assert fmin[k] <= lo + 1e-9 * scale and fmin[k] >= lo - 1e-6 * scale
        F_at = np.real(np.exp(tmax[k] * lam) @ (c[k] * 1e4))
        assert F_at == pytest.approx(fmax[k], rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(0.02, 0.9), st.floats(0.5, 80.0),
                          st.floats(-1.0, 1.0), st.floats(-1.0, 1.0)),
                min_size=1, max_size=4),
       st.floats(-0.5, 0.5))
def test_random_sums_with_offset(modes, offset):
    zeta = np.array([m[0] for m in modes])
    wn = np.array([m[1] for m in modes])
    lam = -zeta * wn + 1j * wn * np.sqrt(1 - zeta**2)
    c = np.array([m[2] + 1j * m[3] for m in modes])
    fmax, tmax, fmin, tmin = signed_extremes(c[None], lam, [offset])
    t_max = 30.0 / np.min(zeta * wn)
    hi, lo = _dense(c, lam, offset, t_max, n=200_001)
    hi, lo = max(hi, offset), min(lo, offset)  # the limit at infinity is a supremum too
    scale = max(abs(hi), abs(lo), 1e-12)
    # dense sampling is a lower bound for the max (upper for the min) within its step error
    step = t_max / 200_000
    slack = 0.125 * np.sum(np.abs(c) * np.abs(lam) ** 2) * step**2 + 1e-12 * scale
    assert hi - 1e-12 * scale <= fmax[0] <= hi + slack
    assert lo - slack <= fmin[0] <= lo + 1e-12 * scale


def test_real_modes_and_bad_input():
    lam = np.array([-2.0 + 0j, -30.0 + 0j])
    c = np.array([[1.0, -3.0]])
    fmax, tmax, fmin, tmin = signed_extremes(c, lam)
    t = np.linspace(0, 10, 2_000_001)
    F = np.exp(np.multiply.outer(t, lam)).real @ c[0].real
    # dense sampling is a bound from below for the max, within its step error
    assert F.max() - 1e-14 <= fmax[0] <= F.max() + 1e-9
    assert fmin[0] == pytest.approx(F.min(), rel=1e-12)  # the minimum is at t = 0
    with pytest.raises(ValueError, match="Re λ ≤ 0"):
        signed_extremes(c, np.array([1.0 + 1j, -1.0]))
    with pytest.raises(ValueError, match="must be"):
        signed_extremes(np.ones((2, 3)), lam)


def test_many_realistic_rows_with_bounded_windows_against_dense_sampling():
    """Half-car after-T_p harmonics of 240 random potholes (body modes at 0.2 % damping, axle
    modes at 7 %), each searched on a random window [0, tau_max] or [0, inf): the multi-rate
    search (modes left out late, blocks of changing step) must match dense sampling. A
    one-block inconsistency at a rate change once missed extremes by up to 24 %."""
    veh = models.half_car()
    rng = np.random.default_rng(11)
    n = 120
    res = veh.pothole("cosine", 0.02, rng.uniform(0.05, 3.0, n), rng.uniform(2.0, 40.0, n))
    c = res.complex_amplitude.reshape(-1, veh.n_modes)  # 240 rows
    lam = veh.eigenvalues
    tau_max = np.where(rng.random(c.shape[0]) < 0.75, rng.uniform(0.02, 3.0, c.shape[0]),
                       np.inf)
    fmax, tmax, fmin, tmin = signed_extremes(c, lam, None, tau_max)
    for k in range(c.shape[0]):
        T = tau_max[k] if np.isfinite(tau_max[k]) else 60.0
        t = np.linspace(0.0, T, 60_001)
        F = np.real(np.exp(np.multiply.outer(t, lam)) @ c[k])
        if not np.isfinite(tau_max[k]):
            F = np.r_[F, 0.0]  # the limit at infinity
        scale = np.max(np.abs(F))
        step = T / 60_000
        slack = 0.125 * np.sum(np.abs(c[k]) * np.abs(lam) ** 2) * step**2 + 1e-12 * scale
        assert F.max() - 1e-12 * scale <= fmax[k] <= F.max() + slack, k
        assert F.min() - slack <= fmin[k] <= F.min() + 1e-12 * scale, k
        assert np.all((tmax[k] <= T) | np.isinf(tmax[k]))


@pytest.mark.parametrize("c,tau_max", [
    # an extreme between two blocks where the sampled mode set changes
    ([-15625.07784793 + 4621.84300731j, 17944.6519897 - 2228.29293807j,
      366.78710433 - 35.75369559j, -320.15391536 + 17.49375087j], 0.6896193771626298),
    # a maximum between the last sample and the end of the window
    ([146.3179849776695 - 581.7118482242131j, -2230.69053812131 + 1517.9741792183972j,
      9.300424684311002 - 1.9537667557765728j, -8.486484711566167 + 1.8762110882164584j],
     0.5741428571428571),
])
def test_regressions_found_by_dense_sampling(c, tau_max):
    lam = models.half_car().eigenvalues
    c = np.array([c])
    fmax, tmax, fmin, tmin = signed_extremes(c, lam, None, [tau_max])
    t = np.linspace(0.0, tau_max, 1_000_001)
    F = np.real(np.exp(np.multiply.outer(t, lam)) @ c[0])
    scale = np.max(np.abs(F))
    assert fmax[0] == pytest.approx(F.max(), abs=1e-9 * scale)
    assert fmin[0] == pytest.approx(F.min(), abs=1e-9 * scale)
