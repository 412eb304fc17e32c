"""Extremes of sums of decaying harmonics, F(τ) = offset + Re Σ_k c_k e^{λ_k τ}, τ ≥ 0.

Used after the last exit (τ from T_p, the harmonic form of Section 5) and on any stretch of
free vibration. Units: F in N, τ in s, λ in rad/s (Re λ < 0; Re λ = 0, undamped, on finite
stretches 0 ≤ τ ≤ tau_max only).

The search, per row of c (one case):

1. **Sampling in blocks**, at h = 2π/(16·max|λ| of the modes still sampled). After every
   block the rigorous envelope bound |F(τ) − offset| ≤ Σ|c_k| e^{α_k τ} (α = Re λ) is checked
   against the best values found: a row whose bound cannot beat its best maximum and
   minimum any more is finished. **Multi-rate:** once the fastest modes' envelope has fallen
   below 1e-3 of the smaller of a row's best max and min (of F − offset) on every
   active row, they are left out of the samples and
   h grows to suit the slower ones; their envelope (a bound on what was left out) is added
   to the candidate margin below, so nothing is missed.
2. In the same pass (cache-sized blocks, nothing stored but candidates), every sampled
   local extremum within the margin (1/8·Σ|c||λ|²·h² of the sampled modes, plus twice the
   left-out envelope) of the row's best so far is kept; at the end those within the margin
   of the final best are refined by Newton's method on dF/dτ = 0 (the full sum), clipped to
   ±h about the sample. On a finite stretch the end τ = tau_max is such a candidate too,
   kept only if the larger of F(tau_max) and the last sample before it, plus that block's
   margin, can reach the best (a maximum between them is within that margin of one of them).

The supremum also counts the limit τ → ∞ (``offset``; then the time is inf).
"""

from __future__ import annotations

import numpy as np

__all__ = ["signed_extremes", "rows_matmul"]


def rows_matmul(A, B):
    """A @ B for a tall A (n, k) and a small B (k, m) or (k,), row by row in a fixed order.

    np.einsum's own loops, not BLAS: every row's result depends on that row only (a BLAS
    kernel's rounding depends on where the row falls in its tiles, so the last bits of a
    case would depend on the batch it is computed in), no threads are started (one large
    OpenBLAS call of this shape cost 72 ms against 3.5 ms for (160000, 8) @ (8, 2) with two
    loaded cores), and it is as fast as blocked BLAS calls for these skinny shapes.

    Parameters
    ----------
    A : (n, k) array_like
        The tall factor.
    B : (k, m) or (k,) array_like
        The small factor.

    Returns
    -------
    (n, m) or (n,) ndarray
        The product.
    """
    A = np.asarray(A)
    B = np.asarray(B)
    return np.einsum("nk,k...->n...", A, B)


_PER_PERIOD = 16
_BLOCK = 64
_NEWTON_STEPS = 8
_DROP = 1e-3


