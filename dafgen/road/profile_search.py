"""The extreme search of :class:`dafgen.road.profile_event.ProfileEvent`: bounds, then branch
and bound over the intervals between profile nodes.

:class:`ProfileSearch` holds the methods of ``ProfileEvent`` that find the suprema of ±F
from the march's node values (``ProfileEvent._chunk`` calls them): the speed-independent
bound tables, the one-sided node values, the state inside an interval (re-marched from a
checkpoint), F and its derivatives there, the bisection and the Newton steps. It is a mixin:
every method uses the attributes ``ProfileEvent`` builds (``terms``, ``_X``, ``_dX``, ``_A``,
``_B``, ``_C``, ``_on``, ``_quad``, ``_step_of``) and never imports it. Conventions as in
:mod:`dafgen.vehicle.event`: SI units, F positive when the tire unloads, t [s] from t = 0
when the first contact is at road position 0.

Extremes (rigorous pruning, then branch and bound)
---------------------------------------------------
At every node F is exact, both one-sided limits (the start of an interval uses its own
piece, the end the piece it ends; they differ by C_int·Δṙ with tire damping). Inside
interval n the forcing derivative u″ = 2u2 is constant, so w = q″ + 2u2/λ obeys w′ = λw:
F″(τ) − F″(0+) = Re Σ_k G_k (e^{λ_k τ} − 1) w_k(0) and |e^{λτ} − 1| ≤ |λ|τ (Re λ ≤ 0), hence

    |F_o″| ≤ K_o = |F_o″(0+)| + L·S_o,   S_o ≥ Σ_k |G_ok||λ_k||w_k(0)|   on the interval,

with F″(0+) exact at every node (the same product as F) and S exact every 8 nodes and
carried between them by rigorous bounds of the jumps of w at the nodes ((λd2 + d1)·Δṙ +
d2·Δr̈ and the change of 2u2/λ). By the chord bound sup ±F ≤ max(ends) + K L²/8; blocks and
then intervals whose bound is below the best node value of their case are dropped (on the
benchmark profile ~0.1 % remain). On the rest: an interior maximum t* of f = ±F_o has
f′(t*) = 0, so f(t*) ≤ f(a) + K s²/2 and f(t*) ≤ f(b) + K (L − s)²/2 with s = t* − a ≥
|f′(a)|/K and L − s ≥ |f′(b)|/K (the interval's U, with the smaller of this K and
Σ|G|(|w| + |2u2/λ|) + |K_int r̈|); sub-intervals are bisected while U > best + 1e-13·max|F|,
and a sub-interval certified strictly concave (±F″(a) + K3 (b − a) < 0, K3 = Σ|G||λ||w| ≥
|F‴|) is closed by safeguarded Newton on F′ with exact F″ (its maximum is an end or the
one root of F′). The result is the supremum to within 1e-13 of the case's max|F| (both
signs, the window [0, T_end] and the passage, per output contact), the time of the point
found, and the lowest contact on a feature there (at an exit instant where F is
continuous, a tie of the passage with the free stretch is reported as during the passage).
"""

from __future__ import annotations

import numpy as np

from dafgen.road.phi_functions import z_phi2 as _z_phi2
from dafgen.road.phi_functions import z_phi3 as _z_phi3

__all__ = ["ProfileSearch", "check_long_stretches", "MAX_SEARCH_SAMPLES"]

_REL = 1e-13  # search tolerance, relative to the case's max|F|
_LEVELS = 80  # bisection levels before the search is refused
MAX_SEARCH_SAMPLES = 2e6
"""Most samples (8 per period of the fastest mode) the extreme search may need on the
stretches between nodes longer than one period, per case: the branch and bound bisects such
a stretch down to the oscillations, so its memory grows with the stretch's duration (about
250 bytes per sample, measured: ≈ 0.5 GB at this bound). Beyond it the event is refused
(:func:`check_long_stretches`) instead of exhausting memory."""


