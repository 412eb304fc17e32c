"""Whole-event extremes for roads made only of profiles: a march over the profile nodes.

When every feature of a road is a :class:`dafgen.profile.Profile` (piecewise linear, or
piecewise quadratic for a moving average / tire footprint), the road under every contact is
a polynomial of degree ≤ 2 between consecutive *events* (a contact crossing a sample). In
the coordinate X = v·t (the road position of the first contact [m], contact i at X − l_i)
the events X_n = x0_f + l_i + b_f ξ_k are **the same for every speed**; only the step
durations Δ_n = (X_{n+1} − X_n)/v differ. Conventions as in :mod:`dafgen.event` (SI units;
F is Eq. (2), **positive when the tire unloads**; load = static_load − F; times t [s] from
t = 0 when the first contact is at road position 0).

Exact march
-----------
The modal coordinates obey q_k′ = λ_k q_k + u_k(t), u = Σ_i d1_i r_i + d2_i ṙ_i
(docs/whole_event.md). On interval n the road under contact i is, with ξ = X − X_n [m],
R_i = A_ni + B_ni ξ + C_ni ξ² (speed independent), so r_i(τ) = A + B v τ + C v² τ² and u is
a quadratic in τ; hence, exactly,

    q(Δ) = e^{λΔ} q(0) + u0 Δφ₁(λΔ) + u1 Δ²φ₂(λΔ) + 2 u2 Δ³φ₃(λΔ),

with φ_j the exponential-integrator functions (series near 0, as in :mod:`dafgen.profile`).
e^{λΔ} is applied as 1 + expm1(λΔ) (no coherent rounding of a repeated factor). The step
constants depend only on (distinct step length, speed, mode): for equally spaced samples
there are one or two distinct steps, so the march costs one complex multiply-add per
(node, speed, mode), vectorised over speeds with a Python loop over the nodes, and the
forcing of all nodes is one real matrix product per distinct step. Step lengths equal to
within 8 ulp of the road length are merged and represented by their mean (so the sum of
the steps stays the sum of the true ones: no drift of the node times).

Extremes (rigorous pruning, then branch and bound)
---------------------------------------------------
At every node F and F′ are exact (both one-sided limits: the start of an interval uses its
own piece, the end the piece it ends). Inside interval n the forcing derivative u″ = 2u2 is
constant, so w = q″ + 2u2/λ obeys w′ = λw and |q″(τ)| ≤ |w(0)| + |2u2/λ| (Re λ ≤ 0): a
rigorous bound K_o ≥ |F_o″| on the whole interval (plus the direct term |K_int r̈|). An
interior maximum t* of f = ±F_o has f′(t*) = 0, so f(t*) ≤ f(a) + K s²/2 and
f(t*) ≤ f(b) + K (L − s)²/2 with s = t* − a ≥ |f′(a)|/K and L − s ≥ |f′(b)|/K; the largest
such value is an upper bound U for the interval. Only intervals with U above the best node
value of their case are searched, by bisection with the same bound on every sub-interval
(rigorous: a sub-interval is dropped only when its U ≤ best + 1e-13·max|F|), each level
also evaluating the regula-falsi root of F′ where F′ changes sign, until no sub-interval
can beat the best found. The result is the supremum to within 1e-13 of the case's
max|F| (both signs, both the window [0, T_end] and the passage, per output contact).
After the last exit the harmonic form (``after_terms``) is used by the caller, as for the
general engine :class:`dafgen.event.WholeEvent`, which this class stands in for
(``force(t)`` is delegated to it).

Memory is bounded: speeds are processed in chunks of about ``_CHUNK_BYTES`` of node states.
"""

from __future__ import annotations

import numpy as np

from dafgen.profile import _z_phi2, _z_phi3

__all__ = ["ProfileEvent", "profile_only"]

_CHUNK_BYTES = 48 * 2 ** 20  # node states (complex) per speed chunk
_STEP_ULPS = 8  # step lengths equal to within this many ulp of the road length are merged
_DROP = 1e-14  # intervals shorter than this × the road length are merged (as WholeEvent)
_REL = 1e-13  # search tolerance, relative to the case's max|F|
_LEVELS = 80


def profile_only(features):
    """True when every feature's shape is a profile with pieces of degree 1 or 2."""
    return bool(features) and all(getattr(f.shape, "degree", None) in (1, 2)
                                  and hasattr(f.shape, "phi_nodes") for f in features)


