"""The extreme search of :class:`dafgen.road.road_event.RoadEvent`: candidates from the
march's samples, refined exactly, and the free-vibration stretches.

:class:`RoadSearch` holds the methods of ``RoadEvent`` that find the suprema of ±F once a
chunk of speeds is marched (``RoadEvent._chunk`` calls ``_search`` and ``_free``): the
samples' local extremes within the curvature margin of the case's best value are refined
exactly as in ``WholeEvent`` (cubic Hermite start, secant steps on F′; F and F′ at an iterate
from the kept Ψ of its bracket's left sample by the same Gauss–Legendre step over the part
of the step it needs, ``WholeEvent._refine``); the stretches with no pair on (free
vibration) are searched by :func:`dafgen.vehicle.harmonics.signed_extremes` with the window
extremes as floors, from the exact P at their start, only where the bound of
:func:`_stretch_bound` (Σ|c|, or the pair bound for modes of close frequency) can beat them.

A mixin: the methods use what ``RoadEvent`` builds (``terms``, ``features``, ``_segs``,
``_ctx``, ``_pair_table``) and ``WholeEvent``'s ``_refine``, ``_reduce`` and
``_evaluate``; this module never imports ``road_event``. :func:`_gl_weights` (the march's
Gauss–Legendre step weights) is here because both the march and the search use it.
Conventions as in :mod:`dafgen.vehicle.event`: SI units, F positive when the tire unloads,
t [s] from t = 0 when the first contact is at road position 0.
"""

from __future__ import annotations

import numpy as np

from dafgen.vehicle.event import _EDGE, _GL_1X, _GL_W, _GL_X, _second_derivative

__all__ = ["RoadSearch"]