def signed_extremes(c, lam, offset=None, tau_max=None, chunk=2048, floor_hi=None,
                    floor_lo=None):
    """sup and inf over 0 ≤ τ ≤ tau_max of F(τ) = offset + Re Σ_j c_j e^{λ_j τ}, per row of c.

    The end τ = tau_max counts (its value is the left limit there). With ``floor_hi`` /
    ``floor_lo`` the search only has to be exact where the sup exceeds floor_hi (the inf is
    below floor_lo): it stops as soon as the envelope bound proves that nothing beyond the
    floors is left. Every returned value is a value of F at the returned time (never beyond
    the true sup/inf), and it IS the sup (inf) wherever that exceeds floor_hi (is below
    floor_lo); elsewhere it may fall short of it, so the caller must take the better of it
    and its floor.

    Parameters
    ----------
    c : (N, p) array_like
        Complex amplitudes [N] per row and harmonic.
    lam : (p,) array_like
        λ_j [rad/s], Re λ ≤ 0 (undamped ones need a finite ``tau_max``).
    offset : (N,) array_like, optional
        Constant part [N] (default 0).
    tau_max : (N,) array_like, optional
        End of the stretch [s] (default inf).
    chunk : int
        Rows per block.
    floor_hi, floor_lo : (N,) array_like, optional
        Values [N] the caller already holds for these extremes (e.g. from another stretch of
        the same force).

    Returns
    -------
    fmax, tmax, fmin, tmin : (N,) ndarray
        Values [N] and times τ [s] from the stretch's start (inf for a limit).
    """
    c = np.asarray(c, dtype=complex)
    lam = np.asarray(lam, dtype=complex)
    if c.ndim != 2 or c.shape[1] != lam.size:
        raise ValueError(f"c must be (N, {lam.size}); got {c.shape}")
    N = c.shape[0]
    off = np.zeros(N) if offset is None else np.broadcast_to(
        np.asarray(offset, dtype=float), (N,)).copy()
    tmx = np.full(N, np.inf) if tau_max is None else np.broadcast_to(
        np.asarray(tau_max, dtype=float), (N,)).copy()
    if np.any(lam.real > 0):
        raise ValueError("every λ must have Re λ ≤ 0 (decaying or undamped harmonics)")
    if np.any(lam.real == 0) and not np.all(np.isfinite(tmx)):
        raise ValueError("an undamped harmonic (Re λ = 0) never decays: its extremes need a "
                         "finite tau_max (the envelope bound cannot end the search)")
    flo_hi = np.full(N, -np.inf) if floor_hi is None else np.broadcast_to(
        np.asarray(floor_hi, dtype=float), (N,))
    flo_lo = np.full(N, np.inf) if floor_lo is None else np.broadcast_to(
        np.asarray(floor_lo, dtype=float), (N,))
    out = [np.empty(N) for _ in range(4)]
    for s in range(0, N, chunk):
        sl = slice(s, min(N, s + chunk))
        for k, v in enumerate(_chunk(c[sl], lam, off[sl], tmx[sl], flo_hi[sl], flo_lo[sl])):
            out[k][sl] = v
    return tuple(out)


def _values(cr, ci, lam, t, order=0):
    """Re Σ c λ^order e^{λt} for rows (n, p) and times t (n,)."""
    E = np.exp(t[:, None] * lam)
    if order:
        w = lam ** order
        E = E * w
    return np.sum(cr * E.real - ci * E.imag, axis=1)


