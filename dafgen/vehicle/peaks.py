"""Peaks of sums of decaying harmonics, Re Σ_j c_j e^{λ_j t} (t ≥ 0), in closed form or by
the exact search of :mod:`dafgen.vehicle.harmonics`.

* :func:`harmonic_peak`: max over t ≥ 0 of one harmonic |Re{c e^{λt}}|, closed form (the
  derivation is in the docstring of :mod:`dafgen.vehicle.response`);
* :func:`total_peak`: max over t ≥ 0 of |Re Σ_j c_j e^{λ_j t}| of the summed force;
* :func:`_signed_extremes_any`: the signed extremes, extended to undamped modes (Re λ = 0)
  over the infinite horizon (the sum bound).

Units: c [N], λ [rad/s] (Re λ ≤ 0), t [s] from the start of the stretch.
"""

from __future__ import annotations

import numpy as np

from dafgen.vehicle.harmonics import signed_extremes

__all__ = ["harmonic_peak", "total_peak"]


_BLOCK = 131072  # harmonics per block in harmonic_peak (temporaries stay in L2 cache)


def harmonic_peak(c, lam):
    """max_{t ≥ 0} |Re{c e^{λt}}| in closed form, and the time where it occurs.

    When ``lam`` is one value per mode along the last axis of ``c`` (the vehicle case) the
    per-mode constants are computed once and ``c`` is processed in cache-sized blocks.

    Parameters
    ----------
    c : array_like
        Complex amplitudes [N].
    lam : array_like
        λ [rad/s], Re λ < 0 (broadcast against ``c``).

    Returns
    -------
    peak : ndarray
        The peak [N], shape broadcast(c, lam).
    t_peak : ndarray
        Its time [s] from t = 0 of the harmonic.
    """
    c = np.asarray(c, dtype=complex)
    lam = np.asarray(lam, dtype=complex)
    if lam.ndim <= 1 and c.ndim >= 1 and lam.size in (1, c.shape[-1]):
        return _harmonic_peak_modes(c, np.broadcast_to(lam, c.shape[-1:]))
    # general broadcasting: the same formulas, element by element (vectorized)
    shape = np.broadcast_shapes(c.shape, lam.shape)
    cb = np.broadcast_to(c, shape).reshape(-1)
    lb = np.broadcast_to(lam, shape).reshape(-1)
    flip = lb.imag < 0
    cb = np.where(flip, cb.conj(), cb)
    lb = np.where(flip, lb.conj(), lb)
    omega = lb.imag
    osc = omega > 0
    inv_omega = np.where(osc, 1.0 / np.where(osc, omega, 1.0), 0.0)
    ratio = np.where(osc, omega / np.abs(lb), 0.0)
    w = cb * lb
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.fmax(0.5 * np.pi - np.arctan(w.imag / w.real), 0.0)
    later = np.exp(lb.real * inv_omega * x) * np.abs(cb) * ratio
    at0 = np.abs(cb.real)
    use = later > at0
    pk = np.maximum(later, at0)
    tk = np.where(use, x * inv_omega, 0.0)
    return pk.reshape(shape)[()], tk.reshape(shape)[()]


