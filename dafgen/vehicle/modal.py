"""Ordering and grouping of vehicle modes (paper Section 6: repeated eigenvalues)."""

import numpy as np

__all__ = ["mode_order", "group_equal", "eigenspace", "from_modal_data", "track_to_undamped"]


def mode_order(lam):
    """Indices sorting eigenvalues by (|Im λ|, |λ|).

    Parameters
    ----------
    lam : (p,) ndarray
        Complex eigenvalues [rad/s].

    Returns
    -------
    (p,) ndarray of int
        The sorting indices.
    """
    return np.lexsort((np.abs(lam), np.abs(lam.imag)))


def group_equal(lam, rtol):
    """Group indices of ``lam`` (already ordered) whose values agree within ``rtol``·|λ|.

    Union–find over all pairs, so the grouping does not depend on the order.

    Parameters
    ----------
    lam : (p,) ndarray
        Complex eigenvalues [rad/s] in mode order.
    rtol : float
        Relative tolerance of "equal".

    Returns
    -------
    list of list of int
        The groups, each ascending, ordered by their first index.
    """
    n = lam.size
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            if abs(lam[i] - lam[j]) <= rtol * max(abs(lam[i]), abs(lam[j])):
                parent[find(j)] = find(i)
    groups = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    return sorted(groups.values(), key=lambda g: g[0])


def from_modal_data(cls, eigenvalues, contact_shapes, modal_scale, K_int, C_int,
                    axle_positions, static_load=None, repeat_rtol=1e-8):
    """The body of :meth:`dafgen.Vehicle.from_modal` (see there for the parameters).

    Parameters
    ----------
    cls : type
        :class:`dafgen.Vehicle` (or a subclass).
    eigenvalues, contact_shapes, modal_scale, K_int, C_int, axle_positions, static_load, \
repeat_rtol
        As in :meth:`dafgen.Vehicle.from_modal`.

    Returns
    -------
    Vehicle
        The vehicle, without matrices.
    """
    from dafgen.checks import check_axle_positions, check_shape, finite_array
    from dafgen.vehicle.inputs import _static_load

    lam = finite_array("eigenvalues", np.atleast_1d(eigenvalues), ndim=1, dtype=complex)
    p = lam.size
    Q = finite_array("modal_scale", np.atleast_1d(modal_scale), ndim=1, dtype=complex)
    phic = finite_array("contact_shapes", contact_shapes, dtype=complex)
    if phic.ndim == 1:
        phic = phic[None, :]
    m = phic.shape[0]
    check_shape("contact_shapes", phic, (m, p), "m contacts × p modes")
    check_shape("modal_scale", Q, (p,), "one per mode")
    K_int = finite_array("K_int", np.atleast_2d(K_int), ndim=2)
    C_int = finite_array("C_int", np.atleast_2d(C_int), ndim=2)
    check_shape("K_int", K_int, (m, m), "m × m")
    check_shape("C_int", C_int, (m, m), "m × m")
    l_pos = check_axle_positions(axle_positions, m)
    if np.any(lam.real >= 0):
        raise ValueError("every eigenvalue must have Re λ < 0 (a decaying mode); got "
                         f"{lam[lam.real >= 0].tolist()}")
    if np.any(lam.imag < 0):
        raise ValueError("give each complex pair by its member with Im λ > 0")
    order = mode_order(lam)
    lam, phic, Q = lam[order], phic[:, order], Q[order]
    groups = group_equal(lam, repeat_rtol)
    perm = np.concatenate(groups)
    lam, phic, Q = lam[perm], phic[:, perm], Q[perm]
    lam_vec = lam.copy()
    start = 0
    for g in groups:
        lam_vec[start:start + len(g)] = lam[start:start + len(g)].mean()
        start += len(g)
    s = np.where(lam_vec.imag == 0, 1.0, 2.0)
    G = np.einsum("kab,bk->ak", K_int[None] + lam_vec[:, None, None] * C_int[None], phic)
    Dvec = (s * Q)[:, None] * np.einsum(
        "bk,kbi->ki", phic, K_int[None] / lam_vec[:, None, None] + C_int[None])
    D2 = (s * Q)[:, None] * np.einsum("bk,bi->ki", phic, C_int)
    obj = cls.__new__(cls)
    obj._matrices = None
    obj._K_int, obj._C_int = K_int, C_int
    obj._K = obj._C = obj._A = None
    obj._phi_state = obj._psi_state = None
    obj._l = l_pos
    obj._repeat_rtol = float(repeat_rtol)
    obj._max_condition = np.inf
    obj._set_modal(lam_vec, G, Dvec, [len(g) for g in groups], D2=D2)
    if isinstance(static_load, str):
        raise ValueError("static_load: a vehicle from modal data has no matrices to apply "
                         "gravity to; give the static wheel loads [N] per contact")
    obj._static = _static_load(static_load, None, 9.80665, m, None, None, None,
                               None, None, None)
    return obj


