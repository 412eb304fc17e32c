"""Tests of dafgen.vehicle.vehicle:modal data, normalisation, ordering, I/O, errors."""

import numpy as np
import pytest
import scipy.linalg

from dafgen import models
from dafgen.vehicle.vehicle import Vehicle


class Cos:
    """Test-local cosine shape with its exact Φ(γ) = 2π²(e^γ − 1)/(γ² + 4π²)."""

    @staticmethod
    def phi(g):
        g = np.asarray(g, dtype=complex)
        return 2 * np.pi**2 * np.expm1(g) / (g * g + 4 * np.pi**2)


def _qc_matrices(m1=400.0, m2=40.0, k1=2e4, k2=2e5, c1=1500.0, c2=100.0):
    M = np.diag([m1, m2])
    K = k1 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    C = c1 * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return M, K, C, np.array([[0.0, 1.0]]), np.array([[k2]]), np.array([[c2]])


def two_identical_axles(L=3.0):
    """Two identical, decoupled quarter-cars in tandem: every eigenvalue is double."""
    M, K, C, S, Ki, Ci = _qc_matrices()
    Z = np.zeros((2, 2))
    MM = np.block([[M, Z], [Z, M]])
    KK = np.block([[K, Z], [Z, K]])
    CC = np.block([[C, Z], [Z, C]])
    SS = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    return Vehicle(MM, KK, CC, SS, np.diag([Ki[0, 0]] * 2), np.diag([Ci[0, 0]] * 2), [0.0, L])


def test_state_matrix_is_eq4():
    M, K, C, S, Ki, Ci = _qc_matrices()
    veh = Vehicle(M, K, C, S, Ki, Ci, [0.0])
    Ks, Cs = K + S.T @ Ki @ S, C + S.T @ Ci @ S
    A = np.block([[np.zeros((2, 2)), np.eye(2)],
                  [-np.linalg.solve(M, Ks), -np.linalg.solve(M, Cs)]])
    np.testing.assert_allclose(veh.state_matrix, A, rtol=1e-14)
    np.testing.assert_allclose(veh.K, Ks)
    np.testing.assert_allclose(veh.C, Cs)


@pytest.mark.parametrize("build", [models.quarter_car, models.half_car,
                                   lambda: models.sdof(3.0, 1.6, 1e5)])
def test_eigenvectors_and_normalisation(build):
    veh = build()
    A = veh.state_matrix
    phi, psi, lam = veh.right_eigenvectors, veh.left_eigenvectors, veh.vector_eigenvalues
    np.testing.assert_allclose(A @ phi, phi * lam, atol=1e-9 * np.abs(A).max())
    np.testing.assert_allclose(A.T @ psi, psi * lam.conj(), atol=1e-9 * np.abs(A).max())
    gram = psi.conj().T @ phi
    target = np.diag(np.where(lam.imag == 0, 1.0, 2.0))  # ψ*φ = 2 for pairs (Section 3)
    np.testing.assert_allclose(gram, target, atol=1e-10)
    # ψ_j is also orthogonal to the conjugate right vectors φ_{-k}
    cplx = lam.imag != 0
    np.testing.assert_allclose((psi.conj().T @ phi.conj())[:, cplx], 0, atol=1e-10)
    # φ_{k+n} = λ φ_k (structure of A)
    n = A.shape[0] // 2
    np.testing.assert_allclose(phi[n:], phi[:n] * lam, atol=1e-10 * np.abs(phi).max())


def test_mode_order_and_inspection_sdof():
    f0, zeta = 2.5, 0.2
    veh = models.sdof(f0, zeta, 2e5)
    w0 = 2 * np.pi * f0
    lam = w0 * (-zeta + 1j * np.sqrt(1 - zeta**2))
    np.testing.assert_allclose(veh.eigenvalues, [lam], rtol=1e-13)
    np.testing.assert_allclose(veh.frequency_hz, [f0 * np.sqrt(1 - zeta**2)], rtol=1e-13)
    np.testing.assert_allclose(veh.undamped_frequency_hz, [f0], rtol=1e-12)
    np.testing.assert_allclose(veh.damping_ratio, [zeta], rtol=1e-12)


