"""Tests of dafgen.vehicle.response: harmonic peaks, total peaks, array conventions, bad input."""

import numpy as np
import pytest

from dafgen import models
from dafgen.vehicle.response import harmonic_peak, total_peak


class LocalCosine:
    """Test-local cosine shape r̃ = (1 − cos 2πξ)/2 with its exact Φ (a 'user module')."""

    NAME = "local_cosine"

    @staticmethod
    def phi(g):
        g = np.asarray(g, dtype=complex)
        return 2 * np.pi**2 * np.expm1(g) / (g * g + 4 * np.pi**2)

    @staticmethod
    def shape(x):
        x = np.asarray(x, dtype=float)
        return np.where((x >= 0) & (x <= 1), 0.5 * (1 - np.cos(2 * np.pi * x)), 0.0)

    @staticmethod
    def slope(x):
        x = np.asarray(x, dtype=float)
        return np.where((x >= 0) & (x <= 1), np.pi * np.sin(2 * np.pi * x), 0.0)


def test_local_cosine_phi_matches_quadrature():
    from scipy.integrate import quad

    def integrand(x, g, part):
        val = np.exp(g * (1 - x)) * (1 - np.cos(2 * np.pi * x)) / 2
        return val.real if part == 0 else val.imag

    for g in [0.3 + 2j, -1.5 + 7j, -4.0 + 0.5j, -0.2 - 9j]:
        re, im = (quad(integrand, 0, 1, args=(g, part), epsabs=1e-14, epsrel=1e-13)[0]
                  for part in (0, 1))
        ref = g * (re + 1j * im)
        assert abs(LocalCosine.phi(g) - ref) < 1e-12 * abs(ref)


def _dense_max(c, lam, t_max, n=200_001):
    """Plain dense sampling of |Re{c e^{λt}}| on [0, t_max] (a lower bound of the sup)."""
    t = np.linspace(0.0, t_max, n)
    f = np.abs(np.real(c * np.exp(lam * t)))
    k = np.argmax(f)
    return f[k], t[k]


@pytest.mark.parametrize("zeta", [0.0, 0.02, 0.1, 0.3, 0.6, 0.9, 0.99])
def test_harmonic_peak_matches_dense_sampling(zeta):
    rng = np.random.default_rng(int(zeta * 100))
    w0 = 2 * np.pi * 3.0
    lam = w0 * (-zeta + 1j * np.sqrt(1 - zeta**2))
    worst = 0.0
    for phase in np.r_[np.linspace(-np.pi, np.pi, 13), rng.uniform(-np.pi, np.pi, 5)]:
        c = 2.5 * np.exp(1j * phase)
        peak, t_pk = harmonic_peak(c, lam)
        # an undamped harmonic peaks within one period; otherwise sample until e^{αt} ≪ 1
        t_max = 1.0 / 3.0 if zeta == 0 else min(30.0 / (zeta * w0), 1.0)
        ref, _ = _dense_max(c, lam, t_max)
        worst = max(worst, abs(peak - ref) / ref)
        # the reported time really attains the peak
        assert abs(abs(np.real(c * np.exp(lam * t_pk))) - peak) <= 1e-12 * peak
        assert peak >= ref * (1 - 1e-12)  # closed form is the sup; sampling can only be lower
    assert worst < 1e-6


def test_harmonic_peak_overdamped_and_conjugate():
    # real eigenvalue: monotonic decay, peak at t = 0 equals |Re c|
    peak, t_pk = harmonic_peak(np.array([3.0 + 0j, -2.0 + 0j]), np.array([-5.0 + 0j, -0.1 + 0j]))
    np.testing.assert_allclose(peak, [3.0, 2.0], rtol=1e-15)
    np.testing.assert_array_equal(t_pk, [0.0, 0.0])
    # Im λ < 0 describes the same real signal with c conjugated
    c, lam = 1.0 - 2.0j, -3.0 + 20.0j
    assert harmonic_peak(c, lam)[0] == pytest.approx(harmonic_peak(np.conj(c), np.conj(lam))[0],
                                                     rel=1e-14)


def test_harmonic_peak_branches_against_sampling():
    """Both branches (peak at T_p, peak later) occur and both match sampling."""
    lam = 2 * np.pi * 2.0 * (-0.3 + 1j * np.sqrt(1 - 0.09))
    seen = set()
    for phase in np.linspace(-np.pi, np.pi, 41):
        c = np.exp(1j * phase)
        peak, t_pk = harmonic_peak(c, lam)
        seen.add(bool(t_pk > 0))
        ref, _ = _dense_max(c, lam, 2.0, n=400_001)
        assert abs(peak - ref) <= 1e-6 * ref
    assert seen == {True, False}


