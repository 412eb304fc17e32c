"""Tests of dafgen.vehicle.models: the paper's quarter-car numbers, half-car, Golden Car, SDOF."""

import numpy as np
import pytest
import scipy.linalg

from dafgen import models
from dafgen.vehicle.vehicle import Vehicle


def test_quarter_car_reproduces_paper_section_7_2():
    """'2.05 (2.05) Hz and 14.3 (13.3) Hz; modal damping 10% and 35%'."""
    qc = models.quarter_car()
    assert [round(f, 2) for f in qc.undamped_model_frequency_hz] == [2.05, 14.29]
    assert round(qc.undamped_model_frequency_hz[1], 1) == 14.3
    assert round(qc.undamped_frequency_hz[0], 2) == 2.05
    assert round(qc.undamped_frequency_hz[1], 1) == 14.3
    assert round(qc.frequency_hz[0], 2) == 2.05
    assert round(qc.frequency_hz[1], 1) == 13.3
    assert [round(100 * z) for z in qc.damping_ratio] == [10, 35]


def test_air_suspended_quarter_car_reproduces_paper():
    """k1 = 2e6 N/m: '1.54 and 12.3 Hz, damping ratios 17% and 37%'."""
    qc = models.quarter_car(k1=2e6)
    assert round(qc.frequency_hz[0], 2) == 1.54
    assert round(qc.frequency_hz[1], 1) == 12.3
    assert [round(100 * z) for z in qc.damping_ratio] == [17, 37]


def test_naive_reading_does_not_reproduce_paper():
    """The printed parameters read as one wheel station give 1.45 Hz, not 2.05 Hz."""
    m1, m2, k1, k2, c1, c2 = 3.6e4, 2.0e3, 4e6, 1.2e7, 8e4, 4e4
    spring = np.array([[1.0, -1.0], [-1.0, 1.0]])
    naive = Vehicle(np.diag([m1, m2]), k1 * spring, c1 * spring, [[0.0, 1.0]], [[2 * k2]],
                    [[2 * c2]], [0.0])
    assert round(naive.undamped_model_frequency_hz[0], 2) != 2.05
    naive1 = Vehicle(np.diag([m1, m2]), k1 * spring, c1 * spring, [[0.0, 1.0]], [[k2]],
                     [[c2]], [0.0])
    assert round(naive1.undamped_model_frequency_hz[0], 2) == 1.45


def test_quarter_car_matrices_follow_the_documented_reading():
    qc = models.quarter_car()
    mats = qc.matrices
    np.testing.assert_array_equal(mats["M"], np.diag([3.6e4, 4.0e3]))
    np.testing.assert_array_equal(mats["K_int"], [[2.4e7]])
    np.testing.assert_array_equal(mats["C_int"], [[8.0e4]])
    np.testing.assert_array_equal(qc.K, [[8e6, -8e6], [-8e6, 8e6 + 2.4e7]])
    np.testing.assert_array_equal(qc.C, [[1.6e5, -1.6e5], [-1.6e5, 1.6e5 + 8e4]])


def test_sdof_model():
    f0, zeta, k = 1.7, 0.35, 3e5
    veh = models.sdof(f0, zeta, k)
    m = veh.matrices["M"][0, 0]
    assert m == pytest.approx(k / (2 * np.pi * f0) ** 2, rel=1e-15)
    assert veh.matrices["C_int"][0, 0] == pytest.approx(2 * zeta * np.sqrt(k * m), rel=1e-15)
    assert veh.damping_ratio[0] == pytest.approx(zeta, rel=1e-12)
    assert veh.undamped_frequency_hz[0] == pytest.approx(f0, rel=1e-12)
    for bad in [dict(f0=0.0), dict(zeta=-0.1), dict(k=-1.0), dict(f0=np.nan)]:
        kw = dict(f0=1.0, zeta=0.1, k=1e5)
        kw.update(bad)
        with pytest.raises(ValueError):
            models.sdof(**kw)


def test_half_car_matrices():
    ks, kt, af, ar = 6e6, 1.75e6, 2.5, 2.5
    hc = models.half_car()
    K = hc.K
    expected = np.array([
        [2 * ks, ks * (af - ar), -ks, -ks],
        [ks * (af - ar), ks * (af**2 + ar**2), -ks * af, ks * ar],
        [-ks, -ks * af, ks + kt, 0.0],
        [-ks, ks * ar, 0.0, ks + kt],
    ])
    np.testing.assert_allclose(K, expected, rtol=1e-15)
    np.testing.assert_array_equal(hc.matrices["M"], np.diag([10500.0, 50000.0, 900.0, 900.0]))
    np.testing.assert_array_equal(hc.axle_positions, [0.0, 5.0])
    assert hc.n_contacts == 2 and hc.n_modes == 4
    # symmetric vehicle: bounce and pitch decouple; the bounce/axle-in-phase subsystem is a
    # quarter-car with masses (m_b/2, m_axle), springs k_s, k_t
    M2 = np.diag([10500.0 / 2, 900.0])
    K2 = np.array([[ks, -ks], [-ks, ks + kt]])
    f_bounce = np.sqrt(scipy.linalg.eigh(K2, M2, eigvals_only=True)) / (2 * np.pi)
    M3 = np.diag([50000.0 / af**2 / 2, 900.0])  # pitch: equivalent mass I/(2 a²) per axle
    f_pitch = np.sqrt(scipy.linalg.eigh(K2, M3, eigvals_only=True)) / (2 * np.pi)
    np.testing.assert_allclose(hc.undamped_model_frequency_hz,
                               np.sort(np.r_[f_bounce, f_pitch]), rtol=1e-12)


def test_golden_car_ratios():
    for ms in (1.0, 250.0):
        gc = models.golden_car(ms)
        mats = gc.matrices
        M = mats["M"]
        assert M[1, 1] / M[0, 0] == pytest.approx(0.15, rel=1e-15)
        assert mats["K_int"][0, 0] / ms == pytest.approx(653.0, rel=1e-15)
        assert -gc.K[0, 1] / ms == pytest.approx(63.3, rel=1e-15)
        assert -gc.C[0, 1] / ms == pytest.approx(6.0, rel=1e-15)
        assert mats["C_int"][0, 0] == 0.0
    # eigenvalues do not depend on m_s
    np.testing.assert_allclose(models.golden_car(1.0).eigenvalues,
                               models.golden_car(250.0).eigenvalues, rtol=1e-12)