def test_overdamped_sdof_has_two_real_modes():
    f0, zeta = 2.0, 1.5
    veh = models.sdof(f0, zeta, 1e5)
    w0 = 2 * np.pi * f0
    exact = w0 * (-zeta + np.array([1, -1]) * np.sqrt(zeta**2 - 1))  # |.| increasing
    np.testing.assert_allclose(veh.eigenvalues, exact, rtol=1e-12)
    assert np.all(veh.eigenvalues.imag == 0)
    np.testing.assert_allclose(veh.damping_ratio, [1.0, 1.0])
    np.testing.assert_allclose(veh.frequency_hz, [0.0, 0.0])
    np.testing.assert_allclose(veh.undamped_frequency_hz, [f0, f0], rtol=1e-9)


def test_ordering_by_damped_frequency():
    for veh in (models.half_car(), models.quarter_car(), models.golden_car()):
        f = veh.frequency_hz
        assert np.all(np.diff(f) >= 0)
        assert np.all(veh.eigenvalues.imag >= 0)


def test_G_and_D_definitions_quarter_car():
    """G (Eq. 27) and D(v) (Eq. 25) from the eigenvectors, recomputed here."""
    veh = models.half_car()
    mats = veh.matrices
    n = 4
    phi, psi, lam = veh.right_eigenvectors, veh.left_eigenvectors, veh.vector_eigenvalues
    S, Ki, Ci = mats["contact"], mats["K_int"], mats["C_int"]
    G = np.stack([(Ki + lam[k] * Ci) @ S @ phi[:n, k] for k in range(lam.size)], axis=1)
    np.testing.assert_allclose(veh.G, G, rtol=1e-12)
    Minv = np.linalg.inv(mats["M"])
    v = 12.0
    l_pos = veh.axle_positions
    for k in range(lam.size):
        D1 = psi[n:, k].conj() @ Minv @ S.T @ Ki
        D2 = psi[n:, k].conj() @ Minv @ S.T @ Ci
        Dk = np.sum((D1 / lam[k] + D2) * np.exp(lam[k] * (l_pos[-1] - l_pos) / v))
        assert veh.D(v)[k] == pytest.approx(Dk, rel=1e-12)
    np.testing.assert_allclose(veh.GD(v), veh.G * veh.D(v)[None, :], rtol=1e-12)


def test_repeated_eigenvalues_grouped_and_combined():
    L, v, b = 3.0, 7.0, 0.6
    tandem = two_identical_axles(L)
    single = Vehicle(*_qc_matrices(), [0.0])
    assert tandem.n_modes == 2
    np.testing.assert_array_equal(tandem.multiplicity, [2, 2])
    np.testing.assert_allclose(tandem.eigenvalues, single.eigenvalues, rtol=1e-12)
    rt = tandem.pothole(Cos, 0.02, b, v)
    rs = single.pothole(Cos, 0.02, b, v)
    # Rear axle leaves at T_p: its harmonics are the single car's. The front axle left L/v
    # earlier: its harmonics are the single car's advanced by L/v.
    lam = single.eigenvalues
    np.testing.assert_allclose(rt.complex_amplitude[1], rs.complex_amplitude[0], rtol=1e-10)
    np.testing.assert_allclose(rt.complex_amplitude[0],
                               rs.complex_amplitude[0] * np.exp(lam * L / v), rtol=1e-10)
    np.testing.assert_allclose(rt.amplitude[0], rs.amplitude[0] * np.exp(lam.real * L / v),
                               rtol=1e-10)
    t = np.linspace(0, 2, 101)
    np.testing.assert_allclose(rt.contact_force(t)[:, 0], rs.contact_force(t + L / v)[:, 0],
                               atol=1e-10 * np.abs(rs.contact_force(t)).max())


def test_repeated_eigenvalues_in_rotated_coordinates():
    """Same tandem in mixed coordinates z' = Q z: the eigenspace basis is arbitrary, the
    combined harmonics must not be."""
    ref = two_identical_axles()
    mats = ref.matrices
    Q = np.linalg.qr(np.random.default_rng(3).normal(size=(4, 4)))[0]
    veh = Vehicle(Q.T @ mats["M"] @ Q, Q.T @ mats["K_free"] @ Q, Q.T @ mats["C_free"] @ Q,
                  mats["contact"] @ Q, mats["K_int"], mats["C_int"], ref.axle_positions)
    np.testing.assert_array_equal(veh.multiplicity, [2, 2])
    a = veh.pothole(Cos, 0.01, 0.4, 9.0)
    b = ref.pothole(Cos, 0.01, 0.4, 9.0)
    np.testing.assert_allclose(a.complex_amplitude, b.complex_amplitude, rtol=1e-9)


