"""Direct time integration of Eq. (1): the independent cross-check of the DAF method.

The vehicle starts at rest (z = ż = 0) with its first contact at the pothole's start at
t = 0; contact i enters at l_i/v and leaves at (l_i + b)/v. The road under contact i is
r_i(t) = −depth·r̃((v t − l_i)/b) with ṙ_i = −depth·(v/b)·r̃′(·), from the shape module's own
``shape`` and ``slope`` (and −depth·END_LEVEL after the exit if the module has a non-zero
END_LEVEL). The input is only piecewise smooth (r̃′ may jump at the edges and at the shape's
BREAKPOINTS), so the integration restarts at every entry, breakpoint and exit time; inside
each segment every contact is either wholly on one piece of the pothole or wholly off it.
F_c(t) is Eq. (2): K_int(S z − r) + C_int(S ż − ṙ), positive when the tire unloads.

Two time origins are reported side by side: ``event_t`` from the first contact's entry
(t = 0, the whole event) and ``t`` from T_p (after the last exit, the paper's harmonics).

Units: depth, width, axle positions m; speed m/s; times s; forces N.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from dafgen.checks import finite_array, positive
from dafgen.vehicle.response import resolve_shape

__all__ = ["simulate", "Simulation"]

_EDGE = 1e-15  # keep ξ strictly inside [0, 1] on a segment that is on the pothole


class Simulation(NamedTuple):
    """Result of :func:`simulate`.

    Attributes
    ----------
    t : (N,) ndarray
        Times [s] measured from T_p (when the last contact leaves the pothole).
    force : (N, m) ndarray
        Dynamic contact forces F_c [N] of Eq. (2) at ``t``; positive unloading.
    passage_time : float
        T_p = (b + l_m)/v [s].
    event_t : (K,) ndarray
        Times [s] measured from the first contact's entry (t = 0).
    event_force : (K, m) ndarray
        F_c [N] of Eq. (2) at ``event_t`` over the whole event; at an event time where F
        jumps, the right-hand limit.
    """

    t: np.ndarray
    """Times [s] measured from T_p (when the last contact leaves the pothole), shape (N,)."""
    force: np.ndarray
    """Dynamic contact forces F_c [N] of Eq. (2) at ``t``, shape (N, m); positive unloading."""
    passage_time: float
    """T_p = (b + l_m)/v [s]."""
    event_t: np.ndarray = np.zeros(0)
    """Times [s] measured from the first contact's entry (t = 0), shape (K,)."""
    event_force: np.ndarray = np.zeros((0, 0))
    """F_c [N] of Eq. (2) at ``event_t`` over the whole event, shape (K, m). At an event
    time where F jumps, the right-hand limit."""