def _force_series_max(c_row, lam, t_max, n):
    """Dense sampling, then a second dense sampling around the best sample."""
    t = np.linspace(0.0, t_max, n)
    f = np.abs(np.real(np.exp(np.multiply.outer(t, lam)) @ c_row))
    k = np.argmax(f)
    h = t[1] - t[0]
    t2 = np.linspace(max(t[k] - h, 0.0), t[k] + h, 20001)
    f2 = np.abs(np.real(np.exp(np.multiply.outer(t2, lam)) @ c_row))
    return max(f.max(), f2.max())


def test_total_peak_matches_dense_sampling_random_series():
    rng = np.random.default_rng(7)
    lam = np.array([-0.5 + 6.0j, -3.0 + 40.0j, -8.0 + 0j, -1.0 + 13.0j])
    c = rng.normal(size=(6, 4)) + 1j * rng.normal(size=(6, 4))
    c[:, 2] = c[:, 2].real  # real eigenvalue → real coefficient
    val, tim = total_peak(c, lam)
    for row in range(c.shape[0]):
        ref = _force_series_max(c[row], lam, 12.0, 1_200_001)
        assert abs(val[row] - ref) <= 1e-9 * ref
        f_at = abs(np.real(np.sum(c[row] * np.exp(lam * tim[row]))))
        assert f_at == pytest.approx(val[row], rel=1e-12)


def test_total_peak_of_vehicles_matches_sampled_contact_force():
    for veh, b, v in [(models.quarter_car(), 0.6, 4.0), (models.half_car(), 0.5, 8.0),
                      (models.sdof(2.0, 1.5, 1e5), 0.3, 2.0)]:
        r = veh.pothole(LocalCosine, 0.01, b, v)
        horizon = max(3.0, 2 * float(np.max(r.total_peak_time)))
        t = np.linspace(0.0, horizon, 300_001)
        F = np.abs(r.contact_force(t))
        h = t[1] - t[0]
        for i in range(veh.n_contacts):
            k = np.argmax(F[:, i])
            t2 = np.linspace(max(t[k] - h, 0.0), t[k] + h, 2001)  # refine the best sample
            ref = max(F[k, i], np.abs(r.contact_force(t2)[:, i]).max())
            assert abs(r.total_peak[i] - ref) <= 1e-9 * ref
            assert r.total_peak[i] >= ref * (1 - 1e-12)