def test_critically_damped_is_detected():
    with pytest.raises(ValueError, match="defective"):
        models.sdof(2.0, 1.0, 1e5)
    # so close to critical that the eigenvectors are too ill-conditioned (κ ≈ 4.5e5)
    for zeta in (1.0 - 1e-10, 1.0 + 1e-12):
        with pytest.raises(ValueError, match="defective"):
            models.sdof(2.0, zeta, 1e5)


def test_nearly_critical_still_works_and_is_consistent():
    # ζ slightly off critical on both sides: no error, forces continuous in ζ
    lo = models.sdof(2.0, 1.0 - 1e-4, 1e5).pothole(Cos, 0.01, 0.5, 5.0)
    hi = models.sdof(2.0, 1.0 + 1e-4, 1e5).pothole(Cos, 0.01, 0.5, 5.0)
    t = np.linspace(0, 1, 11)
    np.testing.assert_allclose(lo.contact_force(t), hi.contact_force(t), rtol=2e-3, atol=1e-3)


def test_from_modal_matches_matrix_vehicle():
    ref = models.quarter_car()
    mats = ref.matrices
    M, K, C = mats["M"], ref.K, ref.C
    # independent linearisation: first companion form as a generalized eigenproblem
    n = 2
    Aa = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    Bb = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    lam, V = scipy.linalg.eig(Aa, Bb)
    keep = lam.imag > 0
    lam, phi = lam[keep], V[:n, keep]
    Q = 1.0 / np.einsum("ik,ijk,jk->k", phi, 2 * lam[None, None, :] * M[:, :, None]
                        + C[:, :, None], phi)
    veh = Vehicle.from_modal(lam, mats["contact"] @ phi, Q, mats["K_int"], mats["C_int"], [0.0])
    assert veh.n_dof is None and veh.state_matrix is None
    for b, v in [(0.5, 4.0), (2.0, 20.0)]:
        np.testing.assert_allclose(veh.pothole(Cos, 0.01, b, v).complex_amplitude,
                                   ref.pothole(Cos, 0.01, b, v).complex_amplitude, rtol=1e-9)


@pytest.mark.parametrize("suffix", [".json", ".npz"])
def test_save_load_roundtrip(tmp_path, suffix):
    modal = Vehicle.from_modal([-1.0 + 10.0j, -3.0 + 0j], [[1.0, 0.4]], [0.05 - 0.01j, 0.02],
                               [[1e5]], [[10.0]], [0.0])
    for veh in (models.half_car(), two_identical_axles(), modal):
        path = tmp_path / ("veh" + suffix)
        veh.save(path)
        back = Vehicle.load(path)
        np.testing.assert_array_equal(back.eigenvalues, veh.eigenvalues)
        np.testing.assert_array_equal(back.multiplicity, veh.multiplicity)
        a = back.pothole(Cos, 0.01, [0.3, 0.9], 11.0)
        b = veh.pothole(Cos, 0.01, [0.3, 0.9], 11.0)
        np.testing.assert_array_equal(a.complex_amplitude, b.complex_amplitude)
        if veh.K is not None:
            np.testing.assert_array_equal(back.K, veh.K)
        else:
            assert back.K is None and back.matrices is None


def test_save_load_errors(tmp_path):
    veh = models.sdof(2.0, 0.1, 1e5)
    with pytest.raises(ValueError, match="use .json or .npz"):
        veh.save(tmp_path / "v.txt")
    (tmp_path / "x.json").write_text('{"format": "other"}')
    with pytest.raises(ValueError, match="not a dafgen vehicle"):
        Vehicle.load(tmp_path / "x.json")


# ------------------------------------------------------------------ bad input
def _good():
    return dict(zip(["M", "K", "C", "contact", "K_int", "C_int"], _qc_matrices(), strict=True),
                axle_positions=[0.0])