class ProfileSearch:
    """The extreme search of a :class:`~dafgen.road.profile_event.ProfileEvent` (module
    docstring): a mixin of its methods, not used alone."""

    def _curv_weights(self, v):
        """V (R, Nc·p·2) float: w = λ²q + coefs[n] @ V is q″(0) + 2u2/λ on interval n."""
        T = self.terms
        lam = T.lam
        m, p = T.l.size, lam.size
        vv = v[:, None]
        rows = [np.broadcast_to(lam * T.d1[:, i], (v.size, p)) for i in range(m)]
        rows += [vv * (lam * T.d2[:, i] + T.d1[:, i]) for i in range(m)]
        if self._quad:
            rows += [vv * vv * (2.0 * T.d2[:, i] + 2.0 * T.d1[:, i] / lam) for i in range(m)]
        V = np.ascontiguousarray(np.stack(rows).reshape(len(rows), -1))
        return V.view(float).reshape(len(rows), -1)

    def _tables(self):
        """Speed-independent (m, n) tables of the direct terms and of the |F″| bound."""
        if getattr(self, "_tab", None) is not None:
            return self._tab
        T = self.terms
        lam = T.lam
        A, B, C = self._A, self._B, self._C
        dX = self._dX
        Ki, Ci, G = T.K_int, T.C_int, T.G
        Ab = A + B * dX[:, None] + C * (dX * dX)[:, None]
        Bb = B + 2.0 * C * dX[:, None]
        t = {}
        # F = Re(G q) + D0 + v·D1 at the start (a) and the end (b) of every interval
        t["Da0"], t["Da1"] = -(A @ Ki.T).T, -(B @ Ci.T).T
        t["Db0"], t["Db1"] = -(Ab @ Ki.T).T, -(Bb @ Ci.T).T
        # F″(0+) = Re(G λ² q) + T2a + v·T2b + v²·T2c (λu0 + u1 and −K_int r̈)
        MA = (G @ (lam[:, None] * T.d1)).real
        MB = (G @ (lam[:, None] * T.d2 + T.d1)).real
        MC = (G @ (2.0 * T.d2)).real
        t["T2a"], t["T2b"], t["T2c"] = (A @ MA.T).T, (B @ MB.T).T, (C @ (MC - 2.0 * Ki).T).T
        # bound of S = Σ_k |G_ok||λ_k||w_k| from one interval to the next: w jumps by
        # (λ d2 + d1)·Δṙ + d2·Δr̈ at a node and by the change of c = 2u2/λ
        aGl = np.abs(G) * np.abs(lam)[None, :]  # (m, p)
        M1 = aGl @ np.abs(lam[:, None] * T.d2 + T.d1)
        M2 = aGl @ np.abs(T.d2)
        M3 = np.abs(G) @ np.abs(T.d1)
        n = A.shape[0]
        J1 = np.zeros((n, M1.shape[0]))
        J2 = np.zeros_like(J1)
        if n > 1:
            J1[1:] = np.abs(B[1:] - Bb[:-1]) @ M1.T
            J2[1:] = 2.0 * (np.abs(C[1:] - C[:-1]) @ M2.T + (np.abs(C[1:]) + np.abs(C[:-1]))
                            @ M3.T)
        t["CJ1"], t["CJ2"] = np.cumsum(J1, axis=0).T, np.cumsum(J2, axis=0).T  # (m, n)
        aG = np.abs(G)
        N1 = aG @ np.abs(lam[:, None] * T.d2 + T.d1)
        N2 = aG @ np.abs(T.d2)
        H1 = np.zeros_like(J1)
        H2 = np.zeros_like(J1)
        if n > 1:
            H1[1:] = np.abs(B[1:] - Bb[:-1]) @ N1.T
            H2[1:] = 2.0 * (np.abs(C[1:] - C[:-1]) @ N2.T)
        # (used for linear pieces only, C = 0: the jumps of w are (λ d2 + d1)·Δṙ)
        t["CK1"], t["CK2"] = np.cumsum(H1, axis=0).T, np.cumsum(H2, axis=0).T
        t["aGl"] = aGl
        self._tab = t
        return t

    def _segments(self, k0, k1):
        """[(r0, r1, kind)]: the intervals k0…k1−1 split into runs of one kind (cached: the
        same blocks recur in every speed chunk)."""
        cache = self.__dict__.setdefault("_seg_cache", {})
        key = (k0, k1)
        if key not in cache:
            on = self._on[k0:k1] >= 0
            cut = np.flatnonzero(on[1:] != on[:-1]) + 1
            edges = np.r_[0, cut, k1 - k0]
            cache[key] = [(k0 + int(a), k0 + int(b), "passage" if on[a] else "free")
                          for a, b in zip(edges[:-1], edges[1:])]
        return cache[key]

    def _one_sided(self, Fn, tab, damped, v, nn, cc, oo=None):
        """F at the start (right limit) and the end (left limit) of interval nn for cases
        cc (and outputs oo; else all outputs, nn/cc shaped (m, Nc))."""
        if oo is None:
            oo = np.arange(Fn.shape[0])[:, None]
        fa = Fn[oo, nn, cc]
        fb = Fn[oo, nn + 1, cc]
        if damped:
            fa = fa + v[cc] * tab["Da1"][oo, nn]
            fb = fb + v[cc] * tab["Db1"][oo, nn]
        return fa, fb

    def _state(self, ctx, nn, cc):
        """q at the start of interval nn for chunk-local cases cc: from the checkpoint
        (every Jc nodes), re-marched with the same steps and forcing (k,) → (k, p)."""
        Jc = ctx["Jc"]
        blk = nn // Jc
        q = ctx["cps"][blk, cc].copy()
        k = blk * Jc
        p = q.shape[1]
        Nc = ctx["v"].size
        st = self._step_of
        coefs = ctx["coefs"]
        for _ in range(Jc):
            go = np.flatnonzero(k < nn)
            if go.size == 0:
                break
            kg, cg = k[go], cc[go]
            if ctx["a_fac"] is None:
                a, f = self._steps_forcing(kg, ctx["v"][cg])
            else:
                d = st[kg]
                a = ctx["a_fac"][d, cg]
                f = np.empty((go.size, p), dtype=complex)
                for dd in np.unique(d):
                    sel = np.flatnonzero(d == dd)
                    Wd = ctx["Wf"][dd].reshape(coefs.shape[1], Nc, p, 2)[:, cg[sel]]
                    f[sel] = np.ascontiguousarray(
                        np.einsum("kr,rkpc->kpc", coefs[kg[sel]], Wd)).view(complex)[..., 0]
            q[go] = a * q[go] + f
            k[go] += 1
        return q

    def _eval(self, ctx, q0, nn, cc, tau, curv=False):
        """F and F′ (k, m) at τ [s] into interval nn (state q0 (k, p) at its start) for
        chunk-local cases cc; with ``curv`` = the intervals' lengths L [s] (and τ = 0) also
        rigorous bounds K ≥ |F″| and K3 ≥ |F‴| over each interval and F″(0+) (returns F,
        F′, K, F″, K3); with ``curv=None`` (F, F′, F″) at τ."""
        T = self.terms
        lam = T.lam
        v = ctx["v"][cc]
        Dt = tau[:, None]
        z = lam[None, :] * Dt
        with np.errstate(over="ignore", invalid="ignore"):
            Ez = np.expm1(z)
        zp2 = _z_phi2(z, Ez)
        P1 = Ez / lam
        P2 = Dt * zp2 / lam
        A, B, C = self._A[nn], self._B[nn], self._C[nn]
        vv = v[:, None]
        u0 = A @ T.d1.T + vv * (B @ T.d2.T)
        u1 = vv * (B @ T.d1.T) + 2.0 * vv * vv * (C @ T.d2.T)
        q = q0 + Ez * q0 + u0 * P1 + u1 * P2
        u2 = vv * vv * (C @ T.d1.T)
        if self._quad:
            P3 = Dt * Dt * _z_phi3(z, zp2) / lam
            q += u2 * P3  # P3 = 2Δ³φ₃(λΔ)
            uq = u0 + u1 * Dt + u2 * Dt * Dt
        else:
            uq = u0 + u1 * Dt
        xi = v * tau
        Rr = A + B * xi[:, None] + C * (xi * xi)[:, None]
        Rp = B + 2.0 * C * xi[:, None]
        G = T.G
        F = (q @ G.T).real - Rr @ T.K_int.T - vv * (Rp @ T.C_int.T)
        dq = lam * q + uq
        dF = (dq @ G.T).real - vv * (Rp @ T.K_int.T) - 2.0 * vv * vv * (C @ T.C_int.T)
        if curv is None:  # also F″(τ) = Re Σ G (λq′ + u′) − K_int r̈
            d2q = lam * dq + (u1 + 2.0 * u2 * Dt)
            F2 = (d2q @ G.T).real - 2.0 * vv * vv * (C @ T.K_int.T)
            return F, dF, F2
        if curv is False:
            return F, dF
        # two rigorous bounds of |F″| on the interval of length curv [s] (τ = 0 here):
        # Σ|G|(|w| + |c|) + |K_int r̈|  and  |F″(0+)| + L Σ|G||λ||w|  (module docstring)
        c = 2.0 * u2 / lam
        w = lam * lam * q0 + lam * u0 + u1 + c
        aw = np.abs(w)
        K1 = (aw + np.abs(c)) @ np.abs(G).T + 2.0 * vv * vv * np.abs(C @ T.K_int.T)
        F2 = ((w - c) @ G.T).real - 2.0 * vv * vv * (C @ T.K_int.T)
        K3 = aw @ (np.abs(G) * np.abs(lam)[None, :]).T  # ≥ |F‴| on the interval
        K2 = np.abs(F2) + curv[:, None] * K3
        return F, dF, np.minimum(K1, K2) * (1.0 + 1e-9), F2, K3 * (1.0 + 1e-9)

    def _search(self, ctx, gg, sign, nn, cc, oo, tol, best, bt, bn):
        """Branch and bound over candidate (interval nn, case cc, output oo) triples of
        search groups gg (one per sign × passage/free; ``sign`` ±1 per candidate):
        bisection with the interior bound, plus the regula-falsi root of f′ where it
        changes sign from + to −. ``best``, ``bt``, ``bn`` (G, Nc, m) are updated and
        returned."""
        X = self._X
        v = ctx["v"]
        q0b = self._state(ctx, nn, cc)
        nb_, cb_ = nn, cc
        L = (self._dX[nn]) / v[cc]
        ar = np.arange(nn.size)
        F0, dF0, K0, F20, K30 = self._eval(ctx, q0b, nn, cc, np.zeros(nn.size), curv=L)
        F1, dF1 = self._eval(ctx, q0b, nn, cc, L)
        fa, ga = sign * F0[ar, oo], sign * dF0[ar, oo]
        fb, gb = sign * F1[ar, oo], sign * dF1[ar, oo]
        ha = sign * F20[ar, oo]  # ±F″ at the sub-interval's start
        sg = sign
        K = K0[ar, oo]
        K3 = K30[ar, oo]
        ci = ar.copy()  # candidate id (into q0b, nb_, cb_)
        a = np.zeros(nn.size)
        b = L.copy()
        best = best.copy()
        bt = bt.copy()
        bn = bn.copy()
        U = _interior_bound(fa, ga, fb, gb, K, b - a)
        keep = U > best[gg, cc, oo] + tol
        ci, oo, K, tol = ci[keep], oo[keep], K[keep], tol[keep]
        gg, sg, K3, ha = gg[keep], sg[keep], K3[keep], ha[keep]
        a, b, fa, ga, fb, gb = a[keep], b[keep], fa[keep], ga[keep], fb[keep], gb[keep]
        for _level in range(_LEVELS):
            if ci.size == 0:
                break
            # strictly concave sub-intervals (±F″ ≤ ±F″(a) + K3 (b − a) < 0): the maximum is
            # an end (counted) or the one root of F′ (solved by safeguarded Newton); done
            conc = ha + K3 * (b - a) < 0.0
            if np.any(conc):
                k = np.flatnonzero(conc & (ga > 0) & (gb < 0))
                if k.size:
                    lk = b[k] - a[k]  # ±F″ ∈ [ha − K3 L, ha + K3 L] < 0 there
                    self._newton(ctx, q0b, nb_, cb_, ci[k], oo[k], gg[k], sg[k], a[k], b[k],
                                 ga[k], gb[k], tol[k], -(ha[k] + K3[k] * lk),
                                 K3[k] * lk - ha[k], best, bt, bn)
                live = ~conc
                ci, oo, K, tol = ci[live], oo[live], K[live], tol[live]
                gg, sg, K3, ha = gg[live], sg[live], K3[live], ha[live]
                a, b, fa, ga, fb, gb = a[live], b[live], fa[live], ga[live], fb[live], \
                    gb[live]
                if ci.size == 0:
                    break
            mid = 0.5 * (a + b)
            with np.errstate(divide="ignore", invalid="ignore"):
                rf = a + (b - a) * ga / (ga - gb)
            bracket = (ga > 0) & (gb < 0) & np.isfinite(rf) & (rf > a) & (rf < b)
            pts = np.concatenate([mid, rf[bracket]])
            who = np.concatenate([np.arange(ci.size), np.flatnonzero(bracket)])
            cw = ci[who]
            F, dF, F2 = self._eval(ctx, q0b[cw], nb_[cw], cb_[cw], pts, curv=None)
            ow = oo[who]
            gw = gg[who]
            fval = sg[who] * F[np.arange(who.size), ow]
            gval = sg[who] * dF[np.arange(who.size), ow]
            tval = X[nb_[cw]] / v[cb_[cw]] + pts
            c_w = cb_[cw]
            order = np.lexsort((fval, ow, c_w, gw))
            g_s, c_s, o_s = gw[order], c_w[order], ow[order]
            last = np.r_[(g_s[1:] != g_s[:-1]) | (c_s[1:] != c_s[:-1]) |
                         (o_s[1:] != o_s[:-1]), True]
            pick = order[last]
            pg, pc, po = gw[pick], c_w[pick], ow[pick]
            better = fval[pick] > best[pg, pc, po]
            pg, pc, po, pk = pg[better], pc[better], po[better], pick[better]
            best[pg, pc, po] = fval[pk]
            bt[pg, pc, po] = tval[pk]
            bn[pg, pc, po] = nb_[cw][pk]
            # split at the midpoint
            fm, gm = fval[:ci.size], gval[:ci.size]
            hm = sg * F2[np.arange(ci.size), oo]
            ci2 = np.concatenate([ci, ci])
            oo2 = np.concatenate([oo, oo])
            gg2 = np.concatenate([gg, gg])
            sg2 = np.concatenate([sg, sg])
            K32 = np.concatenate([K3, K3])
            ha2 = np.concatenate([ha, hm])
            K2 = np.concatenate([K, K])
            tol2 = np.concatenate([tol, tol])
            a2 = np.concatenate([a, mid])
            b2 = np.concatenate([mid, b])
            fa2 = np.concatenate([fa, fm])
            ga2 = np.concatenate([ga, gm])
            fb2 = np.concatenate([fm, fb])
            gb2 = np.concatenate([gm, gb])
            U = _interior_bound(fa2, ga2, fb2, gb2, K2, b2 - a2)
            keep = (U > best[gg2, cb_[ci2], oo2] + tol2) & (b2 > a2)
            ci, oo, K, tol = ci2[keep], oo2[keep], K2[keep], tol2[keep]
            gg, sg, K3, ha = gg2[keep], sg2[keep], K32[keep], ha2[keep]
            a, b, fa, ga, fb, gb = a2[keep], b2[keep], fa2[keep], ga2[keep], fb2[keep], \
                gb2[keep]
        else:
            if ci.size:
                raise RuntimeError(
                    f"ProfileEvent: the extreme search did not converge in {_LEVELS} "
                    f"bisection levels ({ci.size} sub-intervals left); refused rather than "
                    "returning an unverified peak")
        return best, bt, bn

    def _newton(self, ctx, q0b, nb_, cb_, ci, oo, gg, sg, a, b, ga, gb, tol, mc, Mc, best,
                bt, bn):
        """The maximum of ±F on sub-intervals [a, b] where ±F is strictly concave (mc ≤
        −(±F″) ≤ Mc, mc > 0) and ±F′ goes from + to −: Newton on F′ with F″ exact, kept
        inside the bracket (bisection otherwise), until the value at the iterate x is within
        1e-3 of the search tolerance of the maximum, rigorously: |x − t*| ≤ |F′(x)|/mc, so
        F(t*) − F(x) ≤ ½ Mc (F′(x)/mc)² (or 30 iterations, or the step below 1e-13 of the
        interval); the value there updates ``best`` (in place)."""
        X = self._X
        v = ctx["v"]
        with np.errstate(divide="ignore", invalid="ignore"):
            x = a + (b - a) * ga / (ga - gb)
        x = np.where(np.isfinite(x) & (x > a) & (x < b), x, 0.5 * (a + b))
        act = np.arange(ci.size)
        for _ in range(30):
            if act.size == 0:
                break
            c = ci[act]
            F, dF, F2 = self._eval(ctx, q0b[c], nb_[c], cb_[c], x[act], curv=None)
            r = np.arange(act.size)
            o = oo[act]
            g = sg[act] * dF[r, o]
            h = sg[act] * F2[r, o]
            right = g > 0
            a[act] = np.where(right, x[act], a[act])
            b[act] = np.where(right, b[act], x[act])
            with np.errstate(divide="ignore", invalid="ignore"):
                xn = x[act] - g / h
            ok = np.isfinite(xn) & (xn > a[act]) & (xn < b[act])
            xn = np.where(ok, xn, 0.5 * (a[act] + b[act]))
            step = np.abs(xn - x[act])
            # done: keep the evaluated x (its value is within the bound of the maximum)
            done = (step <= 1e-13 * (X[nb_[ci[act]] + 1] - X[nb_[ci[act]]]) / v[cb_[ci[act]]]) | \
                (g == 0) | (0.5 * Mc[act] * (g / mc[act]) ** 2 <= 1e-3 * tol[act])
            x[act] = np.where(done, x[act], xn)
            act = act[~done]
        c = ci
        F, _ = self._eval(ctx, q0b[c], nb_[c], cb_[c], x)
        f = sg * F[np.arange(c.size), oo]
        tval = X[nb_[c]] / v[cb_[c]] + x
        cw = cb_[c]
        order = np.lexsort((f, oo, cw, gg))
        g_s, c_s, o_s = gg[order], cw[order], oo[order]
        last = np.r_[(g_s[1:] != g_s[:-1]) | (c_s[1:] != c_s[:-1]) | (o_s[1:] != o_s[:-1]),
                     True]
        pick = order[last]
        pg, pc, po = gg[pick], cw[pick], oo[pick]
        better = f[pick] > best[pg, pc, po]
        pg, pc, po, pk = pg[better], pc[better], po[better], pick[better]
        best[pg, pc, po] = f[pk]
        bt[pg, pc, po] = tval[pk]
        bn[pg, pc, po] = nb_[c][pk]