def test_broadcast_shapes_and_contact_force_shape():
    veh = models.half_car()
    depth = np.array([0.01, -0.02, 0.03]).reshape(3, 1, 1)
    width = np.array([0.2, 0.5, 1.0, 2.0]).reshape(1, 4, 1)
    speed = np.linspace(5.0, 25.0, 5).reshape(1, 1, 5)
    r = veh.pothole(LocalCosine, depth, width, speed)
    m, p = 2, veh.n_modes
    for name in ("complex_amplitude", "amplitude", "phase", "peak", "peak_time"):
        assert getattr(r, name).shape == (3, 4, 5, m, p), name
    assert r.total_peak.shape == (3, 4, 5, m)
    assert r.passage_time.shape == (3, 4, 5)
    t = np.linspace(0, 0.5, 14).reshape(2, 7)
    F = r.contact_force(t)
    assert F.shape == (3, 4, 5, 2, 7, m)
    # each grid point equals a scalar call
    one = veh.pothole(LocalCosine, -0.02, 1.0, 15.0)
    np.testing.assert_allclose(r.complex_amplitude[1, 2, 2], one.complex_amplitude, rtol=1e-13)
    np.testing.assert_allclose(F[1, 2, 2], one.contact_force(t), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(r.passage_time[0, 1, 3], (0.5 + 5.0) / 20.0, rtol=1e-15)


def test_amplitude_phase_reconstruct_harmonics():
    """F^{j,i}(t) = f e^{αt} cos(ωt + φ) (Eq. 29) sums to contact_force."""
    veh = models.quarter_car()
    r = veh.pothole(LocalCosine, 0.01, 0.8, 6.0)
    t = np.linspace(0, 2, 501)
    lam = veh.eigenvalues
    harm = (r.amplitude[..., None, :, :] * np.exp(lam.real * t[:, None, None])
            * np.cos(lam.imag * t[:, None, None] + r.phase[..., None, :, :]))
    F = r.contact_force(t)
    np.testing.assert_allclose(harm.sum(-1), F, atol=1e-9 * np.abs(F).max())


def test_depth_sign_and_linearity():
    veh = models.quarter_car()
    a = veh.pothole(LocalCosine, 0.01, 0.7, 5.0)
    b = veh.pothole(LocalCosine, -0.03, 0.7, 5.0)
    np.testing.assert_allclose(b.complex_amplitude, -3 * a.complex_amplitude, rtol=1e-14)
    np.testing.assert_allclose(b.peak, 3 * a.peak, rtol=1e-13)


def test_response_bad_input():
    veh = models.quarter_car()
    with pytest.raises(ValueError, match="width must be > 0"):
        veh.pothole(LocalCosine, 0.01, 0.0, 5.0)
    with pytest.raises(ValueError, match="width must be > 0"):
        veh.pothole(LocalCosine, 0.01, [0.5, -1.0], 5.0)
    with pytest.raises(ValueError, match="speed must be > 0"):
        veh.pothole(LocalCosine, 0.01, 0.5, 0.0)
    with pytest.raises(ValueError, match="speed must be > 0"):
        veh.pothole(LocalCosine, 0.01, 0.5, -3.0)
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match="NaN or inf"):
            veh.pothole(LocalCosine, bad, 0.5, 5.0)
        with pytest.raises(ValueError, match="NaN or inf"):
            veh.pothole(LocalCosine, 0.01, [0.5, bad], 5.0)
        with pytest.raises(ValueError, match="NaN or inf"):
            veh.pothole(LocalCosine, 0.01, 0.5, bad)
    with pytest.raises(ValueError, match="lacks phi"):
        veh.pothole(object(), 0.01, 0.5, 5.0)
    r = veh.pothole(LocalCosine, 0.01, 0.5, 5.0)
    with pytest.raises(ValueError, match="only after the pothole"):
        r.contact_force([-0.1, 0.2])


def test_library_shape_by_name_and_unknown_name():
    library = pytest.importorskip("dafgen.library")
    veh = models.quarter_car()
    r = veh.pothole("cosine", 0.01, 0.7, 5.0)
    ref = veh.pothole(LocalCosine, 0.01, 0.7, 5.0)
    np.testing.assert_allclose(r.complex_amplitude, ref.complex_amplitude, rtol=1e-12)
    with pytest.raises(ValueError, match="cosine"):
        veh.pothole("no_such_shape", 0.01, 0.7, 5.0)
    assert library is not None


def test_factored_harmonic_peak_against_dense_sampling_and_the_direct_formula():
    """The per-harmonic peaks of a vehicle with simple modes (one arctan per point and mode:
    response._harmonic_peak_factored) against dense sampling of |Re(c e^{λt})| over t ≥ 0
    (independent of both formulas; the first extreme is within one period) and against the
    per-harmonic closed form (_harmonic_peak_modes), including c = 0 and both wraps."""
    from dafgen.vehicle.response import _harmonic_peak_factored, _harmonic_peak_modes

    rng = np.random.default_rng(11)
    lam = np.array([-0.3 + 12.0j, -0.04 + 17.0j, -6.5 + 97.0j, -30.0 + 80.0j])
    G = rng.normal(size=(3, 4)) + 1j * rng.normal(size=(3, 4))
    G[2, 1] = 0.0  # a contact that does not see mode 1
    M = rng.normal(size=(400, 4)) + 1j * rng.normal(size=(400, 4))
    M[:5] = 0.0
    c = G[None, :, :] * M[:, None, :]
    pk, tk = _harmonic_peak_factored(c, lam, G)
    pk0, tk0 = _harmonic_peak_modes(c, lam)
    assert np.max(np.abs(pk - pk0) / np.maximum(pk0, 1e-300)) <= 1e-14
    assert np.max(np.abs(tk - tk0)) <= 1e-14
    assert np.all(pk[:5] == 0.0) and np.all(tk[:5] == 0.0)
    t = np.linspace(0.0, 2 * np.pi / 12.0, 20001)  # one period of the slowest mode
    for k in range(4):
        F = np.abs((c[:, :, k, None] * np.exp(lam[k] * t)).real)  # (400, 3, T)
        dense = np.max(F, axis=-1)
        assert np.all(pk[..., k] >= dense * (1 - 1e-12))
        assert np.all(pk[..., k] <= dense * (1 + 1e-6) + 1e-300)


