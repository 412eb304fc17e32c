"""Whole-event extremes of a road of library features, batched over speeds: one march.

:class:`RoadEvent` stands in for :class:`dafgen.vehicle.event.WholeEvent` (same results, same
interface for what the responses use: ``extremes()``, ``after_terms()``, ``end_time()``,
``force(t)``) when the road's features are the same for every speed (a :class:`dafgen.Road`
traversed at many speeds) and every shape's Φ may be marched (generated modules with finite
slopes; see ``WholeEvent``). Conventions as in :mod:`dafgen.vehicle.event`: SI units; F is the
paper's Eq. (2) dynamic contact force, **positive when the tire unloads**; the wheel load is
static_load − F; times t [s] from t = 0 when the first contact is at road position 0.

Method (derivation in docs/whole_event.md, "A road at many speeds")
-------------------------------------------------------------------
In X = v·t (the first contact's road position) the event positions X_n = x0_f + l_i +
b_f ξ_bp are the same for every speed. The whole event is one sequence of segments
[X_n, X_n+1]; on each, the set of (feature, contact) pairs on a feature and their pieces
are fixed. With the level L_i under contact i left by the features it has passed (Σ a E)
and r_i the road under it, the modal state is carried as

    Ψ = q − Σ_i d2_i r_i + Σ_i D_i L_i = P + Σ_on a_f D_i Φ_f(γ_f, s),

P the exact contribution of the pairs already past (Σ a D (Φ(γ) + E) e^{λ(t − t_exit)}),
propagated segment to segment by one complex multiply per mode (and the new exits added),
never by quadrature. On a segment with pairs on, the samples are uniform in X (so in every
pair's s), the same s grid for every speed of a chunk (speeds sorted, chunks of similar
speed; the count is that of the chunk's slowest speed, at least WholeEvent's: 8 per period
of the fastest mode and 8 per segment), and each pair's Φ is marched as in
``dafgen.vehicle.event._phi_march``: Φ(s + δ) = e^{γδ}Φ(s) + γδ ∫₀¹ e^{γδ(1−x)} r̃(s + δx) dx by the
6-point Gauss–Legendre rule. The shape values at the nodes do not depend on the speed: one
evaluation per chunk and segment, the increments one product with the per-speed weights.
A pair's Φ starts at 0 at its entry and continues across the breakpoints of its shape.

**Error bound instead of spot checks** (:mod:`dafgen.road.road_march_checks`): where the
bound of a pair's marched Φ exceeds 1e-12 of its largest |Φ|, the general engine's check
decides, and a case that fails it is recomputed by :class:`WholeEvent`.
The marched Φ at an exit is replaced by ``phi`` (exact).

Extremes: the samples' local extremes, refined exactly, and the free-vibration stretches
(:mod:`dafgen.road.road_search`).
A contact that crosses the same s range on the same steps as one before it (the rear axle
after the front) takes that march as it is (Φ(γ, s) of a feature does not depend on the
contact).
"""

from __future__ import annotations

import math

import numpy as np

from dafgen.road.profile_event import _one_blas_thread
from dafgen.road.road_march_checks import _moment_bound, _poly_bound, _refuse_marched, spot_check
from dafgen.road.road_search import RoadSearch, _gl_weights, _rany
from dafgen.road.road_search import _stretch_bound as _stretch_bound  # (importable here)
from dafgen.vehicle.event import (
    _EDGE,
    _GL_X,
    _MARCH_TOL,
    _MIN_ON,
    _PER_PERIOD,
    WholeEvent,
    _second_derivative,
    _snap,
    empty_extremes,
)
from dafgen.vehicle.event_phi import check_phi_finite

__all__ = ["RoadEvent", "road_event_applies"]

_CHUNK_BYTES = 64 * 2 ** 20  # per chunk of speeds (kept Ψ and F at every sample)
_WASTE = 0.3  # a chunk of speeds shares its slowest speed's sample counts: ≤ 30 % extra (fewer,
# larger chunks: 4 instead of 5 on the benchmark road, 2.5 % faster than ≤ 10 %)
_MIN_CHUNK = 256  # … unless it is smaller than this
_EPS = np.finfo(float).eps
_DROP = 1e-14  # segments shorter than this × the last event position are merged