class RoadSearch:
    """The extreme search of a :class:`~dafgen.road.road_event.RoadEvent` (module
    docstring): a mixin of its methods, placed before ``WholeEvent`` in the bases."""

    def _evaluate(self, c, t, t_ref, deriv=False, phis=None, curv=None):
        ctx = getattr(self, "_ctx", None)
        if ctx is None or phis is None or "base" not in phis[0]:
            return super()._evaluate(c, t, t_ref, deriv, phis, curv)
        F, dF = self._carried_brackets(phis[0]["base"], t - phis[0]["base_t"])
        return (F, dF) if deriv else F

    def _bracket_table(self, rows, cols):
        """Per bracket (left sample: slot ``rows``, chunk-local case ``cols``) what every
        iterate inside it uses: Ψ there, the speed, the level under each contact, and per
        shape module the (bracket, pair) entries of its segment (contact, a, a D, s at the
        sample, piece, v/b)."""
        T = self.terms
        ctx = self._ctx
        pt = self._pair_table()
        segn = ctx["slot_seg"][rows]
        jj = ctx["slot_j"][rows]
        cnt = ctx["cnt_of"][segn]
        vv = ctx["v"][cols]
        ne = pt["ne"][segn]
        rep = np.repeat(np.arange(rows.size), ne)
        e = pt["e0"][segn][rep] + (np.arange(rep.size) - np.repeat(np.cumsum(ne) - ne, ne))
        mods = {}
        for fi, f in enumerate(self.features):
            mods.setdefault(id(f["mod"]), (f["mod"], []))[1].append(fi)
        groups = []
        ef = pt["f"][e]
        for mod, fis in mods.values():
            w = np.flatnonzero(np.isin(ef, fis))
            if w.size == 0:
                continue
            rw, ew = rep[w], e[w]
            sa, sb_, lo, hi = pt["sa"][ew], pt["sb"][ew], pt["lo"][ew], pt["hi"][ew]
            a, b, i = pt["a"][ew], pt["b"][ew], pt["i"][ew]
            jr, cr = jj[rw], cnt[rw]
            s0 = np.where(jr == cr - 1, sb_, sa + (sb_ - sa) * jr / (cr - 1))
            groups.append(dict(mod=mod, br=rw, i=i, a=a, b=b, lo=lo, hi=hi, s0=s0,
                               vb=vv[rw] / b, coef=a[:, None] * T.D[:, i].T,
                               dup=np.unique(rw).size < rw.size))
        return dict(psi=ctx["Psi"][rows, cols], v=vv, level=pt["level"][segn],
                    groups=groups, n=rows.size)

    def _carried_brackets(self, ids, tau):
        """F, F′ (k, m) at τ > 0 [s] after the left samples of brackets ``ids`` (inside
        their steps; _bracket_table): Ψ carried by the Gauss–Legendre step of the march, the
        road evaluated there (as :meth:`_carried`)."""
        T = self.terms
        lam = T.lam
        tab = self._ctx["brackets"]
        k = ids.size
        damped = bool(np.any(T.C_int != 0))
        vv = tab["v"][ids]
        Et, W = _gl_weights(tau[:, None] * lam)  # (M, k, p)
        psi = tab["psi"][ids] * Et
        level = tab["level"][ids]
        r = level.copy()
        rp = np.zeros(r.shape)
        rpp = np.zeros(r.shape) if damped else None
        pos = np.full(tab["n"], -1)
        pos[ids] = np.arange(k)
        for g in tab["groups"]:
            loc = pos[g["br"]]
            sel = np.flatnonzero(loc >= 0)
            if sel.size == 0:
                continue
            rl = loc[sel]
            mod = g["mod"]
            s0, lo, hi = g["s0"][sel], g["lo"][sel], g["hi"][sel]
            a, b, i = g["a"][sel], g["b"][sel], g["i"][sel]
            d = tau[rl] * g["vb"][sel]
            R = np.asarray(mod.shape(s0[:, None] + d[:, None] * _GL_X), dtype=float)
            inc = W[0, rl] * R[:, 0, None]  # Σ_m R_m W_m (a loop: ~3 × faster than einsum)
            for mm in range(1, _GL_X.size):
                inc += W[mm, rl] * R[:, mm, None]
            inc *= g["coef"][sel]
            if g["dup"]:  # two contacts of a bracket on features of this module
                np.add.at(psi, rl, inc)
            else:
                psi[rl] += inc
            # (a contact is on one feature at a time: the (bracket, contact) are distinct)
            s = np.clip(s0 + d, lo, hi)
            r[rl, i] += a * np.asarray(mod.shape(s), dtype=float)
            s_sl = np.where((s >= hi) & (hi < 1.0), hi - _EDGE, s)
            rp[rl, i] += a / b * np.asarray(mod.slope(s_sl), dtype=float)
            if damped:
                rpp[rl, i] += a / (b * b) * _second_derivative(mod, s, lo, hi)
        rdot = rp * vv[:, None]  # dr/dt
        q = psi - level @ T.D.T + r @ T.d2.T
        F = (q @ T.G.T).real - r @ T.K_int.T - rdot @ T.C_int.T
        dq = lam * q + r @ T.d1.T + rdot @ T.d2.T
        dF = (dq @ T.G.T).real - rdot @ T.K_int.T
        if damped:
            dF -= (rpp * (vv * vv)[:, None]) @ T.C_int.T
        return F, dF

    # ------------------------------------------------------------------ the search
    def _search(self, cases, F, first, last, h, out, seg_stats):
        """Candidates and their refinement (as WholeEvent._on_segments): F (S, Nc, m) at the
        on-segments' samples; ``seg_stats`` per on-segment (first slot, count, max and min
        of F, the largest curvature margin) (Nc, m)."""
        ctx = self._ctx
        S, Nc, m = F.shape
        v = ctx["v"]
        seg_on = np.array([sg["on"] for sg in self._segs])
        Xa = np.array([sg["Xa"] for sg in self._segs])
        Xb = np.array([sg["Xb"] for sg in self._segs])
        sseg, sj = ctx["slot_seg"], ctx["slot_j"]
        cnt = np.array([ctx["lay"][n][1] for n in sseg])
        Xs = Xa[sseg] + (Xb[sseg] - Xa[sseg]) * sj / (cnt - 1)  # (S,) sample positions
        Xs = np.where(sj == cnt - 1, Xb[sseg], Xs)
        found = []
        for sign in (1.0, -1.0):
            # the case's best sample of sign·F over every on-segment
            best = np.max([sign * (mx if sign > 0 else mn) for _, _, mx, mn, _ in seg_stats],
                          axis=0)  # (Nc, m)
            floor = best - 1e-12 * np.abs(best)
            rr_, cc_, oo_ = [], [], []
            for s0, n_, mx, mn, mg in seg_stats:
                # a candidate is a sampled local maximum of sign·F within its margin of the
                # best (margin ≤ the segment's largest): blocks whose extreme cannot reach it
                # have none (the same candidates as a search of every sample)
                ext = mx if sign > 0 else -mn
                cs = np.flatnonzero(_rany(ext + mg >= floor))
                if cs.size == 0:
                    continue
                A = sign * F[s0:s0 + n_][:, cs, :]  # (n, k, m)
                loc = np.ones(A.shape, dtype=bool)
                loc[1:] &= A[1:] >= A[:-1]
                loc[:-1] &= A[:-1] >= A[1:]
                d2 = np.zeros(A.shape)
                d2[1:-1] = np.abs(A[2:] - 2.0 * A[1:-1] + A[:-2])
                marg = d2.copy()
                marg[1:] = np.maximum(marg[1:], d2[:-1])
                marg[:-1] = np.maximum(marg[:-1], d2[1:])
                marg *= 0.5
                rr, kk, oo = np.nonzero(loc & (A >= floor[cs][None] - marg))
                rr_.append(s0 + rr)
                cc_.append(cs[kk])
                oo_.append(oo)
            cat = (lambda x: np.concatenate(x) if x else np.zeros(0, dtype=int))  # noqa: E731
            found.append((sign, cat(rr_), cat(cc_), cat(oo_)))

        def t_of(r, c):
            return Xs[r] / v[c]

        dFs = ctx["dF"]  # F′ at the samples (kept by the march)

        def dF(r, c, o):
            return dFs[r, c, o]

        br = []
        for sign, rr, cc, oo in found:
            gk = sign * dF(rr, cc, oo)
            go_right = (gk > 0) & ~last[rr] | first[rr]
            il = np.where(go_right, rr, rr - 1)
            ir = np.where(go_right, rr + 1, rr)
            ok = ~(first[rr] & last[rr])
            br.append((il[ok], ir[ok], cc[ok], oo[ok], np.full(np.count_nonzero(ok), sign)))
        il, ir, ic, io, sg = (np.concatenate(x) for x in zip(*br, strict=True))
        ga, gb = sg * dF(il, ic, io), sg * dF(ir, ic, io)
        # what the iterates of a bracket share (its left sample's Ψ, segment, pairs), once;
        # _evaluate gets the bracket numbers as ``base``
        ctx["brackets"] = self._bracket_table(il, ic)
        t_val, val = self._refine(ic, t_of(il, ic), t_of(ir, ic), t_of(il, ic), io, sg, h,
                                  sg * F[il, ic, io], sg * F[ir, ic, io], ga, gb,
                                  base=np.arange(il.size), phis=[dict(Phi=None, map=None)])
        for sign, rr, cc, oo in found:
            k = sg == sign
            all_case = cases[np.concatenate([cc, ic[k]])]
            all_o = np.concatenate([oo, io[k]])
            all_val = np.concatenate([sign * F[rr, cc, oo], val[k]])
            all_t = np.concatenate([t_of(rr, cc), t_val[k]])
            all_on = np.concatenate([seg_on[sseg[rr]], seg_on[sseg[il[k]]]])
            name = "max" if sign > 0 else "min"
            self._reduce(out, "window_" + name, all_case, all_o, sign * all_val, all_t,
                         all_on, sign, m)
            # the window holds only the on-segments' candidates so far (the free stretches
            # come after): the passage extremes of these cases are the same values and times
            for x in ("", "_t"):
                out["passage_" + name + x][cases] = out["window_" + name + x][cases]

    def _free(self, cases, free, out):
        """Window extremes on the stretches with no pair on: harmonic sums from the exact
        past part P at their start (F = Re Σ G P e^{λτ} + offset)."""
        from dafgen.vehicle.harmonics import signed_extremes

        if not free:
            return
        T = self.terms
        lam = T.lam
        m, p = T.l.size, lam.size
        v = self._ctx["v"]
        Nc = v.size
        nf = len(free)
        # the amplitudes mode first, rows ordered (stretch, output, case): every operation
        # below runs over whole contiguous rows (products of a P column with a G entry)
        cT = np.empty((p, nf, m, Nc), dtype=complex)
        off = np.empty((nf, m, Nc))
        L = np.empty((nf, 1, Nc))
        ta = np.empty((nf, 1, Nc))
        for k, (n, P) in enumerate(free):
            sg = self._segs[n]
            for j in range(p):
                for o in range(m):
                    np.multiply(P[:, j], T.G[o, j], out=cT[j, k, o])
            q_inf = -(T.d1 @ sg["level"]) / lam
            off[k] = ((T.G @ q_inf).real - T.K_int @ sg["level"])[:, None]
            L[k] = (sg["Xb"] - sg["Xa"]) / v
            ta[k] = sg["Xa"] / v
        shape = (nf, m, Nc)
        cs = np.broadcast_to(cases[None, None, :], shape).reshape(-1)
        os_ = np.broadcast_to(np.arange(m)[None, :, None], shape).reshape(-1)
        cT = cT.reshape(p, -1)
        off = off.reshape(-1)
        Lr = np.broadcast_to(L, shape).reshape(-1)
        t0 = np.broadcast_to(ta, shape).reshape(-1)
        # |F − offset| ≤ B on the stretch (_stretch_bound: Σ|c|, or less for modes of close
        # frequencies): rows that cannot beat the floors (the window extremes so far, which
        # include both ends' values) are not searched. Two rounds: first the stretch of each
        # (case, output) whose bound exceeds its floors most, then the others against the
        # floors that round has raised
        env = _stretch_bound(cT, lam, Lr, off)
        fhi, flo = out["window_max"][cs, os_], out["window_min"][cs, os_]
        excess = np.maximum(off + env - fhi, flo - (off - env)).reshape(nf, Nc * m)
        first = np.argmax(excess, axis=0) * (Nc * m) + np.arange(Nc * m)
        first = first[excess.reshape(-1)[first] > 0]
        rest = np.ones(cs.size, dtype=bool)
        rest[first] = False
        for rows in (first, np.flatnonzero(rest)):
            fhi, flo = out["window_max"][cs[rows], os_[rows]], out["window_min"][cs[rows],
                                                                               os_[rows]]
            keep = (off[rows] + env[rows] > fhi) | (off[rows] - env[rows] < flo)
            act, fhi, flo = rows[keep], fhi[keep], flo[keep]
            if act.size == 0:
                continue
            fmax, tmax, fmin, tmin = signed_extremes(np.ascontiguousarray(cT[:, act].T), lam,
                                                     off[act], Lr[act], chunk=8192,
                                                     floor_hi=fhi, floor_lo=flo)
            hi = fmax > fhi  # only a better value changes the window
            lo = fmin < flo
            none = np.full(act.size, -1)
            if hi.any():
                self._reduce(out, "window_max", cs[act][hi], os_[act][hi], fmax[hi],
                             (t0[act] + tmax)[hi], none[hi], 1.0, m)
            if lo.any():
                self._reduce(out, "window_min", cs[act][lo], os_[act][lo], fmin[lo],
                             (t0[act] + tmin)[lo], none[lo], -1.0, m)