def test_factored_peaks_with_a_mode_no_contact_sees():
    """The factored per-harmonic peak (c_o = G[o,k]/G[r,k]·c_r) when one mode has G = 0 at
    every contact: zero peaks there, and the same as the direct closed form elsewhere."""
    from dafgen.vehicle.response import _harmonic_peak_factored, harmonic_peak

    rng = np.random.default_rng(0)
    lam = np.array([-0.5 + 10j, -1.0 + 30j, -2.0 + 50j])
    G = rng.normal(size=(3, 3)) + 1j * rng.normal(size=(3, 3))
    G[:, 1] = 0.0
    M = rng.normal(size=(50, 3)) + 1j * rng.normal(size=(50, 3))
    c = G[None] * M[:, None, :]
    pk, tk = _harmonic_peak_factored(c, lam, G)
    pk0, tk0 = harmonic_peak(c, lam)
    assert np.all(pk[..., 1] == 0.0)
    assert np.allclose(pk, pk0, rtol=4e-15, atol=0) and np.allclose(tk, tk0, rtol=0, atol=1e-15)


def test_whole_event_search_in_two_processes_equals_one():
    """vehicle.pothole(..., workers=2): the whole-event search of many cases in two real
    processes (cases dealt out in turn) gives this process's results to rounding."""
    from dafgen import models
    from dafgen.vehicle.response import MIN_CASES_PER_WORKER

    veh = models.half_car(c_t=(2e3, 3e3))
    w = np.linspace(0.05, 2.0, 80)[:, None]
    v = np.linspace(3.0, 35.0, 60)[None, :]
    assert w.size * v.size >= 2 * MIN_CASES_PER_WORKER
    one = veh.pothole("half_sine", 0.02, w, v)
    two = veh.pothole("half_sine", 0.02, w, v, workers=2)
    scale = np.max(one.event_peak)
    for q in ("event_peak", "passage_peak", "max_force", "min_force", "max_load", "min_load"):
        assert np.max(np.abs(getattr(two, q) - getattr(one, q))) <= 1e-13 * scale, q
    assert np.array_equal(two.lift_off, one.lift_off)
    assert np.array_equal(two.event_peak_after, one.event_peak_after)
    tt, t1 = two.event_peak_time, one.event_peak_time
    assert np.max(np.abs(tt - t1)) <= 1e-12 * np.max(t1)


def dafgen_road():
    from dafgen.road.road import Road

    return Road([(0.0, "cosine", 0.01, 0.5)])


def test_workers_rules():
    from dafgen import models

    veh = models.quarter_car()
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError, match="workers must be an integer"):
            veh.pothole("cosine", 0.01, 0.5, 10.0, workers=bad)
    with pytest.raises(ValueError, match="workers must be an integer"):
        veh.traverse(dafgen_road(), 10.0, workers=0)
    # few cases, or a shape object another process cannot import: this process
    r = veh.pothole("cosine", 0.01, [0.3, 0.5], 10.0, workers=2)
    assert np.all(np.isfinite(r.event_peak))


def test_road_search_in_two_processes_equals_one():
    """traverse(..., workers=2) over many speeds (road march and profile march) equals one
    process to rounding."""
    from dafgen import models
    from dafgen.road.profile import Profile
    from dafgen.road.road import Road

    veh = models.half_car()
    speeds = np.linspace(5.0, 35.0, 4200)
    x = np.linspace(0.0, 1.2, 61)
    prof = Profile.from_samples(x, -0.01 * np.sin(np.pi * x / 1.2) ** 2)
    for road, engine in ((Road([(0.0, "cosine", 0.015, 0.6), (4.0, "ramp", 0.01, 0.3)]),
                          "road"), (Road([(1.0, prof)]), "profile")):
        one = veh.traverse(road, speeds)
        two = veh.traverse(road, speeds, workers=2)
        assert one.engine == two.engine == engine
        scale = np.max(one.event_peak)
        for q in ("event_peak", "max_load", "min_load", "passage_peak"):
            assert np.max(np.abs(getattr(two, q) - getattr(one, q))) <= 1e-13 * scale, q
        assert np.array_equal(two.lift_off, one.lift_off)
