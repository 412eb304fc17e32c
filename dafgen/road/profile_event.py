"""Whole-event extremes for roads made only of profiles: a march over the profile nodes.

When every feature of a road is a :class:`dafgen.road.profile.Profile` (piecewise linear, or
piecewise quadratic for a moving average / tire footprint), the road under every contact is
a polynomial of degree ≤ 2 between consecutive *events* (a contact crossing a sample). In
the coordinate X = v·t (the road position of the first contact [m], contact i at X − l_i)
the events X_n = x0_f + l_i + b_f ξ_k are **the same for every speed**; only the step
durations Δ_n = (X_{n+1} − X_n)/v differ. Conventions as in :mod:`dafgen.vehicle.event` (SI units;
F is Eq. (2), **positive when the tire unloads**; load = static_load − F; times t [s] from
t = 0 when the first contact is at road position 0).

Exact march
-----------
The modal coordinates obey q_k′ = λ_k q_k + u_k(t), u = Σ_i d1_i r_i + d2_i ṙ_i
(docs/whole_event.md). On interval n the road under contact i is, with ξ = X − X_n [m],
R_i = A_ni + B_ni ξ + C_ni ξ² (speed independent), so r_i(τ) = A + B v τ + C v² τ² and u is
a quadratic in τ; hence, exactly,

    q(Δ) = e^{λΔ} q(0) + u0 Δφ₁(λΔ) + u1 Δ²φ₂(λΔ) + 2 u2 Δ³φ₃(λΔ),

with φ_j the exponential-integrator functions (series near 0, as in :mod:`dafgen.road.profile`).
e^{λΔ} is applied as 1 + expm1(λΔ) (the rounding of the factor is relative to λΔ). The
step constants depend only on (step length, speed, mode): for equally spaced samples there
are one or two distinct steps (tabled, up to 32), so the march costs one complex
multiply-add per (node, speed, mode), vectorised over speeds with a Python loop over the
nodes, and the forcing of a block of nodes is one real matrix product; with more distinct
steps (unequal spacing) the constants are computed per (interval, speed) block by block.
Step lengths in one cell of a grid of 8 ulp of the road length are merged and represented
by their mean (the sum of the steps stays the sum of the true ones: no drift of the node
times).
The matrix products are skinny: BLAS runs on one thread during the march (threadpoolctl).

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
After the last exit the harmonic form (``after_terms``, from the march's last state) is
used by the caller, as for the general engine :class:`dafgen.vehicle.event.WholeEvent`, which this
class stands in for (``force(t)`` and other ``after_terms`` arguments are delegated to it).

Memory is bounded: speeds are processed in chunks of about ``_CHUNK_BYTES`` (node values
and bounds, state checkpoints every 8 nodes, step tables).
"""

from __future__ import annotations

import numpy as np

from dafgen.road.profile import _z_phi2, _z_phi3

__all__ = ["ProfileEvent", "profile_only"]

_CHUNK_BYTES = 192 * 2 ** 20  # per speed chunk (node values, bounds, checkpoints, step tables)
_STEP_ULPS = 8  # step lengths equal to within this many ulp of the road length are merged
_DROP = 1e-14  # intervals shorter than this × the road length are merged (as WholeEvent)
_REL = 1e-13  # search tolerance, relative to the case's max|F|
_LEVELS = 80
_CHECK = 8  # exact per-mode curvature (and a state checkpoint) every this many nodes
_TABLED = 32  # up to this many distinct step lengths: step constants tabled per step


def profile_only(features):
    """True when every feature's shape is a profile with pieces of degree 1 or 2."""
    return bool(features) and all(getattr(f.shape, "degree", None) in (1, 2)
                                  and hasattr(f.shape, "phi_nodes") for f in features)


