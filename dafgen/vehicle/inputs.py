"""Input rules of :class:`dafgen.vehicle.vehicle.Vehicle` beyond the shared ones of
:mod:`dafgen.checks`: symmetric matrices and the static wheel loads [N] (given per contact,
or from gravity on the vertical DOFs; positive pressing on the road).
"""

from __future__ import annotations

import numpy as np

__all__ = ["_check_symmetric", "_static_load"]


def _check_symmetric(name, X):
    """Refuse a non-symmetric matrix (rule: |X − Xᵀ| ≤ 1e-12·max|X| entrywise)."""
    scale = float(np.max(np.abs(X))) if X.size else 0.0
    asym = float(np.max(np.abs(X - X.T))) if X.size else 0.0
    if asym > 1e-12 * scale:
        i, j = np.unravel_index(np.argmax(np.abs(X - X.T)), X.shape)
        why = {"M": "kinetic energy ½żᵀMż", "K": "a potential energy ½zᵀKz",
               "C": "a dissipation function ½żᵀCż", "K_int": "tire springs",
               "C_int": "tire dampers"}[name]
        raise ValueError(
            f"{name} must be symmetric{' positive definite' if name == 'M' else ''} ({why}, "
            f"Eq. 1); {name}[{i}, {j}] = {X[i, j]:.6g} but "
            f"{name}[{j}, {i}] = {X[j, i]:.6g} (rule: |{name} − {name}ᵀ| ≤ 1e-12·max|{name}|)")


def _static_load(static_load, vertical_dofs, g, m, M, K_free, C_free, K, S, K_int):
    """Validated static wheel loads (m,) [N] (positive pressing on the road), or None."""
    if static_load is None:
        if vertical_dofs is not None:
            raise ValueError('vertical_dofs is used only with static_load="gravity"')
        return None
    if isinstance(static_load, str):
        if static_load != "gravity":
            raise ValueError(f'static_load must be None, {m} loads [N] or "gravity"; got '
                             f"{static_load!r}")
        if vertical_dofs is None:
            raise ValueError('static_load="gravity" needs vertical_dofs: the indices of the '
                             "DOFs that are vertical translations (e.g. [0, 1] for a "
                             "quarter-car's body and axle)")
        n = M.shape[0]
        idx = np.asarray(vertical_dofs)
        if (idx.ndim != 1 or idx.size == 0 or not np.issubdtype(idx.dtype, np.integer)
                or np.any(idx < 0) or np.any(idx >= n) or np.unique(idx).size != idx.size):
            raise ValueError(f"vertical_dofs must be distinct DOF indices in 0..{n - 1}; got "
                             f"{list(np.atleast_1d(vertical_dofs))}")
        gval = float(g)
        if not (np.isfinite(gval) and gval > 0):
            raise ValueError(f"g must be a finite acceleration > 0 m/s²; got {g!r}")
        u = np.zeros(n)
        u[idx] = 1.0
        for name, mat in (("K", K_free), ("C", C_free)):
            sc = max(np.max(np.abs(mat)), np.finfo(float).tiny)
            if np.max(np.abs(mat @ u)) > 1e-9 * sc:
                raise ValueError(
                    f"vertical_dofs {idx.tolist()} do not describe a rigid vertical lift of the "
                    f"free-free vehicle: {name}·u ≠ 0 (u = 1 on those DOFs); list every "
                    "vertical translation DOF, and no rotation")
        z_s = np.linalg.solve(K, -gval * (M @ u))
        load = -(K_int @ (S @ z_s))
    else:
        load = np.atleast_1d(np.array(static_load, dtype=float))
        if load.shape != (m,):
            raise ValueError(f"static_load must have one entry per contact (m = {m}) [N]; got "
                             f"shape {load.shape}")
    if not np.all(np.isfinite(load)) or np.any(load <= 0):
        raise ValueError(f"static_load must be finite and > 0 N per contact (positive presses "
                         f"on the road); got {load.tolist()}")
    return load
