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

Extremes: rigorous pruning of the intervals by bounds of |F″|, then branch and bound
on the rest (:mod:`dafgen.road.profile_search`: the bounds, the search, its
guarantee). The result is the supremum to within 1e-13 of the case's max|F|.
After the last exit the harmonic form (``after_terms``, from the march's last state) is
used by the caller, as for the general engine :class:`dafgen.vehicle.event.WholeEvent`, which this
class stands in for (``force(t)`` and other ``after_terms`` arguments are delegated to it).

Memory is bounded: speeds are processed in chunks of about ``_CHUNK_BYTES`` (node values
and bounds, state checkpoints every 8 nodes, step tables).
"""

from __future__ import annotations

import numpy as np

from dafgen.road.phi_functions import z_phi2 as _z_phi2
from dafgen.road.phi_functions import z_phi3 as _z_phi3
from dafgen.road.profile_search import _REL, ProfileSearch, check_long_stretches
from dafgen.road.profile_search import MAX_SEARCH_SAMPLES as MAX_SEARCH_SAMPLES  # (here too)

__all__ = ["ProfileEvent", "profile_only", "check_long_stretches", "MAX_SEARCH_SAMPLES"]

_CHUNK_BYTES = 192 * 2 ** 20  # per speed chunk (node values, bounds, checkpoints, step tables)
_STEP_ULPS = 8  # step lengths equal to within this many ulp of the road length are merged
_DROP = 1e-14  # intervals shorter than this × the road length are merged (as WholeEvent)
_CHECK = 8  # exact per-mode curvature (and a state checkpoint) every this many nodes
_TABLED = 32  # up to this many distinct step lengths: step constants tabled per step


def profile_only(features):
    """True when every feature's shape is a profile with pieces of degree 1 or 2.

    Parameters
    ----------
    features : sequence of dafgen.vehicle.event.Feature
        The road's features.

    Returns
    -------
    bool
    """
    return bool(features) and all(getattr(f.shape, "degree", None) in (1, 2)
                                  and hasattr(f.shape, "phi_nodes") for f in features)


class ProfileEvent(ProfileSearch):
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
        """When the last contact leaves the last feature.

        Returns
        -------
        numpy.ndarray
            T_end [s] (N,).
        """
        return self._X_end / self.v

    def event_times(self):
        """Every node crossing, merged as in the march.

        Returns
        -------
        numpy.ndarray
            Sorted event times [s] (N, E).
        """
        return self._X[None, :] / self.v[:, None]

    def _general(self):
        if self._whole is None:
            from dafgen.vehicle.event import WholeEvent

            self._whole = WholeEvent(self.terms, self._features, self.v)
        return self._whole

    def force(self, t):
        """F [N] at times t (delegated to :class:`~dafgen.vehicle.event.WholeEvent`).

        Parameters
        ----------
        t : numpy.ndarray
            Times [s] from t = 0, (N, T).

        Returns
        -------
        numpy.ndarray
            F [N] (N, T, m), positive when the tire unloads.
        """
        return self._general().force(t)

    def after_terms(self, cases=None, t_start=None):
        """Harmonic form after T_end: F(T_end + τ) = Re Σ_k c[o, k] e^{λ_k τ} + offset[o],
        from the march's state at the last exit.

        Parameters
        ----------
        cases, t_start : optional
            Other cases or start times: delegated to :meth:`WholeEvent.after_terms`.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            c (n, m, p) [N] complex and offset (n, m) [N].
        """
        if cases is not None or t_start is not None:
            return self._general().after_terms(cases, t_start)
        res = self._run()
        return res["after_c"], res["after_offset"]

    def extremes(self):
        """The whole-event extremes, by the march and the search.

        Returns
        -------
        dict of numpy.ndarray
            As :meth:`dafgen.vehicle.event.WholeEvent.extremes` ((N, m) arrays).
        """
        return {k: v for k, v in self._run().items() if not k.startswith("after_")}

    # ------------------------------------------------------------------ the march
    def _run(self):
        if self._result is None:
            check_long_stretches(self.terms.lam, self._dX, self.v)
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
            self._check_finite(out)
            self._result = out
        return self._result

    def _check_finite(self, out):
        """A NaN or inf in the window extremes or the after-passage terms raises a one-line
        ValueError naming the profile(s) and the case's speed (never a skipped value)."""
        for k in ("window_max", "window_min", "after_c", "after_offset"):
            bad = ~np.isfinite(out[k].reshape(self.N, -1)).all(axis=1)
            if bad.any():
                c = int(np.flatnonzero(bad)[0])
                names = ", ".join(repr(getattr(f.shape, "name", None) or "profile")
                                  for f in self._features)
                raise ValueError(f"profile engine: {k} is not finite for case {c} (speed "
                                 f"{float(self.v[c]):.6g} m/s) over {names} "
                                 f"({int(bad.sum())} case(s)); a non-finite force is never "
                                 "skipped")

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


def _real_matrix(G):
    """(2p, m) real matrix R with Re(q @ G.T) = q.view(float) @ R for complex q (…, p)."""
    p = G.shape[1]
    R = np.empty((2 * p, G.shape[0]))
    R[0::2] = G.real.T
    R[1::2] = -G.imag.T
    return R