class ProfileEvent:
    """Whole-event extremes of a road of profiles for N speeds (module docstring).

    Same interface as :class:`dafgen.vehicle.event.WholeEvent` for what the responses use:
    ``terms``, ``N``, ``extremes()``, ``after_terms()``, ``end_time()``, ``force(t)``.
    ``features``: :class:`dafgen.vehicle.event.Feature` tuples (x0 [m], scale a [m], width b [m],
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
        self._keep_last = False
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
        # distinct step lengths: steps in one cell of a grid of 8 ulp of the road length are
        # merged (so a group spans at most that) and represented by their mean
        tol = _STEP_ULPS * np.spacing(max(abs(X_end), 1.0))
        _, step_of = np.unique(np.round(dX / tol), return_inverse=True)
        step_of = step_of.reshape(-1)
        nd = int(step_of.max()) + 1 if n else 0
        sums = np.bincount(step_of, weights=dX, minlength=nd)
        cnt = np.bincount(step_of, minlength=nd)
        self._steps = sums / cnt
        self._step_of = step_of

    # ------------------------------------------------------------------ public pieces
    def end_time(self):
        """T_end [s] (N,): when the last contact leaves the last feature."""
        return self._X_end / self.v

    def event_times(self):
        """Sorted event times (N, E) [s] (every node crossing, merged as in the march)."""
        return self._X[None, :] / self.v[:, None]

    def _general(self):
        if self._whole is None:
            from dafgen.vehicle.event import WholeEvent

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
        """The dict of :meth:`dafgen.vehicle.event.WholeEvent.extremes` ((N, m) arrays)."""
        return {k: v for k, v in self._run().items() if not k.startswith("after_")}

    # ------------------------------------------------------------------ the march
    def _run(self):
        if self._result is None:
            T = self.terms
            m, p = T.l.size, T.lam.size
            N = self.N
            from dafgen.vehicle.event import empty_extremes

            out = empty_extremes(N, m)
            out["after_c"] = np.zeros((N, m, p), dtype=complex)
            out["after_offset"] = np.zeros((N, m))
            ne = self._X.size
            # per speed: node values, bounds and the end-of-chunk temporaries (6 m reals per
            # node), checkpoints, step tables and forcing weights (complex per mode)
            R = (3 if self._quad else 2) * m
            nd = self._steps.size if self._steps.size <= _TABLED else 0
            per_speed = 48 * m * ne + 16 * p * (ne // _CHECK + 1 + (4 + R) * nd)
            chunk = max(1, min(N, int(_CHUNK_BYTES // per_speed)))
            with _one_blas_thread():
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

    def _steps_forcing(self, n, v):
        """e^{λΔ} and the forcing term f of intervals n at speeds v (broadcast shapes S):
        (S + (p,)) each; the same closed form as the tables of distinct steps."""
        T = self.terms
        lam = T.lam
        Dt = (self._dX[n] / v)[..., None]
        z = lam * Dt
        with np.errstate(over="ignore", invalid="ignore"):
            E = np.expm1(z)
        zp2 = _z_phi2(z, E)
        P1 = E / lam
        P2 = Dt * zp2 / lam
        vv = np.broadcast_to(v, np.broadcast_shapes(np.shape(n), np.shape(v)))[..., None]
        A, B = self._A[n], self._B[n]
        f = (A @ T.d1.T) * P1 + vv * ((B @ T.d2.T) * P1 + (B @ T.d1.T) * P2)
        if self._quad:
            C = self._C[n]
            P3 = Dt * Dt * _z_phi3(z, zp2) / lam
            f += (vv * vv) * ((C @ (2.0 * T.d2).T) * P2 + (C @ T.d1.T) * P3)
        return 1.0 + E, f

    def _weights(self, v, P1, P2, P3):
        """Forcing weights (R, Nc·p·2) float per distinct step: f_n = coefs[n] @ W."""
        T = self.terms
        m = T.l.size
        vv = v[:, None]
        out = []
        for d in range(P1.shape[0]):
            rows = [T.d1[:, i] * P1[d] for i in range(m)]
            rows += [vv * (T.d2[:, i] * P1[d] + T.d1[:, i] * P2[d]) for i in range(m)]
            if self._quad:
                rows += [vv * vv * (2.0 * T.d2[:, i] * P2[d] + T.d1[:, i] * P3[d])
                         for i in range(m)]
            W = np.ascontiguousarray(np.stack(rows).reshape(len(rows), -1))
            out.append(W.view(float).reshape(len(rows), -1))
        return out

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

    def _chunk(self, cases, out):
        T = self.terms
        lam = T.lam
        m, p = T.l.size, lam.size
        v = self.v[cases]
        Nc = v.size
        A, B, C = self._A, self._B, self._C
        n = A.shape[0]
        quad = self._quad
        tab = self._tables()
        tabled = self._steps.size <= _TABLED
        if tabled:  # few distinct steps: constants per step, forcing by one product
            E, P1, P2, P3 = self._step_tables(v)
            a_fac = 1.0 + E  # e^{λΔ} per distinct step (nd, Nc, p)
            Wf = self._weights(v, P1, P2, P3)
        else:  # every step its own: constants per (interval, speed), block by block
            a_fac = Wf = None
        Vf = self._curv_weights(v)
        coefs = np.concatenate([A, B, C], axis=1) if quad else np.concatenate([A, B], axis=1)
        G = T.G
        Ki = T.K_int
        # Re(G q) (and Re(G λ² q) for quadratic pieces) from q.view(float): one wide product
        RG = np.concatenate([_real_matrix(G), _real_matrix(G * (lam * lam)[None, :])],
                            axis=1).T if quad else _real_matrix(G).T  # Re(G q) (, Re(G λ² q))
        absG = np.abs(G)
        aGl = tab["aGl"]
        dX = self._dX
        vb = v[None, None, :]
        v2 = vb * vb
        Jc = _CHECK
        Bn = max(Jc, min(256, (1 << 21) // max(1, 16 * Nc * p)) // Jc * Jc)
        nb = (n + Bn - 1) // Bn
        cps = np.empty(((n + Jc - 1) // Jc, Nc, p), dtype=complex)  # q every Jc nodes
        Fn = np.empty((m, n + 1, Nc))  # Re(G q) − K_int r at every node (continuous)
        bump = np.empty((m, n, Nc))  # K L²/8 per interval
        Dn = np.concatenate([tab["Da0"], tab["Db0"][:, -1:]], axis=1)  # −K_int r, nodes
        damped = bool(np.any(T.C_int != 0))
        q = np.zeros((Nc, p), dtype=complex)
        st = self._step_of
        uniform = self._steps.size == 1
        tmp = np.empty((Nc, p), dtype=complex)
        buf = np.empty((Bn + 1, Nc, p), dtype=complex)
        iv2 = 1.0 / (v * v)
        fac_u = (1.0 + 1e-9) / 8.0 * self._steps[0] ** 2 * iv2 if uniform else None
        segs = []
        for b in range(nb):
            k0 = b * Bn
            k1 = min(n, k0 + Bn)
            nk = k1 - k0
            bq = buf[:nk + 1]
            bq[0] = q
            fview = bq[1:].reshape(nk, -1).view(float)
            if uniform:  # (einsum's sum of products beats BLAS at inner dimension 4–6)
                np.einsum("nr,rk->nk", coefs[k0:k1], Wf[0], out=fview)
            elif tabled:
                for d in np.unique(st[k0:k1]):
                    j = np.flatnonzero(st[k0:k1] == d)
                    fview[j] = np.einsum("nr,rk->nk", coefs[k0 + j], Wf[d])
            else:
                a_blk, bq[1:] = self._steps_forcing(np.arange(k0, k1)[:, None], v[None, :])
            for j in range(nk):
                np.multiply(a_fac[st[k0 + j]] if tabled else a_blk[j], bq[j], out=tmp)
                bq[j + 1] += tmp
            q = bq[nk].copy()
            cps[k0 // Jc:(k1 + Jc - 1) // Jc] = bq[0:nk:Jc]
            flat = bq.reshape((nk + 1) * Nc, p).view(float)
            FG = (RG @ flat.T).reshape(-1, nk + 1, Nc)
            sl = slice(k0, k1)
            np.add(FG[:m], Dn[:, k0:k1 + 1, None], out=Fn[:, k0:k1 + 1])
            # |F″| bounds K L²/8 per interval (module docstring). Moving averages (quadratic
            # pieces): |F″| ≤ |F″(0+)| + τ·S on the interval (|e^{λτ} − 1| ≤ |λ|τ),
            # S ≥ Σ|G||λ||w|, so the bump is |F″(0+)| L²/8 plus τ S L²/8 with τ ≤ L = ΔX/v.
            # Linear pieces: |F″| ≤ Σ|G||w| on the interval, w = q″ (w′ = λw inside). Either
            # way |w| is exact at every Jc-th node and carried over the group's nodes by the
            # rigorous jump bounds; the largest carried value of a group serves the group.
            out_b = bump[:, sl]
            if quad:
                F2 = FG[m:, :-1]
                F2 += tab["T2a"][:, sl, None]
                F2 += vb * tab["T2b"][:, sl, None]
                F2 += v2 * tab["T2c"][:, sl, None]
                np.abs(F2, out=out_b)
                if uniform:
                    out_b *= fac_u
                else:
                    out_b *= (1.0 + 1e-9) / 8.0 * iv2
                    out_b *= (dX[sl] * dX[sl])[None, :, None]
                Mg, cj1, cj2 = aGl, tab["CJ1"], tab["CJ2"]
                put = np.add  # the bump is |F″(0+)| L²/8 + τ S L²/8
            else:
                Mg, cj1, cj2 = absG, tab["CK1"], tab["CK2"]
                put = _assign  # the bump is the group's bound itself
            rows = np.arange(k0, k1, Jc)
            ng = rows.size
            Wc = np.einsum("nr,rk->nk", coefs[rows], Vf).view(complex).reshape(ng, Nc, p)
            Wc += lam * lam * bq[0:nk:Jc]
            Scp = (Mg @ np.abs(Wc).reshape(-1, p).T).reshape(m, ng, Nc)
            lastg = np.minimum(rows + Jc, k1) - 1  # last interval of each group
            Scp += vb * (cj1[:, lastg] - cj1[:, rows])[:, :, None]
            Scp += v2 * (cj2[:, lastg] - cj2[:, rows])[:, :, None]
            dmax = np.maximum.reduceat(dX[sl], rows - k0)  # the group's largest ΔX
            if quad:  # (1 + 1e-9) S ΔX³/(8 v³)
                Scp *= ((1.0 + 1e-9) / 8.0 * dmax ** 3)[None, :, None] * (iv2 / v)
            else:  # (1 + 1e-9) S ΔX²/(8 v²)
                Scp *= ((1.0 + 1e-9) / 8.0 * dmax ** 2)[None, :, None] * iv2
            full = (nk // Jc) * Jc
            if full:
                ob = out_b[:, :full].reshape(m, full // Jc, Jc, Nc)
                put(ob, Scp[:, :full // Jc, None, :], out=ob)
            if full < nk:
                put(out_b[:, full:], Scp[:, -1:, :], out=out_b[:, full:])
            # per block and kind (passage/free): the best one-sided end values and the
            # largest bounds, while the block is in cache
            for r0, r1, kind in self._segments(k0, k1):
                if damped:
                    fa_ = Fn[:, r0:r1] + vb * tab["Da1"][:, r0:r1, None]
                    fb_ = Fn[:, r0 + 1:r1 + 1] + vb * tab["Db1"][:, r0:r1, None]
                    vt = np.maximum(np.max(fa_, axis=1), np.max(fb_, axis=1))
                    vb_ = np.minimum(np.min(fa_, axis=1), np.min(fb_, axis=1))
                else:  # F continuous: the one-sided values are the node values
                    nodes = Fn[:, r0:r1 + 1]
                    vt = np.max(nodes, axis=1)
                    vb_ = np.min(nodes, axis=1)
                segs.append((kind, r0, r1, vt, vb_, np.max(bump[:, r0:r1], axis=1)))
        q_end = q
        on = self._on
        # tolerance: 1e-13 of the case's max|F| over the nodes' one-sided values
        scale = np.max([np.maximum(sg[3], -sg[4]) for sg in segs], axis=0)  # (m, Nc)
        tol = _REL * np.max(scale, axis=0) + 1e-300  # (Nc,)
        ctx = dict(v=v, cps=cps, Jc=Jc, a_fac=a_fac, Wf=Wf, Vf=Vf, coefs=coefs)
        if self._keep_last:  # the last chunk's state and bounds, for the tests
            self._last_ctx = ctx
            self._last_bounds = (bump, bump)  # K L²/8 per interval (both signs)
        X = self._X
        combos = []  # (sign, name, kind): one search group each
        g_best, g_bt, g_bn, cand_all = [], [], [], []
        cidx = np.arange(Nc)[None, :]
        for sign, name in ((1.0, "max"), (-1.0, "min")):
            for kind in ("passage", "free"):
                mine = [sg for sg in segs if sg[0] == kind]
                if not mine:
                    continue
                r0s = np.array([sg[1] for sg in mine])
                r1s = np.array([sg[2] for sg in mine])
                # the best end value of this kind: the best segment, then its interval
                vals = sign * np.stack([sg[3] if sign > 0 else sg[4] for sg in mine])
                bounds = vals + np.stack([sg[5] for sg in mine])  # (S, m, Nc) ≥ sup ±F
                js = np.argmax(vals, axis=0)  # (m, Nc)
                best = np.take_along_axis(vals, js[None], 0)[0]
                lo_, hi_ = r0s[js], r1s[js]
                width = int(np.max(hi_ - lo_))
                jj = lo_[..., None] + np.arange(width)  # (m, Nc, width) intervals
                valid = jj < hi_[..., None]
                jj = np.minimum(jj, hi_[..., None] - 1)
                oo3 = np.arange(m)[:, None, None]
                cc3 = np.arange(Nc)[None, :, None]
                fa3, fb3 = self._one_sided(Fn, tab, damped, v, jj, cc3, oo3)
                e3 = np.where(valid, np.maximum(sign * fa3, sign * fb3), -np.inf)
                jb = np.argmax(e3, axis=2)
                bn = np.take_along_axis(jj, jb[..., None], 2)[..., 0]
                fa_b, fb_b = self._one_sided(Fn, tab, damped, v, bn, cidx)
                ia = sign * fa_b >= sign * fb_b
                bt = np.where(ia, X[bn], X[bn + 1]) / v[None, :]
                gi = len(combos)
                combos.append((sign, name, kind))
                # segments whose largest bound can beat the best: their intervals in detail
                ss, oo, cc = np.nonzero(bounds > (best + tol)[None])
                if ss.size:
                    r0, r1 = r0s[ss], r1s[ss]
                    ln = r1 - r0
                    rep = np.repeat(np.arange(ss.size), ln)
                    nn = r0[rep] + (np.arange(rep.size) - np.repeat(np.cumsum(ln) - ln, ln))
                    o_, c_ = oo[rep], cc[rep]
                    fa_i, fb_i = self._one_sided(Fn, tab, damped, v, nn, c_, o_)
                    e = np.maximum(sign * fa_i, sign * fb_i) + bump[o_, nn, c_]
                    hit = e > best[o_, c_] + tol[c_]
                    cand_all.append((np.full(int(hit.sum()), gi), o_[hit], nn[hit], c_[hit]))
                g_best.append(best.T.copy())
                g_bt.append(bt.T.copy())
                g_bn.append(bn.T.copy())
        best_g, bt_g, bn_g = np.stack(g_best), np.stack(g_bt), np.stack(g_bn)  # (G, Nc, m)
        if cand_all:
            gg, oo, ii, cc = (np.concatenate(x) for x in zip(*cand_all))
            if oo.size:
                sg = np.array([c[0] for c in combos])[gg]
                best_g, bt_g, bn_g = self._search(ctx, gg, sg, ii, cc, oo, tol[cc], best_g,
                                                  bt_g, bn_g)
        results = {}
        for gi, (_sign, name, kind) in enumerate(combos):
            results[(name, kind)] = (best_g[gi], bt_g[gi], bn_g[gi])
        for sign, name in ((1.0, "max"), (-1.0, "min")):
            res = {kind: results.get((name, kind)) for kind in ("passage", "free")}
            pas, fre = res["passage"], res["free"]
            if pas is not None:
                out["passage_" + name][cases] = sign * pas[0]
                out["passage_" + name + "_t"][cases] = pas[1]
            # the window: the better of passage and free stretches; a tie to rounding at
            # one instant (an exit where F is continuous) is reported as during the passage
            if pas is None or fre is None:
                wbest, wt, wn = (x.copy() for x in (pas if fre is None else fre))
            else:
                tie = (np.abs(pas[0] - fre[0]) <= tol[:, None]) & \
                    (np.abs(pas[1] - fre[1]) <= 1e-12 * np.abs(fre[1]))
                use = (pas[0] > fre[0]) | tie
                wbest = np.where(use, pas[0], fre[0])
                wt = np.where(use, pas[1], fre[1])
                wn = np.where(use, pas[2], fre[2])
            out["window_" + name][cases] = sign * wbest
            out["window_" + name + "_t"][cases] = wt
            out["window_" + name + "_on"][cases] = on[wn]
        # after the last exit: decaying part and the static offset at the final level
        u_end = self._end_road @ T.d1.T  # (p,) Σ_i d1_ki R_i
        q_inf = -u_end / lam
        out["after_c"][cases] = (q_end - q_inf[None, :])[:, None, :] * G[None, :, :]
        out["after_offset"][cases] = (G @ q_inf).real - Ki @ self._end_road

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


def _one_blas_thread():
    """The march's matrix products are skinny (inner dimension 4–6) and memory bound: a
    multi-threaded BLAS only adds synchronisation (measured 20× slower on a loaded 2-core
    machine). Limit BLAS to one thread during the march when threadpoolctl is installed
    (an optional dependency; without it the results are the same, only slower)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover
        import contextlib

        return contextlib.nullcontext()
    return threadpool_limits(1, user_api="blas")


def _assign(a, b, out):
    """out[...] = b (the signature of np.add(a, b, out=out), a unused)."""
    del a
    out[...] = b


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