def _interior_bound(fa, ga, fb, gb, K, L):
    """Upper bound of f at an interior critical point (f′ = 0) of an interval of length L
    with end values fa, fb, end slopes ga, gb and |f″| ≤ K; −inf where none can exist."""
    with np.errstate(divide="ignore", invalid="ignore"):
        s_lo = np.abs(ga) / K
        s_hi = L - np.abs(gb) / K
        sc = (fb - fa) / (K * L) + 0.5 * L  # where fa + K s²/2 = fb + K (L − s)²/2
    s = np.clip(sc, s_lo, s_hi)
    val = np.where(sc < s_lo, fb + 0.5 * K * (L - s_lo) ** 2,
                   np.where(sc > s_hi, fa + 0.5 * K * s_hi ** 2, fa + 0.5 * K * s * s))
    none = (s_lo > s_hi) | ~(K > 0)
    return np.where(none, -np.inf, val)


def check_long_stretches(lam, dX, v):
    """Refuse a profile event whose stretches between nodes need more than
    :data:`MAX_SEARCH_SAMPLES` search samples at the slowest speed.

    Parameters
    ----------
    lam : numpy.ndarray
        The vehicle's eigenvalues λ [rad/s].
    dX : numpy.ndarray
        Lengths [m] of the intervals between events (nodes under any contact).
    v : numpy.ndarray
        The speeds [m/s].

    Raises
    ------
    ValueError
        One line: the longest stretch, the speed, the samples needed, and what to do.
    """
    f = float(np.max(np.abs(lam))) / (2 * np.pi)  # fastest mode [Hz]
    if f == 0.0 or dX.size == 0:
        return
    v_lo = float(np.min(v))
    dur = dX / v_lo
    long = dur[dur * f > 1.0]
    need = 8.0 * f * float(np.sum(long))
    if need > MAX_SEARCH_SAMPLES:
        raise ValueError(
            f"the profile's longest stretch without a sample is {float(np.max(dX)):.4g} m: at "
            f"{v_lo:.4g} m/s searching the stretches longer than one period of the fastest "
            f"mode ({f:.3g} Hz) needs about {need:.3g} samples, more than "
            f"MAX_SEARCH_SAMPLES = {MAX_SEARCH_SAMPLES:g} (memory): raise the speed, or "
            "resample the profile more densely (its interpolant is the same)")