@pytest.mark.parametrize("key,value,match", [
    ("M", np.ones((2, 3)), "M must have shape"),
    ("K", np.ones((3, 3)), "K must have shape"),
    ("C", np.ones((2, 1)), "C must have shape"),
    ("contact", np.ones((1, 3)), "contact must have shape"),
    ("K_int", np.ones((2, 2)), "K_int must have shape"),
    ("C_int", np.ones((1, 2)), "C_int must have shape"),
    ("M", np.array([[1.0, 0.5], [0.0, 1.0]]), "symmetric positive definite"),
    ("M", np.diag([1.0, -1.0]), "symmetric positive definite"),
    ("M", np.diag([1.0, 0.0]), "symmetric positive definite"),
    ("axle_positions", [1.0], "must start at 0"),
    ("axle_positions", [0.0, 1.0], "one entry per contact"),
    ("K", np.array([[np.nan, 0], [0, 1]]), "NaN or inf"),
    ("C", np.array([[np.inf, 0], [0, 1]]), "NaN or inf"),
    ("M", np.diag([np.nan, 1.0]), "NaN or inf"),
    ("contact", [[0.0, np.nan]], "NaN or inf"),
    ("K_int", [[np.inf]], "NaN or inf"),
    ("C_int", [[np.nan]], "NaN or inf"),
    ("axle_positions", [np.nan], "NaN or inf"),
])
def test_bad_matrices(key, value, match):
    kw = _good()
    kw[key] = value
    with pytest.raises(ValueError, match=match):
        Vehicle(**kw)


def test_axle_positions_not_increasing():
    ref = two_identical_axles()
    mats = ref.matrices
    with pytest.raises(ValueError, match="increasing"):
        Vehicle(**{k: mats[k] for k in ("M", "contact", "K_int", "C_int")}, K=mats["K_free"],
                C=mats["C_free"], axle_positions=[0.0, -2.0])
    with pytest.raises(ValueError, match="start at 0"):
        Vehicle(**{k: mats[k] for k in ("M", "contact", "K_int", "C_int")}, K=mats["K_free"],
                C=mats["C_free"], axle_positions=[1.0, 2.0])


def test_unstable_or_unsupported_vehicle():
    kw = _good()
    kw["K_int"] = [[0.0]]
    kw["C_int"] = [[0.0]]  # no ground contact: rigid-body mode λ = 0
    with pytest.raises(ValueError, match="Re λ > 0 or λ = 0"):
        Vehicle(**kw)
    kw = _good()
    kw["C"] = -kw["C"] * 2  # negative damping: growing vibration
    kw["C_int"] = [[0.0]]
    with pytest.raises(ValueError, match="not stable"):
        Vehicle(**kw)
    kw = _good()
    kw["C"] = 0 * kw["C"]
    kw["C_int"] = [[0.0]]  # undamped: Re λ = 0, marginally stable, accepted (issue 11, 10)
    veh = Vehicle(**kw)
    assert np.all(veh.eigenvalues.real == 0) and np.all(veh.eigenvalues.imag > 0)


def test_D_rejects_bad_speed():
    veh = models.half_car()
    with pytest.raises(ValueError, match="speed must be > 0"):
        veh.D(0.0)
    with pytest.raises(ValueError, match="NaN or inf"):
        veh.GD(np.nan)


def test_from_modal_bad_input():
    ok = dict(eigenvalues=[-1.0 + 10.0j], contact_shapes=[[1.0]], modal_scale=[0.05],
              K_int=[[1e5]], C_int=[[10.0]], axle_positions=[0.0])
    for key, value, match in [
        ("eigenvalues", [1.0 + 10.0j], "Re λ < 0"),
        ("eigenvalues", [-1.0 - 10.0j], "Im λ > 0"),
        ("eigenvalues", [np.nan], "NaN or inf"),
        ("modal_scale", [0.1, 0.2], "modal_scale must have shape"),
        ("contact_shapes", [[1.0, 2.0]], "contact_shapes must have shape"),
        ("K_int", [[1.0, 0.0], [0.0, 1.0]], "K_int must have shape"),
        ("axle_positions", [0.5], "start at 0"),
    ]:
        kw = dict(ok)
        kw[key] = value
        with pytest.raises(ValueError, match=match):
            Vehicle.from_modal(**kw)