def _harmonic_peak_modes(c, lam):
    """harmonic_peak for c (..., p) with one λ per mode (p,)."""
    flip = lam.imag < 0
    # Re{c e^{λt}} = Re{c̄ e^{λ̄t}}: work with Im λ ≥ 0
    lam = np.where(flip, lam.conj(), lam)
    omega = lam.imag
    osc = omega > 0
    inv_omega = np.where(osc, 1.0 / np.where(osc, omega, 1.0), 0.0)
    ratio = np.where(osc, omega / np.abs(lam), 0.0)  # sin θ, 0 for a real mode
    kappa = lam.real * inv_omega  # α/ω: e^{α t*} = e^{κ ω t*}
    shape = c.shape
    p = shape[-1]
    flat = c.reshape(-1, p)
    n = flat.shape[0]
    peak = np.empty((n, p))
    when = np.empty((n, p))
    rows = max(1, _BLOCK // p)
    for s in range(0, n, rows):
        # one mode at a time on contiguous columns: scalar constants, no inner-axis broadcast
        cbT = flat[s:s + rows].T.copy()  # (p, rows)
        pkT = np.empty(cbT.shape)
        whT = np.empty(cbT.shape)
        for k in range(p):
            ck = cbT[k].conj() if flip[k] else cbT[k]
            # extrema where d/dt Re{c e^{λt}} = Re{cλ e^{λt}} = 0: ωt + arg(cλ) = π/2 + kπ,
            # so ω t* = (π/2 − arg(cλ)) mod π = π/2 − arctan(Im(cλ)/Re(cλ)) ∈ [0, π)
            # (arctan gives arg mod π directly; Re(cλ) = 0 gives 0 or π, both right).
            w = ck * lam[k]
            with np.errstate(divide="ignore", invalid="ignore"):
                x = np.divide(w.imag, w.real)
            np.arctan(x, out=x)
            np.subtract(0.5 * np.pi, x, out=x)
            np.fmax(x, 0.0, out=x)  # c = 0 gives NaN: make it 0 (then F ≡ 0)
            later = np.multiply(x, kappa[k])
            np.exp(later, out=later)
            later *= np.abs(ck)
            later *= ratio[k]
            at0 = np.abs(ck.real)
            np.maximum(later, at0, out=pkT[k])
            np.multiply(x, inv_omega[k], out=whT[k])
            whT[k] *= later > at0
        peak[s:s + rows] = pkT.T
        when[s:s + rows] = whT.T
    return peak.reshape(shape)[()], when.reshape(shape)[()]


def _harmonic_peak_factored(c, lam, G, want_time=True):
    """harmonic_peak for c (..., m, p) of the form c[..., o, k] = G[o, k]·M[..., k] (a
    vehicle whose modes are all simple: every contact's harmonic of mode k has the same
    phase up to the constant arg G[o, k]), lam (p,) with Im λ ≥ 0.

    The same closed form as :func:`_harmonic_peak_modes`, ω t* = (π/2 − arg(cλ)) mod π, with
    arg(c_o λ) = arg(c_r λ) + arg G[o, k] − arg G[r, k] (r the contact with the largest
    |G[·, k]|): one arctan per (point, mode) instead of one per (point, contact, mode). The
    phases differ from the direct formula by rounding (~1e-16 rad). Returns (peak, time) or,
    with ``want_time`` False, (peak, None)."""
    omega = lam.imag
    osc = omega > 0
    inv_omega = np.where(osc, 1.0 / np.where(osc, omega, 1.0), 0.0)
    ratio = np.where(osc, omega / np.abs(lam), 0.0)  # sin θ, 0 for a real mode
    kappa = lam.real * inv_omega
    shape = c.shape
    m, p = shape[-2:]
    flat = c.reshape(-1, m, p)
    n = flat.shape[0]
    ref = np.argmax(np.abs(G), axis=0)  # (p,)
    dphi = np.angle(G) - np.angle(G[ref, np.arange(p)])[None, :]
    A = np.mod(0.5 * np.pi - dphi, np.pi)  # (m, p) in [0, π)
    # c_o = g_o·c_r with g_o = G[o, k]/G[r, k]: only the reference contact's values are read
    # (a quarter of the block for the half-car's two contacts and four modes); |c_o| and
    # Re c_o follow from them (exact for o = r, to rounding otherwise)
    g_r = np.broadcast_to(G[ref, np.arange(p)][None, :], G.shape)
    g = np.divide(G, g_r, out=np.zeros_like(G), where=g_r != 0)  # a mode no contact sees: 0
    cols = np.arange(p)
    peak = np.empty((n, m, p))
    when = np.empty((n, m, p)) if want_time else None
    rows = max(1, _BLOCK // (m * p))
    for s in range(0, n, rows):
        blk = flat[s:s + rows, ref, cols].T.copy()  # (p, rows): c_r per mode
        r = blk.shape[-1]
        pkT = np.empty((m, p, r))
        whT = np.empty((m, p, r)) if want_time else None
        y = np.empty(r)
        b_l, b_0 = np.empty(r), np.empty(r)
        b_w = np.empty(r, dtype=bool)
        for k in range(p):
            cr = blk[k]
            w = cr * lam[k]
            mag_r = np.abs(cr)
            with np.errstate(divide="ignore", invalid="ignore"):
                th = np.divide(w.imag, w.real)
            np.arctan(th, out=th)  # arg(c_r λ) mod π, in (−π/2, π/2); NaN where c = 0
            # e^{κ x_o} = e^{κ A_o}·e^{−κ θ}·(e^{±κπ} where x_o wraps): one exponential per
            # (point, mode); NaN where c = 0, where the peak is |Re c| = 0 (fmax below)
            ek = np.multiply(th, -kappa[k])
            np.exp(ek, out=ek)
            for o in range(m):
                np.subtract(A[o, k], th, out=y)  # in (−π/2, 3π/2): one wrap into [0, π)
                later = np.multiply(ek, ratio[k] * np.exp(kappa[k] * A[o, k]), out=b_l)
                if A[o, k] < 0.5 * np.pi:
                    wrap = np.less(y, 0.0, out=b_w)
                    np.add(y, np.pi, out=y, where=wrap)
                    np.multiply(later, np.exp(kappa[k] * np.pi), out=later, where=wrap)
                else:
                    wrap = np.greater_equal(y, np.pi, out=b_w)
                    np.subtract(y, np.pi, out=y, where=wrap)
                    np.multiply(later, np.exp(-kappa[k] * np.pi), out=later, where=wrap)
                if o == ref[k]:
                    later *= mag_r
                    at0 = np.abs(cr.real, out=b_0)
                else:
                    go = g[o, k]
                    later *= mag_r
                    later *= abs(go)
                    at0 = np.multiply(cr.real, go.real, out=b_0)
                    at0 -= go.imag * cr.imag
                    np.abs(at0, out=at0)
                np.fmax(later, at0, out=pkT[o, k])
                if want_time:
                    np.fmax(y, 0.0, out=y)  # (NaN where c = 0: time 0)
                    np.multiply(y, inv_omega[k], out=whT[o, k])
                    whT[o, k] *= later > at0
        peak[s:s + rows] = pkT.transpose(2, 0, 1)
        if want_time:
            when[s:s + rows] = whT.transpose(2, 0, 1)
    return peak.reshape(shape), (when.reshape(shape) if want_time else None)


_UNDAMPED_TAIL = 1e-13
"""With undamped and damped modes together, the damped part is followed until its envelope
is below this fraction of |offset| + Σ|c| (then only the undamped sum bound remains)."""



def _signed_extremes_any(c, lam, offset=None, floor_hi=None, floor_lo=None):
    """signed_extremes, extended to undamped (Re λ = 0) modes over the infinite horizon.
    ``floor_hi``, ``floor_lo``: as in :func:`dafgen.vehicle.harmonics.signed_extremes`.

    With undamped modes only, the sum never decays and its sup over t ≥ 0 is the **sum
    bound**: fmax = offset + Σ_j |c_j|, fmin = offset − Σ_j |c_j|, time inf: approached as
    t → ∞ (not attained) when the undamped frequencies are rationally independent
    (Kronecker: the phases come arbitrarily close to alignment), an upper bound in every
    case. With a single mode it is exact and attained (harmonic_peak gives the time).

    With undamped AND damped modes, the whole sum is searched on 0 ≤ τ ≤ τ* by
    signed_extremes (finite horizon), τ* the time at which the damped envelope Σ_d |c_d|
    e^{α_d τ} has fallen below _UNDAMPED_TAIL·(|offset| + Σ|c|); beyond τ* the sup is at most
    offset + Σ_undamped |c| + that envelope, and that bound is approached as t → ∞ under
    the same condition as above. The larger of the two (time inf for the bound) is returned,
    so the result is the supremum to ≤ 1e-13 relative (an upper bound within that if the
    frequencies are rationally dependent).
    """
    lam = np.asarray(lam, dtype=complex)
    N, p = c.shape
    off = np.zeros(N) if offset is None else np.asarray(offset, dtype=float).reshape(N)
    if np.any(lam.real > 0):
        raise ValueError("every eigenvalue must have Re λ ≤ 0 (a growing mode has no peak)")
    if np.all(lam.real < 0):
        return signed_extremes(c, lam, off, floor_hi=floor_hi, floor_lo=floor_lo)
    if p == 1:
        pk, tk = harmonic_peak(c, lam)
        pk, tk = pk.reshape(N), tk.reshape(N)
        return off + pk, tk, off - pk, tk + np.pi / abs(lam[0].imag)
    und = lam.real == 0
    absc = np.abs(c)
    inf = np.full(N, np.inf)
    if np.all(und):
        bound = np.sum(absc, axis=1)
        return off + bound, inf, off - bound, inf
    ad = -lam.real[~und]  # > 0
    cd = absc[:, ~und]
    scale = np.abs(off) + np.sum(absc, axis=1)
    with np.errstate(divide="ignore"):
        tk = np.log(np.maximum(cd * ad.size / np.maximum(_UNDAMPED_TAIL * scale, 1e-300)[:, None],
                               1.0)) / ad
    tau_star = np.max(tk, axis=1)
    need = float(np.max(tau_star)) * 16 * float(np.max(np.abs(lam))) / (2 * np.pi)
    if need > 2e7:
        raise ValueError(
            f"an undamped mode next to a lightly damped one (slowest decay Re λ = "
            f"{-float(np.min(ad)):.3g} 1/s): the damped part must be followed for "
            f"{float(np.max(tau_star)):.3g} s ({need:.3g} samples) before only the undamped "
            "sum bound remains; refused rather than returning a bound as the peak")
    fmax, tmax, fmin, tmin = signed_extremes(c, lam, off, tau_max=tau_star,
                                             floor_hi=floor_hi, floor_lo=floor_lo)
    tail = np.sum(absc[:, und], axis=1) + np.sum(
        cd * np.exp(-ad * tau_star[:, None]), axis=1)
    hi, lo = off + tail, off - tail
    use_hi, use_lo = hi > fmax, lo < fmin
    return (np.where(use_hi, hi, fmax), np.where(use_hi, inf, tmax),
            np.where(use_lo, lo, fmin), np.where(use_lo, inf, tmin))


def total_peak(c, lam, chunk=None):
    """max_{t ≥ 0} |Re Σ_j c_j e^{λ_j t}| per row of ``c``, and its time.

    The larger of the signed extremes of :func:`dafgen.vehicle.harmonics.signed_extremes`.
    A vehicle with undamped modes only (Re λ = 0) gets the sum bound Σ|c_j| with time inf,
    one with undamped and damped modes the larger of the searched early extreme and the
    undamped sum bound (see _signed_extremes_any); one undamped mode alone: its amplitude,
    attained.

    Parameters
    ----------
    c : (N, p) array_like
        Complex amplitudes [N].
    lam : (p,) array_like
        λ_j [rad/s], Re λ ≤ 0.
    chunk : None
        Unused (kept for compatibility).

    Returns
    -------
    value : (N,) ndarray
        The peak [N].
    time : (N,) ndarray
        Its time [s] (inf for the undamped sum bound).
    """
    del chunk
    fmax, tmax, fmin, tmin = _signed_extremes_any(np.asarray(c, dtype=complex), lam)
    use_max = fmax >= -fmin
    return np.where(use_max, fmax, -fmin), np.where(use_max, tmax, tmin)