_HALF = _GL_X.size // 2
assert _GL_X.size % 2 == 0 and np.allclose(_GL_X[::-1], _GL_1X, rtol=0, atol=1e-15)


def _gl_weights(z):
    """e^{z} and the march's Gauss–Legendre weights z w_m e^{z(1−x_m)} ((M,) + z.shape),
    with 1 + M/2 complex exponentials instead of 1 + M: the nodes are symmetric,
    1 − x_m = x_{M−1−m} (to rounding), so e^{z(1−x_m)} is e^{z x_{M−1−m}} for the upper half
    and e^{z}/e^{z x_m} for the lower half. Node first: every operation runs over whole
    contiguous arrays of z's shape (a short trailing node axis is several times slower)."""
    E = np.exp(z)
    M = _GL_X.size
    ex = np.empty((M,) + z.shape, dtype=complex)
    for m in range(_HALF):
        e = ex[M - 1 - m]
        np.multiply(z, _GL_X[m], out=e)
        np.exp(e, out=e)  # e^{z(1 − x_{M−1−m})} = e^{z x_m}
        np.divide(E, e, out=ex[m])  # e^{z(1 − x_m)} = e^z / e^{z x_m}
    for m in range(M):
        ex[m] *= z * _GL_W[m]
    return E, ex