def road_event_applies(wf):
    """True when the general engine ``wf`` may be replaced by a RoadEvent.

    Parameters
    ----------
    wf : dafgen.vehicle.event.WholeEvent
        The general engine of the road.

    Returns
    -------
    bool
        More than one speed, features the same for every speed, every feature's Φ marched.
    """
    if wf.N < 2 or not wf.features:
        return False
    for f in wf.features:
        if not f["march"]:
            return False
        for k in ("x0", "a", "b"):
            x = f[k]
            if not np.all(x == x[0]):
                return False
    return True


class RoadEvent(RoadSearch, WholeEvent):
    """The whole event of one road at N speeds (module docstring); ``terms``, ``features``
    (dafgen.vehicle.event.Feature: x0 [m], scale a [m], width b [m], shape; the same for every
    speed), ``speed`` (N,) [m/s]. Everything but ``extremes()`` is WholeEvent's."""

    def __init__(self, terms, features, speed):
        super().__init__(terms, features, speed)
        if not road_event_applies(self):
            raise ValueError("RoadEvent: the features must be the same for every speed and "
                             "every shape's Φ marched (use WholeEvent)")
        self._build()

    @classmethod
    def from_whole(cls, w):
        """The RoadEvent of a WholeEvent (its per-feature data reused).

        Parameters
        ----------
        w : dafgen.vehicle.event.WholeEvent
            With ``road_event_applies(w)``.

        Returns
        -------
        RoadEvent
        """
        if not road_event_applies(w):
            raise ValueError("RoadEvent: the features must be the same for every speed and "
                             "every shape's Φ marched (use WholeEvent)")
        r = cls.__new__(cls)
        r.__dict__.update(w.__dict__)
        r._build()
        return r

    # ------------------------------------------------------------------ geometry
    def _build(self):
        T = self.terms
        m = T.l.size
        X = [np.zeros(1)]
        for f in self.features:
            x0, b = float(f["x0"][0]), float(f["b"][0])
            for i in range(m):
                X.append(x0 + T.l[i] + b * f["bp"])
        X = np.sort(np.concatenate(X))
        X_end = float(np.max([float(f["x0"][0]) + T.l[-1] + float(f["b"][0])
                              for f in self.features]))
        X = X[X <= X_end]
        keep = np.r_[True, np.diff(X) > _DROP * X_end]
        X = X[keep]
        X[-1] = X_end
        self._X = X
        segs = []
        for n in range(X.size - 1):
            Xa, Xb = X[n], X[n + 1]
            Xm = 0.5 * (Xa + Xb)
            pairs = []
            level = np.zeros(m)
            exits = []
            on_idx = -1
            for fi, f in enumerate(self.features):
                x0, a, b = float(f["x0"][0]), float(f["a"][0]), float(f["b"][0])
                bp = f["bp"]
                for i in range(m):
                    lead = x0 + T.l[i]
                    s_mid = (Xm - lead) / b
                    if 0.0 <= s_mid < 1.0:
                        piece = int(np.clip(np.searchsorted(bp, s_mid, side="right") - 1, 0,
                                            bp.size - 2))
                        lo, hi = float(bp[piece]), float(bp[piece + 1])
                        sa = float(_snap(np.array((Xa - lead) / b), lo, hi))
                        sb = float(_snap(np.array((Xb - lead) / b), lo, hi))
                        pairs.append(dict(f=fi, i=i, lo=lo, hi=hi, sa=sa, sb=sb, a=a, b=b,
                                          x_exit=lead + b))
                        on_idx = i if on_idx < 0 else min(on_idx, i)
                    elif s_mid >= 1.0:
                        level[i] += a * f["E"]
            segs.append(dict(Xa=Xa, Xb=Xb, pairs=pairs, level=level, exits=exits,
                             on=on_idx))
        # a pair exits at the end of its last segment (into the exact past part P)
        for n, sg in enumerate(segs):
            nxt = {(q["f"], q["i"]) for q in segs[n + 1]["pairs"]} if n + 1 < len(segs) else set()
            sg["exits"] = [(q["f"], q["i"], q["x_exit"]) for q in sg["pairs"]
                           if (q["f"], q["i"]) not in nxt]
        self._segs = segs
        # the last segment in which a (feature, s range) is crossed (by any contact)
        self._last_use = {(q["f"], q["sa"], q["sb"]): n for n, sg in enumerate(segs)
                          for q in sg["pairs"]}

    # ------------------------------------------------------------------ extremes
    def extremes(self, chunk_samples=None):
        """The whole-event extremes, by the march.

        Parameters
        ----------
        chunk_samples : optional
            Ignored (WholeEvent's argument; the march chunks by speed itself).

        Returns
        -------
        dict of numpy.ndarray
            As :meth:`WholeEvent.extremes` ((N, m) arrays).
        """
        del chunk_samples
        T = self.terms
        m = T.l.size
        N = self.N
        out = empty_extremes(N, m)
        h = 2 * np.pi / (_PER_PERIOD * np.max(np.abs(T.lam)))
        order = np.argsort(self.v, kind="stable")
        vs = self.v[order]
        # samples each speed needs (its own counts), sorted by speed: a chunk takes the count
        # of its slowest speed, so it grows while that wastes at most _WASTE of the samples
        # (or while it is smaller than _MIN_CHUNK), within _CHUNK_BYTES
        Lx = np.array([s["Xb"] - s["Xa"] for s in self._segs if s["pairs"]])
        need = np.sum(np.maximum(np.ceil(Lx[None, :] / (vs[:, None] * h)) + 1, _MIN_ON),
                      axis=1)  # (N,), decreasing
        per_case = need * (16 * T.lam.size + 8 * m) + 1
        csum = np.concatenate([[0.0], np.cumsum(need)])
        # a speed whose samples alone exceed _CHUNK_BYTES (very slow) goes to the general
        # engine, which splits a case's samples into bounded chunks
        start = int(np.searchsorted(-per_case, -_CHUNK_BYTES, side="left"))
        bad = [order[:start]]
        while start < N:
            k = np.arange(1, N - start + 1)
            fits = (k * need[start] <= (1.0 + _WASTE) * (csum[start + k] - csum[start])) | \
                (k <= _MIN_CHUNK)
            fits &= k * per_case[start] <= _CHUNK_BYTES
            size = max(1, int(np.argmin(fits)) if not fits.all() else k.size)
            stop = start + size
            cases = order[start:stop]
            with _one_blas_thread():
                bad.append(cases[self._chunk(cases, h, out)])
            start = stop
        bad = np.concatenate(bad) if bad else np.zeros(0, dtype=int)
        if bad.size:  # too slow, or the march's bound and check failed: the general engine
            feats = [type_feature(f, bad) for f in self.features]
            sub = WholeEvent(T, feats, self.v[bad])
            ex = sub.extremes()
            for k, val in ex.items():
                out[k][bad] = val
        return out

    def _chunk(self, cases, h, out):
        """March one chunk of speeds (sorted, similar); fills ``out``; returns the
        chunk-local indices of cases whose march bound or check failed."""
        T = self.terms
        lam = T.lam
        m, p = T.l.size, lam.size
        v = self.v[cases]
        Nc = v.size
        v_lo = float(np.min(v))
        Gs = self._Gs
        segs = self._segs
        # the sample layout: the on-segments' slots
        layout = []
        S = 0
        for n, sg in enumerate(segs):
            if sg["pairs"]:
                cnt = max(math.ceil((sg["Xb"] - sg["Xa"]) / (v_lo * h)) + 1, _MIN_ON)
                layout.append((n, S, cnt))
                S += cnt
        Psi = np.empty((S, Nc, p), dtype=complex)
        F = np.empty((S, Nc, m))
        dF = np.empty((S, Nc, m))
        damped = bool(np.any(T.C_int != 0))
        vm = np.repeat(v, m)  # the speed of every (case, output) column
        # Re((λΨ) Gᵀ) as a real product, laid out as self._Gs
        GL = T.G * lam[None, :]
        Gls = np.empty_like(Gs)
        Gls[0::2] = GL.real.T
        Gls[1::2] = -GL.imag.T
        first = np.zeros(S, dtype=bool)
        last = np.zeros(S, dtype=bool)
        slot_seg = np.empty(S, dtype=int)
        slot_j = np.empty(S, dtype=int)
        P = np.zeros((Nc, p), dtype=complex)
        phi_cur = {}  # (f, i) → (Φ (Nc, p), error bound (Nc, p), max|Φ| (Nc, p))
        bad = np.zeros(Nc, dtype=bool)
        free = []  # (segment, P at its start)
        seg_stats = []  # (first slot, count, max F, min F, margin) per on-segment
        r_slot = np.empty((S, m))  # road and dr/dX under every contact at every slot
        rp_slot = np.empty((S, m))
        wcache = {}  # step weights and their powers per (step length, count)
        march_cache = {}  # a pair's march per (feature, s range, steps) (_march_pair)
        ends = []  # exits of the current segment: (a D, phi − marched Φ)
        fixes = []  # spot-checked cases of the current segment: (cases, a D, exact − marched)
        lay = {n: (s0, cnt) for n, s0, cnt in layout}
        cnt_of = np.zeros(len(segs), dtype=int)
        for n_, _, c_ in layout:
            cnt_of[n_] = c_
        self._ctx = dict(cases=cases, v=v, Psi=Psi, slot_seg=slot_seg, slot_j=slot_j,
                         lay=lay, cnt_of=cnt_of)
        for n, sg in enumerate(segs):
            Lx = sg["Xb"] - sg["Xa"]
            Lt = Lx / v
            if not sg["pairs"]:
                free.append((n, P.copy()))
                P = P * np.exp(Lt[:, None] * lam)
                continue
            s0, cnt = lay[n]
            sl = slice(s0, s0 + cnt)
            first[s0] = True
            last[s0 + cnt - 1] = True
            slot_seg[sl] = n
            slot_j[sl] = np.arange(cnt)
            # step weights per (case, mode): shared by the segments of equal step length
            # (to 1e-13: the contacts of a vehicle crossing the same piece), rounding-level
            wkey = (float(f"{Lx / (cnt - 1):.13e}"), cnt)
            if wkey not in wcache:
                dt = Lt / (cnt - 1)
                z = dt[:, None] * lam  # (Nc, p) = γδ of every pair
                E, W = _gl_weights(z)  # e^{γδ}, (M, Nc, p)
                az_max = np.max(np.abs(z), axis=0)  # (p,)
                # the Gauss–Legendre weights as a real (M, Nc·p·2) matrix: inc = R @ Wr
                Wr = W.reshape(_GL_X.size, -1)
                Ep = np.empty((cnt - 1, Nc, p), dtype=complex)  # E^1 … E^(n−1)
                Ep[0] = E
                for j in range(1, cnt - 1):  # (~7 × faster than np.cumprod here)
                    np.multiply(Ep[j - 1], E, out=Ep[j])
                wcache[wkey] = (E, Wr.view(float), az_max, Ep)
            E, Wr, az_max, Ep = wcache[wkey]
            # Ψ = P + Σ_on a D Φ marched as a whole: Ψ_j = e^{γδ} Ψ_{j−1} + Σ a D inc_j; the
            # past part P (exact) and each pair's Φ at the segment's end from the powers
            # e^{jγδ}: Φ_end = E^{n−1} Φ_0 + Σ_j E^{n−1−j} inc_j (same recurrence, summed)
            Ys = Psi[sl]
            Ys[0] = P
            P = Ep[-1] * P  # the exact past part at the segment's end
            incY = None
            for pr in sg["pairs"]:
                key = (pr["f"], pr["i"])
                f = self.features[pr["f"]]
                # a D as a contiguous (Nc, p) block: products with (…, Nc, p) arrays then run
                # over whole rows (a (p,) factor broadcast along the last axis is ~4 × slower)
                coef = np.ascontiguousarray(np.broadcast_to(pr["a"] * T.D[:, pr["i"]], (Nc, p)))
                if key in phi_cur:
                    start = phi_cur.pop(key)
                elif pr["sa"] == 0.0:
                    start = None
                else:  # (not reached: a pair's segments follow one another from its entry)
                    ph0 = np.asarray(f["mod"].phi_partial(f["gamma"][cases],
                                                          np.full((Nc, 1), pr["sa"])), complex)
                    check_phi_finite(f["mod"], ph0, f["gamma"][cases], np.full(Nc, pr["sa"]))
                    start = (ph0, np.zeros((Nc, p)), np.abs(ph0))
                # Φ(γ, s) of a feature does not depend on the contact: a contact crossing the
                # same s range on the same sample grid (same steps, same start) as another
                # one before it (the axles of a vehicle) takes that march as it is
                mkey = (pr["f"], pr["sa"], pr["sb"])
                mc = march_cache.get(mkey)
                if mc is None or mc["start"] is not start or mc["wkey"] != wkey:
                    mc = self._march_pair(pr, f, cases, cnt, start, Ep, Wr, az_max, bad)
                    mc["wkey"] = wkey
                    march_cache[mkey] = mc
                if self._last_use[mkey] == n:  # no later pair can take it
                    del march_cache[mkey]
                inc = mc["inc"]
                if mc["fix"] is not None:
                    fixes.append((mc["fix"][0], coef, mc["fix"][1]))
                if start is not None:
                    Ys[0] += coef * start[0]
                if incY is None:
                    incY = inc * coef
                else:
                    incY += inc * coef
                if mc["exit"] is not None:
                    ends.append((coef, mc["exit"]))  # the exit sample takes phi exactly
                else:
                    phi_cur[key] = mc["end"]
            for j in range(1, cnt):
                np.multiply(Ys[j - 1], E, out=Ys[j])
                Ys[j] += incY[j - 1]
            for coef, fix in ends:
                Ys[-1] += coef * fix
            ends.clear()
            for acc, coef, fix in fixes:  # spot-checked cases: the exact Φ at the end
                Ys[-1, acc] += coef[acc] * fix
            fixes.clear()
            # F at the samples: q = Ψ − Σ D L + Σ d2 r; F = Re(q Gᵀ) − K r − C ṙ
            r, rp, bterm, (dA, dB, dC) = self._road(n, sg, cnt)  # (cnt, m) road terms
            r_slot[sl], rp_slot[sl] = r, rp
            Yf = Psi[sl].reshape(-1, p).view(float)
            Fc = (Yf @ Gs).reshape(cnt, Nc, m)
            Fc.reshape(cnt, -1)[...] += np.tile(bterm, (1, Nc))  # (whole rows, as coef)
            if damped:
                Fc -= v[None, :, None] * (rp @ T.C_int.T)[:, None, :]
            F[sl] = Fc
            # F′ at the samples (the brackets of the candidates)
            dFc = (Yf @ Gls).reshape(cnt, -1)
            dFc += np.tile(dA, (1, Nc))
            dFc += np.tile(dB, (1, Nc)) * vm
            if damped:
                dFc -= np.tile(dC, (1, Nc)) * (vm * vm)
            dF[sl] = dFc.reshape(cnt, Nc, m)
            # per segment (while in cache): extremes and the largest curvature margin, so the
            # candidate search can skip the (segment, case) blocks that cannot hold one
            d2 = np.abs(Fc[2:] - 2.0 * Fc[1:-1] + Fc[:-2])
            seg_stats.append((s0, cnt, Fc.max(axis=0), Fc.min(axis=0), 0.5 * d2.max(axis=0)))
            # exits at the segment's end: into the exact past part
            for fi, i, x_exit in sg["exits"]:
                f = self.features[fi]
                if sg["Xb"] - x_exit <= 0.0:  # (the usual case: e^0 = 1 exactly)
                    P = P + f["amp_after"][i][cases]
                    continue
                lag = (sg["Xb"] - x_exit) / v
                P = P + f["amp_after"][i][cases] * np.exp(lag[:, None] * lam)
        if not hasattr(self, "_P_end"):
            self._P_end = np.zeros((self.N, p), dtype=complex)
        self._P_end[cases] = P  # the exact state at the last exit (after_terms)
        self._ctx.update(first=first, last=last, F=F, dF=dF, r_slot=r_slot, rp_slot=rp_slot)
        self._search(cases, F, first, last, h, out, seg_stats)
        self._free(cases, free, out)
        del self._ctx
        return np.flatnonzero(bad)

    def _march_pair(self, pr, f, cases, cnt, start, Ep, Wr, az_max, bad):
        """One pair's Φ marched over one segment (speed-independent node values, the chunk's
        weights): its increments inc (cnt − 1, Nc, p) (without the factor a D), the state at
        the end (Φ, error bound, largest |Φ| so far), the spot-checked cases' corrections at
        the end and, at an exit, phi − the marched Φ(γ, 1). Marks in ``bad`` the cases whose
        bound and check both fail."""
        Nc, p = Ep.shape[1:]
        mod = f["mod"]
        R, mom = self._nodes(pr, cnt)
        if start is None:
            ph0 = np.zeros((Nc, p), dtype=complex)
            err0 = np.zeros((Nc, p))
            big0 = np.zeros((Nc, p))
        else:
            ph0, err0, big0 = start
        inc = (R @ Wr).view(complex).reshape(cnt - 1, Nc, p)  # steps 1 … n−1
        ph_end = Ep[-1] * ph0 + inc[-1]
        for j in range(cnt - 2):  # Σ_j E^{n−2−j} inc_j (a loop: ~2 × faster than einsum)
            ph_end += Ep[cnt - 3 - j] * inc[j]
        if not np.isfinite(np.sum(ph_end)):  # (a NaN or inf never reaches a force)
            _refuse_marched(mod, inc, ph0, Ep, f["gamma"][cases], pr, cnt)
        # scale of the tolerance: the largest |Φ| at the pair's segment ends so far
        # (a smaller scale than the largest over the passage: a stricter test)
        big = np.maximum(big0, np.maximum(np.abs(ph0), np.abs(ph_end)))
        # quadrature (moment bound) and rounding of the recurrence
        # (the bound grows with |z|: evaluated at the chunk's largest |z| per mode)
        err = (8 * cnt * _EPS) * big
        err += err0
        # (a (p,) row added as whole rows: a short broadcast axis is several times slower)
        err.reshape(-1)[...] += np.tile(az_max * _poly_bound(mom, az_max), Nc)
        exact = f["phi1"][cases] if pr["sb"] == 1.0 else None
        if exact is not None:
            big = np.maximum(big, np.abs(exact))
        fix = None
        sus = np.flatnonzero(_rany(err > _MARCH_TOL * big) & ~bad)
        if sus.size:
            # the bound (an upper bound, pessimistic for steep shapes such as the
            # gaussian) does not prove it: the general engine's own test on these
            # cases, the marched Φ at the middle and last sample against
            # phi_partial (phi at s = 1); passed, the end takes the exact value and
            # the error restarts from it; failed, the case goes to WholeEvent
            ok, ex_end = self._spot_check(mod, f, cases[sus], pr, cnt, ph0[sus],
                                          inc[:, sus], Ep[:, sus], ph_end[sus], big[sus],
                                          None if exact is None else exact[sus])
            bad[sus[~ok]] = True
            acc = sus[ok]
            fix = (acc, ex_end[ok] - ph_end[acc])
            ph_end[acc] = ex_end[ok]
            err[acc] = 0.0
        if exact is not None:
            err_end = np.abs(ph_end - exact)
            bad |= _rany((err > _MARCH_TOL * big) | (err_end > _MARCH_TOL * big))
            return dict(start=start, inc=inc, fix=fix, exit=exact - ph_end, end=None)
        bad |= _rany(err > _MARCH_TOL * big)
        return dict(start=start, inc=inc, fix=fix, exit=None, end=(ph_end, err, big))

    def after_terms(self, cases=None, t_start=None):
        """As :meth:`WholeEvent.after_terms`; after :meth:`extremes` the default call (every
        case, from T_end) takes the exact past part P at the last exit that the march carried
        (F(T_end + τ) = Re Σ G P e^{λτ} + offset, the offset from the final levels).

        Parameters
        ----------
        cases, t_start : optional
            As :meth:`WholeEvent.after_terms`.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            c (N, m, p) [N] complex and offset (N, m) [N].
        """
        if cases is not None or t_start is not None or not hasattr(self, "_P_end"):
            return super().after_terms(cases, t_start)
        T = self.terms
        level = np.zeros(T.l.size)
        for f in self.features:
            level += float(f["a"][0]) * f["E"]  # every contact has passed every feature
        q_inf = -(T.d1 @ level) / T.lam
        c = self._P_end[:, None, :] * T.G[None, :, :]
        off = np.broadcast_to((T.G @ q_inf).real - T.K_int @ level, (self.N, T.l.size))
        return c, off.copy()

    _spot_check = staticmethod(spot_check)  # (a class attribute: the tests spy on it)

    def _nodes(self, pr, cnt):
        """Shape values at the Gauss–Legendre nodes of a pair's steps (cnt − 1, M) and the
        moment data of the march's error bound (speed independent; cached)."""
        cache = self.__dict__.setdefault("_node_cache", {})
        key = (pr["f"], pr["sa"], pr["sb"], cnt)
        if key not in cache:
            mod = self.features[pr["f"]]["mod"]
            sj = np.linspace(pr["sa"], pr["sb"], cnt)
            delta = (pr["sb"] - pr["sa"]) / (cnt - 1)
            R = np.asarray(mod.shape(sj[:-1, None] + delta * _GL_X), dtype=float)
            cache[key] = (R, _moment_bound(mod, sj[:-1], delta, R))
        return cache[key]

    def _road(self, n, sg, cnt):
        """Road height r (cnt, m) [m] and dr/dX (cnt, m) under every contact at the
        segment's samples (slopes one-sided inside the segment's pieces), and the road's
        part of F there, Re((Σ d2 r − Σ D L) Gᵀ) − K r (cnt, m) (speed independent;
        cached per segment and count)."""
        cache = self.__dict__.setdefault("_road_cache", {})
        if (n, cnt) not in cache:
            T = self.terms
            r, rp, rpp = self._road_values(sg, cnt)
            base = -(T.D @ sg["level"]) + r @ T.d2.T  # (cnt, p)
            bterm = (base.astype(complex).view(float) @ self._Gs) - r @ T.K_int.T
            # F′ = Re((λΨ) Gᵀ) + A + v B − v² C (q′ = λq + d1 r + d2 ṙ, ṙ = v r_X, r̈ = v² r_XX)
            dterm = ((T.lam * base + r @ T.d1.T).astype(complex).view(float) @ self._Gs,
                     ((rp @ T.d2.T).astype(complex).view(float) @ self._Gs) - rp @ T.K_int.T,
                     rpp @ T.C_int.T)
            cache[(n, cnt)] = (r, rp, bterm, dterm)
        return cache[(n, cnt)]

    def _road_values(self, sg, cnt):
        """r (cnt, m) [m], dr/dX and d²r/dX² (C_int ≠ 0 only, else 0) at the samples."""
        m = self.terms.l.size
        damped = bool(np.any(self.terms.C_int != 0))
        r = np.tile(sg["level"], (cnt, 1))
        rp = np.zeros((cnt, m))
        rpp = np.zeros((cnt, m))
        for pr in sg["pairs"]:
            mod = self.features[pr["f"]]["mod"]
            sj = np.linspace(pr["sa"], pr["sb"], cnt)
            sj[0], sj[-1] = pr["sa"], pr["sb"]
            r[:, pr["i"]] += pr["a"] * np.asarray(mod.shape(sj), dtype=float)
            s_sl = np.where((sj >= pr["hi"]) & (pr["hi"] < 1.0), pr["hi"] - _EDGE, sj)
            rp[:, pr["i"]] += pr["a"] / pr["b"] * np.asarray(mod.slope(s_sl), dtype=float)
            if damped:
                rpp[:, pr["i"]] += pr["a"] / (pr["b"] * pr["b"]) * _second_derivative(
                    mod, np.clip(sj, pr["lo"], pr["hi"]), pr["lo"], pr["hi"])
        return r, rp, rpp

    # ------------------------------------------------------------------ carried values
    def _pair_table(self):
        """The (segment, pair) entries as arrays (built once): per entry e its segment,
        feature, contact, s range and piece, a, b; per segment its first entry and count;
        the level under every contact per segment (nseg, m)."""
        if getattr(self, "_ptab", None) is None:
            rows = [(n, q["f"], q["i"], q["sa"], q["sb"], q["lo"], q["hi"], q["a"], q["b"])
                    for n, sg in enumerate(self._segs) for q in sg["pairs"]]
            cols = list(zip(*rows)) if rows else [()] * 9
            names = ("seg", "f", "i", "sa", "sb", "lo", "hi", "a", "b")
            t = {k: np.array(c, dtype=int if k in ("seg", "f", "i") else float)
                 for k, c in zip(names, cols)}
            ns = len(self._segs)
            t["ne"] = np.bincount(t["seg"], minlength=ns)
            t["e0"] = np.r_[0, np.cumsum(t["ne"])[:-1]]
            t["level"] = np.array([sg["level"] for sg in self._segs])
            self._ptab = t
        return self._ptab

def _rsum(x):
    """x.sum(axis=1) for a short second axis, column by column (as _rany), in column order."""
    out = x[:, 0].copy()
    for k in range(1, x.shape[1]):
        out += x[:, k]
    return out


def _scatter_add(out, rows, vals):
    """out[rows] += vals, rows possibly repeated (two pairs of one feature in a segment)."""
    if np.unique(rows).size == rows.size:
        out[rows] += vals
    else:
        np.add.at(out, rows, vals)


def type_feature(f, rows):
    """The Feature of an engine feature dict, restricted to some cases.

    Parameters
    ----------
    f : dict
        A ``WholeEvent.features`` entry.
    rows : numpy.ndarray
        Case indices.

    Returns
    -------
    dafgen.vehicle.event.Feature
    """
    from dafgen.vehicle.event import Feature

    return Feature(f["x0"][rows], f["a"][rows], f["b"][rows], f["mod"])