def track_to_undamped(lam, matrices, K, C, A):
    """Undamped frequency [Hz] per mode: that of the undamped model (C = 0) each mode
    continues to as the damping is scaled from C to 0 (eigenvalues of A(s), damping s·C,
    tracked from s = 1 to 0 by assignment).

    Parameters
    ----------
    lam : (p,) ndarray
        The modes' eigenvalues [rad/s].
    matrices : dict or None
        The vehicle's input matrices (None for a vehicle from modal data: |λ|/2π).
    K, C : (n, n) ndarray
        Supported stiffness [N/m] and damping [N·s/m].
    A : (2n, 2n) ndarray
        The state matrix of Eq. (4).

    Returns
    -------
    (p,) ndarray
        Frequencies [Hz].
    """
    if matrices is None:
        return np.abs(lam) / (2.0 * np.pi)
    from scipy.optimize import linear_sum_assignment

    n = matrices["M"].shape[0]
    Minv = np.linalg.inv(matrices["M"])
    top = np.hstack([np.zeros((n, n)), np.eye(n)])
    MK, MC = -Minv @ K, -Minv @ C
    cur = np.linalg.eigvals(A)
    # start: assign each mode to a full-spectrum eigenvalue
    _, start = linear_sum_assignment(np.abs(lam[:, None] - cur[None, :]))
    track = cur.copy()
    for s in np.linspace(1.0, 0.0, 401)[1:]:
        new = np.linalg.eigvals(np.vstack([top, np.hstack([MK, s * MC])]))
        _, col = linear_sum_assignment(np.abs(track[:, None] - new[None, :]))
        track = new[col]
    return np.abs(track[start]) / (2.0 * np.pi)


def eigenspace(A, lam, k):
    """Right basis V (2n×k) and biorthonormal left rows W^H (k×2n) of eigenvalue ``lam``.

    Null spaces of A − λI and its adjoint by SVD; raises ValueError if λ is defective
    (geometric multiplicity < k).

    Parameters
    ----------
    A : (2n, 2n) ndarray
        The state matrix.
    lam : complex
        The (repeated) eigenvalue [rad/s].
    k : int
        Its algebraic multiplicity.

    Returns
    -------
    V : (2n, k) ndarray
        Right eigenvectors.
    WH : (k, 2n) ndarray
        Left rows with WH V = I.
    """
    N = A - lam * np.eye(A.shape[0])
    _, sv, vh = np.linalg.svd(N)
    tol = 1e-7 * max(1.0, np.linalg.norm(A, 2))
    if sv[-k] > tol:
        raise ValueError(
            f"the vehicle is defective at λ = {lam:.6g} rad/s: it has {k} equal eigenvalues "
            f"but fewer independent eigenvectors (critically damped or Jordan block), so "
            "the modal expansion of Section 3 does not apply."
        )
    V = vh[-k:, :].conj().T
    _, _, vh_l = np.linalg.svd(N.conj().T)
    W = vh_l[-k:, :].conj().T
    WH = np.linalg.solve(W.conj().T @ V, W.conj().T)
    return V, WH