def _stretch_bound(c, lam, L, off):
    """B (n,) ≥ |F(τ) − off| for 0 ≤ τ ≤ L, F = off + Re Σ_k c_k e^{λ_k τ} (c given mode
    first, (p, n); Re λ ≤ 0), the smaller of Σ_k|c_k| and the **pair bound**: with the modes
    sorted by
    frequency and taken in pairs (k, l), Δ = λ_l − λ_k,

        |c_k e^{λ_k τ} + c_l e^{λ_l τ}| = e^{Re λ_k τ} |c_k + c_l + c_l (e^{Δτ} − 1)|
                                         ≤ |c_k + c_l| + |c_l| (e^{|Δ|L} − 1)

    (|e^{z} − 1| ≤ e^{|z|} − 1; factoring out e^{λ_l τ} instead gives |c_k| in place of
    |c_l|: the smaller is taken), plus |c| of an odd mode left over. Two modes of nearly
    the same frequency (a vehicle's two wheel hops, its bounce and pitch) whose amplitudes
    nearly cancel at the start of the stretch, as the force's continuity often makes them,
    are so bounded by about their sum rather than the sum of their moduli. A relative 1e-12
    of |off| + Σ|c| covers rounding."""
    a = np.abs(c)
    total = a.sum(axis=0)
    order = np.argsort(lam.imag, kind="stable")
    pb = np.zeros(c.shape[1])
    for j in range(0, order.size - 1, 2):
        k, l_ = order[j], order[j + 1]
        grow = np.expm1(abs(lam[l_] - lam[k]) * L)
        pb += np.abs(c[k] + c[l_]) + np.minimum(a[k], a[l_]) * grow
    if order.size % 2:
        pb += a[order[-1]]
    return np.minimum(total, pb) + 1e-12 * (np.abs(off) + total)


def _rany(x):
    """x.any(axis=1) for a short second axis (modes, contacts), column by column: numpy's
    reduction over a short trailing axis is ~8 × slower."""
    out = x[:, 0].copy()
    for k in range(1, x.shape[1]):
        out |= x[:, k]
    return out