def _chunk(c, lam, off, tmx, floor_hi, floor_lo):
    n, p = c.shape
    order = np.argsort(-np.abs(lam))  # fastest first
    lam_o = lam[order]
    c_o = c[:, order]
    absc = np.abs(c_o)
    alpha = lam_o.real
    mag = np.abs(lam_o)
    F0 = off + np.real(np.sum(c_o, axis=1))
    finite_end = np.isfinite(tmx)
    t_end = np.where(finite_end, tmx, 0.0)
    F_end = off + _values(c_o.real, c_o.imag, lam_o, t_end)
    best_hi = np.where(finite_end, np.maximum(F0, F_end), F0)
    best_lo = np.where(finite_end, np.minimum(F0, F_end), F0)
    # the caller's floors: only extremes beyond them must be found (signed_extremes)
    np.maximum(best_hi, np.nan_to_num(floor_hi, nan=-np.inf), out=best_hi)
    np.minimum(best_lo, np.nan_to_num(floor_lo, nan=np.inf), out=best_lo)
    # rows whose envelope bound cannot beat the floors (or F(0), F(end)) need no sampling
    env0 = np.sum(absc, axis=1)
    active = np.flatnonzero(~((off + env0 <= best_hi) & (off - env0 >= best_lo)))
    first = 0  # index of the fastest mode still sampled
    t0 = 0.0
    curv_all = absc * mag ** 2
    cand_r, cand_t, cand_h, cand_s, cand_v = [], [], [], [], []
    h_end = np.zeros(n)  # step of the block that holds tau_max (0: the row stopped before)
    # the sampled value just before tau_max and that block's margin: together with F(tau_max)
    # they bound a maximum between the last sample and the end (the end candidate below)
    last_F = np.full(n, np.nan)
    last_m = np.full(n, np.inf)
    while active.size:
        # leave out the fastest modes whose envelope is negligible on every active row
        while first < p - 1:
            env_drop = rows_matmul(absc[active, :first + 1], np.exp(alpha[:first + 1] * t0))
            o = off[active]
            # relative to the SMALLER extreme: both must stay exact
            scale = np.maximum(np.minimum(np.abs(best_hi[active] - o),
                                          np.abs(best_lo[active] - o)), 1e-300)
            if np.all(env_drop <= _DROP * scale):
                first += 1
            else:
                break
        env_left = rows_matmul(absc[active, :first], np.exp(alpha[:first] * t0)) if first else \
            np.zeros(active.size)
        h = 2 * np.pi / (_PER_PERIOD * mag[first])
        # one sample before t0 and one after t0 + Bh too, with this block's modes and step:
        # every sample t0 … t0 + Bh is judged against neighbours of the same sampled function
        # (the mode set and h may change between blocks, so the boundary sample is judged
        # in both blocks)
        tau = t0 + h * np.arange(-1, _BLOCK + 2)
        E = np.exp(np.multiply.outer(lam_o[first:], tau))  # (p', B+3)
        W = np.concatenate([c_o[active, first:].real, -c_o[active, first:].imag], axis=1)
        F = rows_matmul(W, np.concatenate([E.real, E.imag], axis=0))
        F += off[active, None]
        if t0 == 0.0:
            F[:, 0] = np.nan  # no sample before τ = 0
        masked = bool(tau[-1] > np.min(tmx[active]))
        if masked:
            F[tau[None, :] > tmx[active, None]] = np.nan
            bmax = np.fmax.reduce(F[:, 1:-1], axis=1)
            bmin = np.fmin.reduce(F[:, 1:-1], axis=1)
        else:
            bmax = F[:, 1:-1].max(axis=1)
            bmin = F[:, 1:-1].min(axis=1)
        best_hi[active] = np.fmax(best_hi[active], bmax - env_left)
        best_lo[active] = np.fmin(best_lo[active], bmin + env_left)
        # candidates: sampled local extremes within the margin (the sampled modes' |F''|
        # bound and twice the left-out envelope) of the best so far; the best only grows, so
        # this is a superset of what the final best would select
        margin = 0.125 * np.sum(curv_all[active, first:], axis=1) * h * h + 2 * env_left
        for sign, best, bext in ((1.0, best_hi, bmax), (-1.0, best_lo, -bmin)):
            thr = sign * best[active] - margin
            w = np.flatnonzero(bext >= thr)  # rows whose block can hold a candidate
            if w.size == 0:
                continue
            A = sign * F[w]
            if masked:  # a missing sample counts as lower than its neighbours
                np.nan_to_num(A, copy=False, nan=-np.inf)
            elif t0 == 0.0:
                A[:, 0] = -np.inf
            core = A[:, 1:-1]  # samples t0 … t0 + Bh
            loc = (core >= A[:, :-2]) & (core >= A[:, 2:])
            loc &= core >= thr[w, None]
            ii, kk = np.nonzero(loc)
            cand_r.append(active[w[ii]])
            cand_t.append(tau[kk + 1])
            cand_h.append(np.full(ii.size, h))
            cand_s.append(np.full(ii.size, sign))
            cand_v.append(core[ii, kk] + margin[w[ii]])  # sampled value + margin
        if masked:
            endh = np.flatnonzero(tmx[active] <= tau[-2])  # rows whose stretch ends here
            if endh.size:
                idx = np.searchsorted(tau, tmx[active[endh]], side="right") - 1
                last_F[active[endh]] = F[endh, idx]
                last_m[active[endh]] = margin[endh]
        t0 = tau[-2]
        env = rows_matmul(absc[active], np.exp(alpha * t0))
        o = off[active]
        ended = t0 >= tmx[active]
        h_end[active[ended]] = h
        done = ((o + env <= best_hi[active]) & (o - env >= best_lo[active])) | ended
        if t0 * np.min(-alpha) > 50:
            done[:] = True
        active = active[~done]
    fmax, tmax = best_hi.copy(), np.zeros(n)
    fmin, tmin = best_lo.copy(), np.zeros(n)
    # the sampled-and-bounded bests are lower/upper bounds; the true extremes come from τ = 0,
    # the refined candidates and the limit at infinity
    fmax[:] = F0
    fmin[:] = F0
    hi_end = finite_end & (F_end > F0)
    lo_end = finite_end & (F_end < F0)
    fmax[hi_end], tmax[hi_end] = F_end[hi_end], t_end[hi_end]
    fmin[lo_end], tmin[lo_end] = F_end[lo_end], t_end[lo_end]
    # the end τ = tau_max is a candidate too: a maximum between the last sample and the end
    # is within h/2 of one of them, so within the block's margin of the larger of their
    # values (the sampled modes' |F''| h²/8 and twice the left-out envelope, as for every
    # candidate), and Newton from the end looks inside [tau_max − h, tau_max]
    ends = np.flatnonzero(finite_end & (h_end > 0))
    for sign in (1.0, -1.0):
        cand_r.append(ends)
        cand_t.append(t_end[ends])
        cand_h.append(h_end[ends])
        cand_s.append(np.full(ends.size, sign))
        bound = np.fmax(sign * last_F[ends], sign * F_end[ends]) + last_m[ends]
        cand_v.append(np.where(np.isfinite(last_F[ends]), bound, np.inf))
    if cand_r:
        rr = np.concatenate(cand_r)
        tt = np.concatenate(cand_t)
        hh = np.concatenate(cand_h)
        ss = np.concatenate(cand_s)
        # keep those that can still reach the final best
        vm = np.concatenate(cand_v)
        keep = vm >= np.where(ss > 0, best_hi[rr], -best_lo[rr])
        rr, tt, hh, ss = rr[keep], tt[keep], hh[keep], ss[keep]
        cr, ci = c_o[rr].real, c_o[rr].imag
        t = tt.copy()
        lo, hi = np.maximum(tt - hh, 0.0), np.minimum(tt + hh, tmx[rr])
        lam2 = lam_o * lam_o
        act = np.arange(rr.size)
        tol = 1e-9 * hh
        for _ in range(_NEWTON_STEPS):
            E = np.exp(t[act, None] * lam_o)
            ca, cb = cr[act], ci[act]
            # Re(c λ^k E) = Re(c)Re(λ^k E) − Im(c)Im(λ^k E)
            w1 = E * lam_o
            w2 = E * lam2
            d1 = np.sum(ca * w1.real - cb * w1.imag, axis=1)
            d2 = np.sum(ca * w2.real - cb * w2.imag, axis=1)
            step = np.where(d2 != 0, -d1 / np.where(d2 != 0, d2, 1.0), 0.0)
            t_new = np.clip(t[act] + step, lo[act], hi[act])
            moved = np.abs(t_new - t[act])
            t[act] = t_new
            act = act[moved > tol[act]]
            if act.size == 0:
                break
        val = off[rr] + _values(cr, ci, lam_o, t, 0)
        sampled = off[rr] + _values(cr, ci, lam_o, tt, 0)
        better = ss * val >= ss * sampled
        val = np.where(better, val, sampled)
        t = np.where(better, t, tt)
        for sign, res, rt in ((1.0, fmax, tmax), (-1.0, fmin, tmin)):
            k = np.flatnonzero(ss == sign)
            if k.size == 0:
                continue
            sv = sign * val[k]
            o = np.lexsort((sv, rr[k]))
            last = np.r_[rr[k][o][1:] != rr[k][o][:-1], True]
            sel = k[o[last]]
            upd = sign * val[sel] > sign * res[rr[sel]]
            res[rr[sel[upd]]] = val[sel[upd]]
            rt[rr[sel[upd]]] = t[sel[upd]]
    # the limit τ → ∞
    off = np.where(finite_end, np.nan, off)
    inf_hi = off > fmax
    fmax = np.where(inf_hi, off, fmax)
    tmax = np.where(inf_hi, np.inf, tmax)
    inf_lo = off < fmin
    fmin = np.where(inf_lo, off, fmin)
    tmin = np.where(inf_lo, np.inf, tmin)
    return fmax, tmax, fmin, tmin