class ProfileEvent:
    """Whole-event extremes of a road of profiles for N speeds (module docstring).

    Same interface as :class:`dafgen.event.WholeEvent` for what the responses use:
    ``terms``, ``N``, ``extremes()``, ``after_terms()``, ``end_time()``, ``force(t)``.
    ``features``: :class:`dafgen.event.Feature` tuples (x0 [m], scale a [m], width b [m],
    Profile); ``speed`` (N,) [m/s].
    """

    def __init__(self, terms, features, speed):
        self.terms = terms
        self.v = np.ascontiguousarray(np.asarray(speed, dtype=float).reshape(-1))
        self.N = self.v.size
        self._features = list(features)
        if not profile_only(self._features):
            raise ValueError("ProfileEvent: every feature must be a Profile")
        if not np.all(terms.lam.real < 0):
            raise ValueError("ProfileEvent needs decaying modes (Re λ < 0)")
        for f in self._features:
            for name in ("x0", "scale", "width"):
                if np.ndim(getattr(f, name)) != 0:
                    raise ValueError("ProfileEvent: features must be the same for every speed")
        self._whole = None
        self._result = None
        self._build_events()

    # ------------------------------------------------------------------ geometry
    def _build_events(self):
        T = self.terms
        m = T.l.size
        X = [np.zeros(1)]
        ends = []
        for f in self._features:
            x0, b = float(f.x0), float(f.width)
            bp = np.asarray(f.shape.BREAKPOINTS, dtype=float)
            for i in range(m):
                X.append(x0 + T.l[i] + b * bp)
            ends.append(x0 + T.l[-1] + b)
        X = np.sort(np.concatenate(X))
        X_end = max(ends)
        X = X[X <= X_end]
        keep = np.r_[True, np.diff(X) > _DROP * X_end]
        X = X[keep]
        if X[-1] != X_end:  # the last exit is kept exactly (merged neighbours dropped)
            X[-1] = X_end
        self._X = X
        self._X_end = X_end
        n = X.size - 1
        dX = np.diff(X)
        Xm = 0.5 * (X[:-1] + X[1:])
        # road under contact i on interval n: A + B ξ + C ξ², ξ = X − X_n [m]
        A = np.zeros((n, m))
        B = np.zeros((n, m))
        C = np.zeros((n, m))
        end_road = np.zeros(m)
        quad = False
        for f in self._features:
            prof = f.shape
            x0, a, b = float(f.x0), float(f.scale), float(f.width)
            xi, h, y, dy = prof._xi, prof._h, prof._y, prof._dy
            q = prof._q
            quad |= q is not None
            E = float(prof.END_LEVEL)
            for i in range(m):
                lead = x0 + T.l[i]
                s_mid = (Xm - lead) / b
                inside = (s_mid >= 0.0) & (s_mid < 1.0)
                past = s_mid >= 1.0
                A[past, i] += a * E
                k = np.flatnonzero(inside)
                if k.size:
                    piece = np.clip(np.searchsorted(xi, s_mid[k], side="right") - 1, 0,
                                    xi.size - 2)
                    w = 1.0 / (b * h[piece])
                    t0 = ((X[k] - lead) / b - xi[piece]) / h[piece]
                    if q is None:
                        A[k, i] += a * (y[piece] + dy[piece] * t0)
                        B[k, i] += a * dy[piece] * w
                    else:
                        qq = q[piece]
                        A[k, i] += a * (y[piece] + t0 * (dy[piece] + qq * t0))
                        B[k, i] += a * (dy[piece] + 2.0 * qq * t0) * w
                        C[k, i] += a * qq * w * w
                end_road[i] += a * E
        # the lowest contact index on a feature at the interval's midpoint (−1: none)
        on = np.full(n, -1)
        for i in range(m - 1, -1, -1):
            hit = np.zeros(n, dtype=bool)
            for f in self._features:
                s_mid = (Xm - float(f.x0) - T.l[i]) / float(f.width)
                hit |= (s_mid >= 0.0) & (s_mid < 1.0)
            on = np.where(hit, i, on)
        self._A, self._B, self._C = A, B, C
        self._quad = quad
        self._on = on
        self._dX = dX
        self._end_road = end_road
        # distinct step lengths (merged within a few ulp of the road length; mean kept)
        tol = _STEP_ULPS * np.spacing(max(abs(X_end), 1.0))
        order = np.argsort(dX, kind="stable")
        sd = dX[order]
        new = np.r_[True, np.diff(sd) > tol]
        grp = np.cumsum(new) - 1
        step_of = np.empty(n, dtype=int)
        step_of[order] = grp
        nd = int(grp[-1]) + 1 if n else 0
        sums = np.bincount(grp, weights=sd, minlength=nd)
        cnt = np.bincount(grp, minlength=nd)
        self._steps = sums / cnt
        self._step_of = step_of
        self._groups = [np.flatnonzero(step_of == d) for d in range(nd)] if nd < 64 else None

    # ------------------------------------------------------------------ public pieces
    def end_time(self):
        """T_end [s] (N,): when the last contact leaves the last feature."""
        return self._X_end / self.v

    def event_times(self):
        """Sorted event times (N, E) [s] (every node crossing, merged as in the march)."""
        return self._X[None, :] / self.v[:, None]

    def _general(self):
        if self._whole is None:
            from dafgen.event import WholeEvent

            self._whole = WholeEvent(self.terms, self._features, self.v)
        return self._whole

    def force(self, t):
        """F [N] at times t (N, T) from time 0 (delegated to :class:`WholeEvent`)."""
        return self._general().force(t)

    def after_terms(self, cases=None, t_start=None):
        """Harmonic form after T_end: F(T_end + τ) = Re Σ_k c[o, k] e^{λ_k τ} + offset[o],
        from the march's state at the last exit. Other ``cases``/``t_start`` are delegated
        to :meth:`WholeEvent.after_terms`. Returns (c (n, m, p), offset (n, m)) [N]."""
        if cases is not None or t_start is not None:
            return self._general().after_terms(cases, t_start)
        res = self._run()
        return res["after_c"], res["after_offset"]

    def extremes(self):
        """The dict of :meth:`dafgen.event.WholeEvent.extremes` ((N, m) arrays)."""
        return {k: v for k, v in self._run().items() if not k.startswith("after_")}

    # ------------------------------------------------------------------ the march
    def _run(self):
        if self._result is None:
            T = self.terms
            m, p = T.l.size, T.lam.size
            N = self.N
            out = {}
            for k in ("window_max", "window_min", "passage_max", "passage_min"):
                out[k] = np.full((N, m), -np.inf if k.endswith("max") else np.inf)
                out[k + "_t"] = np.zeros((N, m))
            out["window_max_on"] = np.full((N, m), -1)
            out["window_min_on"] = np.full((N, m), -1)
            out["after_c"] = np.zeros((N, m, p), dtype=complex)
            out["after_offset"] = np.zeros((N, m))
            ne = self._X.size
            per_speed = 16 * p * (ne + 2 * self._steps.size)
            chunk = max(1, min(N, int(_CHUNK_BYTES // per_speed)))
            for s0 in range(0, N, chunk):
                self._chunk(np.arange(s0, min(N, s0 + chunk)), out)
            for k in ("passage_max", "passage_min"):
                bad = ~np.isfinite(out[k])
                out[k][bad] = np.nan
            self._result = out
        return self._result

    def _step_tables(self, v):
        """Per distinct step d: E = expm1(λΔ), and the forcing weights of A, B, C rows."""
        T = self.terms
        lam = T.lam
        Dt = self._steps[:, None, None] / v[None, :, None]  # (nd, Nc, 1) [s]
        z = lam[None, None, :] * Dt
        with np.errstate(over="ignore", invalid="ignore"):
            E = np.expm1(z)
        zp2 = _z_phi2(z, E)
        P1 = E / lam
        P2 = Dt * zp2 / lam
        P3 = Dt * Dt * _z_phi3(z, zp2) / lam if self._quad else None
        return E, P1, P2, P3

    def _chunk(self, cases, out):
        T = self.terms
        lam = T.lam
        m, p = T.l.size, lam.size
        v = self.v[cases]
        Nc = v.size
        A, B, C = self._A, self._B, self._C
        n = A.shape[0]
        quad = self._quad
        E, P1, P2, P3 = self._step_tables(v)
        vv = v[:, None]
        # forcing of every interval: Q[n + 1] starts as f_n
        Q = np.empty((n + 1, Nc, p), dtype=complex)
        Q[0] = 0.0
        coefs = np.concatenate([A, B, C], axis=1) if quad else np.concatenate([A, B], axis=1)
        groups = self._groups if self._groups is not None else \
            [np.flatnonzero(self._step_of == d) for d in range(self._steps.size)]
        for d, idx in enumerate(groups):
            if idx.size == 0:
                continue
            rows = []
            for i in range(m):
                rows.append(T.d1[:, i] * P1[d])
            for i in range(m):
                rows.append(vv * (T.d2[:, i] * P1[d] + T.d1[:, i] * P2[d]))
            if quad:
                for i in range(m):
                    rows.append(vv * vv * (2.0 * T.d2[:, i] * P2[d] + T.d1[:, i] * P3[d]))
            W = np.stack(rows).reshape(len(rows), -1)  # (3m, Nc p)
            fv = coefs[idx] @ W.view(float).reshape(len(rows), -1)
            Q[idx + 1] = fv.view(complex).reshape(idx.size, Nc, p)
        # the march: q_{n+1} = q_n + E q_n + f_n
        tmp = np.empty((Nc, p), dtype=complex)
        st = self._step_of
        for k in range(n):
            np.multiply(E[st[k]], Q[k], out=tmp)
            tmp += Q[k]
            Q[k + 1] += tmp
        # F, F′ at both ends of every interval
        G = T.G
        Gs = _real_matrix(G)  # Re(G q) = q.view(float) @ Gs
        GLs = _real_matrix(G * lam[None, :])
        Qf = Q.view(float).reshape((n + 1) * Nc, 2 * p)
        RGQ = (Qf @ Gs).reshape(n + 1, Nc, m)
        RGL = (Qf @ GLs).reshape(n + 1, Nc, m)
        Ki, Ci = T.K_int, T.C_int
        H1 = (G @ T.d1).real  # Re Σ_k G_ok d1_ki  (m, m)
        H2 = (G @ T.d2).real
        dX = self._dX
        Ab = A + B * dX[:, None] + C * (dX * dX)[:, None]  # road at the interval's end
        Bb = B + 2.0 * C * dX[:, None]  # dR/dX at the end
        vb = v[None, :, None]

        def direct(R, Rp, Rpp):
            """(−K r − C ṙ, (H1 − ... ) parts of F′) for road R, R′ (per X), R″."""
            F0 = (-(R @ Ki.T))[:, None, :] - vb * (Rp @ Ci.T)[:, None, :]
            F1 = ((R @ H1.T))[:, None, :] + vb * ((Rp @ (H2 - Ki).T))[:, None, :] \
                - (vb * vb) * ((2.0 * Rpp) @ Ci.T)[:, None, :]
            return F0, F1

        Fa0, Fa1 = direct(A, B, C)
        Fb0, Fb1 = direct(Ab, Bb, C)
        Fa = RGQ[:-1] + Fa0
        Fb = RGQ[1:] + Fb0
        dFa = RGL[:-1] + Fa1
        dFb = RGL[1:] + Fb1
        # |F″| bound per interval: Σ|G|(|λ²q + λu0 + u1 + 2u2/λ| + |2u2/λ|) + |K r̈|
        vrows = []
        for i in range(m):
            vrows.append(np.broadcast_to(lam * T.d1[:, i], (Nc, p)))
        for i in range(m):
            vrows.append(vv * (lam * T.d2[:, i] + T.d1[:, i]))
        if quad:
            for i in range(m):
                vrows.append(vv * vv * (2.0 * T.d2[:, i] + 2.0 * T.d1[:, i] / lam))
        Vt = np.stack(vrows).reshape(len(vrows), -1)
        Vf = Vt.view(float).reshape(len(vrows), -1)
        absG = np.abs(G).T  # (p, m)
        lam2 = lam * lam
        K = np.empty((n, Nc, m))
        blk = max(1, (1 << 20) // max(1, Nc * p))
        for k0 in range(0, n, blk):
            k1 = min(n, k0 + blk)
            Wb = (coefs[k0:k1] @ Vf).view(complex).reshape(k1 - k0, Nc, p)
            Wb += lam2 * Q[k0:k1]
            K[k0:k1] = (np.abs(Wb).reshape(-1, p) @ absG).reshape(k1 - k0, Nc, m)
        if quad:
            cst = np.abs(C @ (2.0 * T.d1 / lam[:, None]).T) @ absG + 2.0 * np.abs(C @ Ki.T)
            K += (vb * vb) * cst[:, None, :]
        K *= 1.0 + 1e-9
        Lt = dX[:, None] / v[None, :]  # (n, Nc) [s]
        ta = self._X[:-1, None] / v[None, :]
        tb = self._X[1:, None] / v[None, :]
        on = self._on
        onm = on >= 0
        scale = np.maximum(np.max(np.abs(Fa), axis=0), np.max(np.abs(Fb), axis=0))  # (Nc, m)
        tol = _REL * np.max(scale, axis=1, keepdims=True) + 1e-300
        ctx = dict(Q=Q, v=v, E=E, coefs=coefs, Ki=Ki, Ci=Ci, H1=H1, H2=H2)
        self._last_ctx = ctx  # (the last chunk: for inspection)
        for sign, name in ((1.0, "max"), (-1.0, "min")):
            fa, fb = sign * Fa, sign * Fb
            ga, gb = sign * dFa, sign * dFb
            res = {}
            for kind, mask in (("passage", onm), ("free", ~onm)):
                if not mask.any():
                    res[kind] = None
                    continue
                sel = np.flatnonzero(mask)
                ends = np.maximum(fa[sel], fb[sel])  # (ns, Nc, m)
                j = np.argmax(ends, axis=0)  # (Nc, m)
                best = np.take_along_axis(ends, j[None], 0)[0]
                jn = sel[j]
                use_a = np.take_along_axis(fa[sel], j[None], 0)[0] >= \
                    np.take_along_axis(fb[sel], j[None], 0)[0]
                cidx = np.arange(Nc)[:, None]
                bt = np.where(use_a, ta[jn, cidx], tb[jn, cidx])
                bn = jn
                U = _interior_bound(fa[sel], ga[sel], fb[sel], gb[sel], K[sel],
                                    Lt[sel][:, :, None])
                cand = U > best[None] + tol[None]
                ii, cc, oo = np.nonzero(cand)
                if ii.size:
                    nn = sel[ii]
                    best, bt, bn = self._search(ctx, sign, nn, cc, oo, fa[nn, cc, oo],
                                                ga[nn, cc, oo], fb[nn, cc, oo],
                                                gb[nn, cc, oo], K[nn, cc, oo],
                                                Lt[nn, cc], tol[cc, 0], best, bt, bn)
                res[kind] = (best, bt, bn)
            pas, fre = res["passage"], res["free"]
            if pas is not None:
                out["passage_" + name][cases] = sign * pas[0]
                out["passage_" + name + "_t"][cases] = pas[1]
            wins = [r for r in (fre, pas) if r is not None]  # free first: ties → free
            wbest, wt, wn = wins[0]
            wbest, wt, wn = wbest.copy(), wt.copy(), wn.copy()
            for r in wins[1:]:
                better = r[0] > wbest
                wbest = np.where(better, r[0], wbest)
                wt = np.where(better, r[1], wt)
                wn = np.where(better, r[2], wn)
            out["window_" + name][cases] = sign * wbest
            out["window_" + name + "_t"][cases] = wt
            out["window_" + name + "_on"][cases] = on[wn]
        # after the last exit: decaying part and the static offset at the final level
        u_end = self._end_road @ T.d1.T  # (p,) Σ_i d1_ki R_i
        q_inf = -u_end / lam
        c_mod = Q[n] - q_inf[None, :]
        out["after_c"][cases] = c_mod[:, None, :] * G[None, :, :]
        out["after_offset"][cases] = (G @ q_inf).real - Ki @ self._end_road

    def _eval(self, ctx, nn, cc, tau):
        """F and F′ (k, m) at τ [s] into interval nn, for chunk-local cases cc."""
        T = self.terms
        lam = T.lam
        m = T.l.size
        v = ctx["v"][cc]
        Dt = tau[:, None]
        z = lam[None, :] * Dt
        with np.errstate(over="ignore", invalid="ignore"):
            Ez = np.expm1(z)
        zp2 = _z_phi2(z, Ez)
        P1 = Ez / lam
        P2 = Dt * zp2 / lam
        q0 = ctx["Q"][nn, cc]
        A, B, C = self._A[nn], self._B[nn], self._C[nn]
        vv = v[:, None]
        u0 = A @ T.d1.T + vv * (B @ T.d2.T)
        u1 = vv * (B @ T.d1.T) + 2.0 * vv * vv * (C @ T.d2.T)
        q = q0 + Ez * q0 + u0 * P1 + u1 * P2
        if self._quad:
            P3 = Dt * Dt * _z_phi3(z, zp2) / lam
            u2 = vv * vv * (C @ T.d1.T)
            q += u2 * P3  # P3 = 2Δ³φ₃(λΔ)
            uq = u0 + u1 * Dt + u2 * Dt * Dt
        else:
            uq = u0 + u1 * Dt
        xi = v * tau
        R = A + B * xi[:, None] + C * (xi * xi)[:, None]
        Rp = B + 2.0 * C * xi[:, None]
        G = T.G
        F = (q @ G.T).real - R @ ctx["Ki"].T - vv * (Rp @ ctx["Ci"].T)
        dq = lam * q + uq
        dF = (dq @ G.T).real - vv * (Rp @ ctx["Ki"].T) - 2.0 * vv * vv * (C @ ctx["Ci"].T)
        del m
        return F, dF

    def _search(self, ctx, sign, nn, cc, oo, fa, ga, fb, gb, K, L, tol, best, bt, bn):
        """Branch and bound over candidate (interval nn, case cc, output oo) triples:
        bisection with the interior bound, plus the regula-falsi root of f′ where it
        changes sign from + to −. Updates and returns (best, bt, bn) (Nc, m)."""
        X = self._X
        v = ctx["v"]
        a = np.zeros(nn.size)
        b = L.copy()
        best = best.copy()
        bt = bt.copy()
        bn = bn.copy()
        for _level in range(_LEVELS):
            if nn.size == 0:
                break
            mid = 0.5 * (a + b)
            with np.errstate(divide="ignore", invalid="ignore"):
                rf = a + (b - a) * ga / (ga - gb)
            bracket = (ga > 0) & (gb < 0) & np.isfinite(rf) & (rf > a) & (rf < b)
            pts = np.concatenate([mid, rf[bracket]])
            who = np.concatenate([np.arange(nn.size), np.flatnonzero(bracket)])
            F, dF = self._eval(ctx, nn[who], cc[who], pts)
            fval = sign * F[np.arange(who.size), oo[who]]
            gval = sign * dF[np.arange(who.size), oo[who]]
            # update the best values with every evaluated point
            tval = X[nn[who]] / v[cc[who]] + pts
            order = np.lexsort((fval, oo[who], cc[who]))
            c_s, o_s = cc[who][order], oo[who][order]
            last = np.r_[(c_s[1:] != c_s[:-1]) | (o_s[1:] != o_s[:-1]), True]
            pick = order[last]
            pc, po = cc[who][pick], oo[who][pick]
            better = fval[pick] > best[pc, po]
            pc, po, pk = pc[better], po[better], pick[better]
            best[pc, po] = fval[pk]
            bt[pc, po] = tval[pk]
            bn[pc, po] = nn[who][pk]
            # split at the midpoint
            fm, gm = fval[:nn.size], gval[:nn.size]
            nn2 = np.concatenate([nn, nn])
            cc2 = np.concatenate([cc, cc])
            oo2 = np.concatenate([oo, oo])
            K2 = np.concatenate([K, K])
            tol2 = np.concatenate([tol, tol])
            a2 = np.concatenate([a, mid])
            b2 = np.concatenate([mid, b])
            fa2 = np.concatenate([fa, fm])
            ga2 = np.concatenate([ga, gm])
            fb2 = np.concatenate([fm, fb])
            gb2 = np.concatenate([gm, gb])
            U = _interior_bound(fa2, ga2, fb2, gb2, K2, b2 - a2)
            keep = (U > best[cc2, oo2] + tol2) & (b2 > a2)
            nn, cc, oo, K, tol = nn2[keep], cc2[keep], oo2[keep], K2[keep], tol2[keep]
            a, b, fa, ga, fb, gb = a2[keep], b2[keep], fa2[keep], ga2[keep], fb2[keep], \
                gb2[keep]
        else:
            if nn.size:
                raise RuntimeError(
                    f"ProfileEvent: the extreme search did not converge in {_LEVELS} "
                    f"bisection levels ({nn.size} sub-intervals left); refused rather than "
                    "returning an unverified peak")
        return best, bt, bn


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


def _real_matrix(G):
    """(2p, m) real matrix R with Re(q @ G.T) = q.view(float) @ R for complex q (…, p)."""
    p = G.shape[1]
    R = np.empty((2 * p, G.shape[0]))
    R[0::2] = G.real.T
    R[1::2] = -G.imag.T
    return R