def simulate(vehicle, shape, depth, width, speed, t_after=1.0, n_points=2001, t_eval=None,
             rtol=1e-12, atol=None, method="DOP853", t_event=None):
    """Integrate Eq. (1) over one pothole and the free vibration after it.

    Parameters
    ----------
    vehicle : Vehicle
        Must have been built from matrices (not :meth:`Vehicle.from_modal`).
    shape : str or module
        Library shape name or a DAF module with ``shape(xi)`` and ``slope(xi)``.
    depth, width, speed : float
        Depth [m] (> 0 a depression: r = −depth·r̃), width b > 0 [m], speed v > 0 [m/s].
    t_after : float
        Duration [s] simulated after T_p.
    n_points : int
        Number of output times, evenly spaced on [0, t_after] (ignored if ``t_eval``).
    t_eval : array_like, optional
        Output times [s] ≥ 0, measured from T_p, increasing.
    rtol, atol : float
        solve_ivp tolerances; ``atol`` defaults to 1e-14 × the state scale (|depth| for
        displacements, |depth|·max(v/b, max|λ|) for velocities).
    method : str
        solve_ivp method (default DOP853, 8th order).
    t_event : array_like, optional
        Times [s] ≥ 0 measured from the first contact's entry, increasing, for the
        whole-event history ``event_t``/``event_force`` (default: ``n_points`` evenly spaced
        on [0, T_p + t_after]).

    Returns
    -------
    Simulation(t, force, passage_time, event_t, event_force): t [s] from T_p, force
    (len(t), m) [N]; event_t [s] from the first entry, event_force (len(event_t), m) [N].
    """
    mats = vehicle.matrices
    if mats is None:
        raise ValueError("simulate needs the vehicle's matrices; a Vehicle.from_modal vehicle "
                         "has only modal data")
    mod = resolve_shape(shape, need=("shape", "slope"))
    depth = float(finite_array("depth", depth))
    b = float(positive("width", width))
    v = float(positive("speed", speed))
    t_after = float(finite_array("t_after", t_after))
    if t_after < 0:
        raise ValueError("t_after must be ≥ 0 s")
    M, S, Ki, Ci = mats["M"], mats["contact"], mats["K_int"], mats["C_int"]
    K, C = vehicle.K, vehicle.C
    n, m = M.shape[0], S.shape[0]
    l_pos = vehicle.axle_positions
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    Bk = np.vstack([np.zeros((n, m)), Minv @ S.T @ Ki])
    Bc = np.vstack([np.zeros((n, m)), Minv @ S.T @ Ci])
    T_p = (b + l_pos[-1]) / v

    bps = np.asarray(getattr(mod, "BREAKPOINTS", (0.0, 1.0)), dtype=float)
    with np.errstate(all="ignore"):
        edge_slopes = np.asarray(mod.slope(bps), dtype=float)
    if not np.all(np.isfinite(edge_slopes)) and np.any(Ci != 0):
        raise ValueError("the shape has an unbounded slope at a breakpoint and the vehicle has "
                         "tire damping (C_int ≠ 0): the input C_int·ṙ of Eq. (1) is unbounded "
                         "there and cannot be integrated; use a vehicle without tire damping")
    end_level = float(getattr(mod, "END_LEVEL", 0.0))

    def road(t, on, past, lo, hi):
        """r_i(t), ṙ_i(t): contacts ``on`` piece [lo, hi] of the pothole, ``past`` it."""
        xi = (v * t - l_pos) / b
        # the shape at ξ itself (kept on the piece); the slope strictly inside the piece, so
        # that a slope jump at a breakpoint is seen from this segment's side
        xs = np.clip(xi, lo, hi)
        xd = np.clip(xi, lo + _EDGE, hi - _EDGE)
        r = np.where(on, -depth * np.asarray(mod.shape(xs), dtype=float),
                     np.where(past, -depth * end_level, 0.0))
        rdot = np.where(on, -depth * (v / b) * np.asarray(mod.slope(xd), dtype=float), 0.0)
        return r, rdot

    def state(mid):
        """Per contact at time ``mid``: on (the pothole), past (it), piece bounds lo, hi."""
        xi = (v * mid - l_pos) / b
        on = (xi >= 0) & (xi <= 1)
        piece = np.clip(np.searchsorted(bps, xi, side="right") - 1, 0, bps.size - 2)
        return on, xi > 1, bps[piece], bps[piece + 1]

    lam_max = np.max(np.abs(vehicle.eigenvalues))
    if atol is None:
        dscale = max(abs(depth), np.finfo(float).tiny)
        atol = 1e-14 * dscale * np.r_[np.ones(n), np.full(n, max(v / b, lam_max))]

    edges = np.unique(np.r_[0.0, ((l_pos[:, None] + b * bps[None, :]) / v).ravel(), T_p])
    edges = edges[edges <= T_p]
    if t_event is None:
        t_event = np.linspace(0.0, T_p + t_after, n_points)
    t_event = finite_array("t_event", t_event)
    if t_event.ndim != 1 or np.any(t_event < 0) or np.any(np.diff(t_event) < 0):
        raise ValueError("t_event must be increasing times ≥ 0 s measured from the first "
                         "contact's entry")
    ev_force = np.zeros((t_event.size, m))

    def record(ts, X, on, past, lo, hi):
        """Eq. (2) at times ts from states X (2n, len(ts)) on one segment → (len(ts), m)."""
        ts = np.asarray(ts, dtype=float)
        xi = (v * ts[:, None] - l_pos[None, :]) / b  # (T, m)
        xs = np.clip(xi, lo, hi)
        xd = np.clip(xi, lo + _EDGE, hi - _EDGE)
        r = np.where(on, -depth * np.asarray(mod.shape(xs), dtype=float),
                     np.where(past, -depth * end_level, 0.0))
        rdot = np.where(on, -depth * (v / b) * np.asarray(mod.slope(xd), dtype=float), 0.0)
        z, zd = X[:n].T, X[n:].T  # (T, n)
        return (z @ S.T - r) @ Ki.T + (zd @ S.T - rdot) @ Ci.T

    y = np.zeros(2 * n)
    for ta, tb in zip(edges[:-1], edges[1:], strict=True):
        if tb - ta <= 0:
            continue
        on, past, lo, hi = state(0.5 * (ta + tb))

        def rhs(t, x, on=on, past=past, lo=lo, hi=hi):
            r, rdot = road(t, on, past, lo, hi)
            return A @ x + Bk @ r + Bc @ rdot

        sel = np.flatnonzero((t_event >= ta) & (t_event < tb))
        sol = solve_ivp(rhs, (ta, tb), y, method=method, rtol=rtol, atol=atol,
                        dense_output=sel.size > 0)
        if not sol.success:
            raise RuntimeError(f"integration failed on [{ta}, {tb}] s: {sol.message}")
        y = sol.y[:, -1]
        if sel.size:
            X = sol.sol(t_event[sel])
            X[:, t_event[sel] == ta] = sol.y[:, :1]
            ev_force[sel] = record(t_event[sel], X, on, past, lo, hi)
    late = np.flatnonzero(t_event >= T_p)
    if late.size:
        past = np.ones(m, bool)
        on = np.zeros(m, bool)
        tl = t_event[late] - T_p
        if tl[-1] > 0:
            tu, inv = np.unique(tl, return_inverse=True)  # t − T_p may round to equal values
            sol = solve_ivp(lambda t, x: A @ x + Bk @ np.full(m, -depth * end_level),
                            (0.0, tl[-1]), y, method=method, rtol=rtol, atol=atol, t_eval=tu)
            if not sol.success:
                raise RuntimeError(f"integration failed after the pothole: {sol.message}")
            X = sol.y[:, inv]
        else:
            X = np.repeat(y[:, None], tl.size, axis=1)
        ev_force[late] = record(tl, X, on, past, 0.0, 1.0)

    if t_eval is None:
        t_eval = np.linspace(0.0, t_after, n_points)
    t_eval = finite_array("t_eval", t_eval)
    if np.any(t_eval < 0) or np.any(np.diff(t_eval) < 0):
        raise ValueError("t_eval must be increasing times ≥ 0 s measured from T_p")
    t_end = max(float(t_eval[-1]) if t_eval.size else 0.0, 0.0)
    if t_end > 0:
        r_end = np.full(m, -depth * end_level)
        sol = solve_ivp(lambda t, x: A @ x + Bk @ r_end, (0.0, t_end), y, method=method,
                        rtol=rtol, atol=atol, t_eval=t_eval)
        if not sol.success:
            raise RuntimeError(f"integration failed after the pothole: {sol.message}")
        X = sol.y
    else:
        X = np.repeat(y[:, None], t_eval.size, axis=1)
    # Eq. (2) with r = −depth·END_LEVEL, ṙ = 0 after the pothole
    z, zd = X[:n], X[n:]
    force = (Ki @ (S @ z + depth * end_level) + Ci @ (S @ zd)).T
    return Simulation(t_eval, force, T_p, t_event, ev_force)
