"""Φ of a piecewise-polynomial r̃ on [0, 1], exactly, segment by segment: :class:`Pieces`.

A sampled profile (:mod:`dafgen.road.piecewise`) is, on ξ ∈ [0, 1], the interpolant with
nodes ξ_0 = 0 < ξ_1 < … < ξ_N = 1 and on segment k (h_k = ξ_{k+1} − ξ_k, t = (ξ − ξ_k)/h_k)

    r̃ = y_k + Δy_k t            (piecewise linear: the samples)
    r̃ = y_k + Δy_k t + q_k t²   (piecewise quadratic: a moving average, a tire footprint).

Closed form per segment
-----------------------
With u = ξ_{k+1} − ξ and z = γ h_k,

    γ ∫_{ξ_k}^{ξ_{k+1}} e^{γ(ξ_{k+1}−ξ)} r̃(ξ) dξ = T_k(γ)
                                   = z [y_k φ₁(z) + Δy_k φ₂(z)] (+ 2 z φ₃(z) q_k),

with the exponential-integrator functions of :mod:`dafgen.road.phi_functions` (Taylor series
near 0, where the quotients cancel; ``expm1`` beyond). So the node values obey the exact
recursion

    Φ(γ, ξ_{k+1}) = e^{γ h_k} Φ(γ, ξ_k) + T_k(γ),     Φ(γ, 0) = 0,

and inside a segment Φ(γ, ξ_k + δ) = e^{γδ} Φ(γ, ξ_k) + γδ [y_k φ₁(γδ) + (r̃(ξ_k + δ) − y_k)
φ₂(γδ)] (+ the quadratic term). Each segment's removable point (γ h_k → 0) is handled inside
φ₁, φ₂; nothing divides by γ. e^{γh} is applied as 1 + expm1(γh), so that its rounding is
relative to γh. A sweep over the samples costs O(N) per γ (vectorised over all γ at once,
then a gather for the requested s), so ``phi_partial`` with γ shaped (N_v, 1, p) against s
shaped (N_v, K, 1) costs O(N_v·p·(N + K)). Equally spaced nodes use one step constant for
every segment, and up to ``_BLOCKED_MAX`` γ values a blocked evaluation (cumulative sums of
rescaled terms, growth ≤ e per block).

Accuracy guarantee
------------------
For Re γ ≤ 0 every factor |e^{γh}| ≤ 1, so the sweep never amplifies an earlier rounding
error. Writing A(γ, s) = Σ_k |T_k(γ)|·|e^{γ(s − ξ_{k+1})}| over the segments before s (the
sum of the absolute segment contributions, a partial segment included), the computed value
satisfies |Φ̂ − Φ| ≤ c·n·ε·A in the worst case, n = number of segments swept (the classic
bound for recursive summation; rounding errors add like a random walk in practice).
A(γ, s) ≤ |γ|·s·max|r̃| for Re γ ≤ 0, and for a profile that does not change sign (a pothole
on a level road) A = |Φ| at γ = 0⁻, i.e. the result is then relatively accurate for small
|γ|. Cancellation between segments can only come from the data (a profile with both signs,
or large |γ| on the imaginary axis); the error is then small relative to A, not to |Φ|.
Measured (tests/test_profile.py, mpmath at 40–60 digits): ≤ 1.9 ε·A with 10⁴ segments,
equally or unequally spaced; the tests assert ≤ 16 ε·A.

Right half-plane and non-finite values
--------------------------------------
Re γ > 0 does not occur for a stable vehicle (Re λ < 0, so γ = λb/v is in the open left
half-plane). It is accepted while the result is finite: the recursion is still exact, the
factor e^{γh} > 1 grows the terms and their rounding errors alike (the bound relative to A
still holds). Where e^{Re γ·s} overflows (Re γ·s beyond ~709) the value is not representable:
``phi``, ``phi_partial`` and ``phi_nodes`` then raise :class:`NonFiniteDAF` (a ValueError)
naming the profile, the first such γ and s; no NaN or inf is ever returned. A NaN or inf γ
is refused the same way.
"""

from __future__ import annotations

import numpy as np

from dafgen.road.phi_functions import z_phi2, z_phi3

__all__ = ["Pieces", "NonFiniteDAF"]

_SWEEP_BLOCK = 8192  # γ values per sweep block (temporaries stay in cache)
_BLOCKED_MAX = 1024  # up to this many γ, blocks beat the per-sample sweep (fewer loops)
_TABLE_LIMIT = 1 << 21  # node-table entries (32 MB) below which phi_partial tabulates


class NonFiniteDAF(ValueError):
    """Φ(γ, s) of a feature is NaN or inf: raised instead of returning the value.

    The message is one line naming the feature, the first offending γ and s, and why (an
    overflow of e^{Re γ·s}, or a non-finite γ).
    """


def _distinct_rows(g):
    """(distinct γ values flat, index array of g's shape into them).

    Consecutive equal rows along the last axis are merged: the engine passes γ of shape
    (S, p) with the same row repeated for every sample of one case, so the sweep then runs
    over the cases' γ only.
    """
    if g.ndim < 2 or g.shape[0] < 2 or g.size == 0:
        return g.ravel(), np.arange(g.size).reshape(g.shape)
    p = g.shape[-1]
    rows = g.reshape(-1, p)
    new = np.empty(rows.shape[0], dtype=bool)
    new[0] = True
    np.any(rows[1:] != rows[:-1], axis=1, out=new[1:])
    if new.all():
        return g.ravel(), np.arange(g.size).reshape(g.shape)
    inv = np.cumsum(new) - 1
    distinct = rows[new].ravel()
    idx = (inv[:, None] * p + np.arange(p)[None, :]).reshape(g.shape)
    return distinct, idx


class Pieces:
    """The pieces of a piecewise-polynomial r̃ on [0, 1] and their exact Φ (module docstring).

    Parameters
    ----------
    xi : numpy.ndarray
        Nodes ξ_0 = 0 < … < ξ_N = 1, shape (N + 1,).
    y : numpy.ndarray
        r̃(ξ_k), shape (N + 1,), y[0] = 0.
    dy : numpy.ndarray
        Δy_k, the linear coefficient of each segment, shape (N,).
    q : numpy.ndarray or None
        q_k, the quadratic coefficient of each segment (None: piecewise linear).
    uniform : bool
        True when the nodes are equally spaced, ξ_k = k/N (one step constant).
    label : str
        How messages name the feature (e.g. "profile 'joint'").
    h : numpy.ndarray, optional
        np.diff(xi), if the caller has it already.
    """

    def __init__(self, xi, y, dy, q, uniform, label="profile", h=None):
        self.xi = xi
        self.h = np.diff(xi) if h is None else h
        self.y = y
        self.dy = dy
        self.q = q
        self.n = xi.size - 1
        self.uniform = bool(uniform)
        self.label = label
        self.h.setflags(write=False)

    # ------------------------------------------------------------------ checks
    def _check_gamma(self, g):
        if not np.all(np.isfinite(g)):
            bad = g.ravel()[np.flatnonzero(~np.isfinite(g.ravel()))[0]]
            raise NonFiniteDAF(f"{self.label}: gamma contains NaN or inf (γ = "
                               f"{complex(bad)!r}); Φ is defined for finite complex γ")

    def _check_result(self, out, g, s):
        """Raise NonFiniteDAF naming the first non-finite value's γ and s (never return it)."""
        if np.all(np.isfinite(out)):
            return
        k = int(np.flatnonzero(~np.isfinite(out.ravel()))[0])
        gg = complex(np.broadcast_to(g, out.shape).ravel()[k])
        ss = float(np.broadcast_to(s, out.shape).ravel()[k])
        raise NonFiniteDAF(
            f"{self.label}: Φ(γ, s) is {complex(out.ravel()[k])!r} at γ = {gg!r}, s = {ss!r}: "
            f"e^(Re γ·s) = e^{gg.real * ss:.4g} overflows (a stable vehicle has Re γ < 0)")

    # ------------------------------------------------------------------ the sweep
    def _steps(self, h, g):
        """Per-γ step constants for a segment of length h: E = e^{γh} − 1 (= γh φ₁(γh),
        by expm1, relatively accurate also for tiny γh) and c₂ = γh φ₂(γh)."""
        zz = g * h
        with np.errstate(over="ignore", invalid="ignore"):
            E = np.expm1(zz)
        c2 = z_phi2(zz, E)
        if self.q is None:
            return E, c2, None
        return E, c2, z_phi3(zz, c2)

    def _sweep(self, g, collect=None):
        """Node values Φ(γ, ξ_k) by the exact recursion, γ flat (G,).

        Φ_{k+1} = Φ_k + [E_k (Φ_k + y_k) + c₂ Δy_k] with E_k = expm1(γh_k): the factor e^{γh}
        is applied as 1 + E so that its rounding is relative to γh (a rounded e^{γh} itself
        would act like a perturbation of γh by ε, coherent over all N steps, which matters
        when |γh| ≪ 1). ``collect`` = None: return Φ(γ, ξ_N) (G,). Else a
        callable(k, phi_k) invoked at every node k = 0 … kmax (phi_k is the live (G,)
        array: copy what you keep); the sweep stops after the callable returns True.
        """
        y, dy, q = self.y, self.dy, self.q
        phi = np.zeros(g.shape, dtype=complex)
        tmp = np.empty_like(phi)
        tmp2 = np.empty_like(phi)
        if self.uniform:
            E, c2, c3 = self._steps(self.h[0], g)
        with np.errstate(over="ignore", invalid="ignore"):
            for k in range(self.n):
                if collect is not None and collect(k, phi):
                    return phi
                if not self.uniform:
                    E, c2, c3 = self._steps(self.h[k], g)
                if y[k] != 0.0:
                    np.add(phi, y[k], out=tmp)
                    tmp *= E
                else:
                    np.multiply(phi, E, out=tmp)
                if dy[k] != 0.0:
                    np.multiply(c2, dy[k], out=tmp2)
                    tmp += tmp2
                if q is not None and q[k] != 0.0:
                    np.multiply(c3, q[k], out=tmp2)
                    tmp += tmp2
                phi += tmp
        if collect is not None:
            collect(self.n, phi)
        return phi

    def _block(self, zz):
        """Block length B for the blocked uniform evaluation: |e^{−γhB}| ≤ e (so the
        rescaled terms grow by at most e within a block); 0 when blocks would be too short
        to pay (then the plain sweep runs)."""
        worst = float(np.max(-zz.real)) if zz.size else 0.0
        B = self.n if worst <= 1.0 / self.n else int(1.0 / worst)
        return min(B, self.n) if B >= 8 else 0

    def _uniform_parts(self, g, B):
        zz = g * self.h[0]
        E, c2, c3 = self._steps(self.h[0], g)
        jj = np.arange(1, B + 1)
        with np.errstate(over="ignore", invalid="ignore"):
            Q = np.expm1(zz[:, None] * jj)  # a^j − 1, j = 1 … B
            Pinv = np.exp(-zz[:, None] * jj)  # a^{−j}
        return E, c2, c3, Q, Pinv

    def _terms(self, E, c2, c3, k0, bb):
        """Segment terms T_k, k = k0 … k0 + bb − 1, for every γ: shape (G, bb)."""
        y, dy, q = self.y, self.dy, self.q
        T = E[:, None] * y[None, k0:k0 + bb] + c2[:, None] * dy[None, k0:k0 + bb]
        if q is not None:
            T += c3[:, None] * q[None, k0:k0 + bb]
        return T

    def _uniform_table(self, g, kmax, B):
        """Node values Φ(γ, ξ_k), k = 0 … kmax, shape (G, kmax + 1), equal spacing.

        In blocks of B nodes from k0: Φ_{k0+i} = a^i [Φ_{k0} + Σ_{j<i} a^{−(j+1)} T_{k0+j}],
        a = e^{γh}; the bracket is a cumulative sum (terms grow by ≤ e, B from ``_block``)
        and a^i is applied as W + (a^i − 1)W with a^i − 1 by expm1 (no rounding of a is
        repeated from block to block). Same closed form per segment as ``_sweep``.
        """
        E, c2, c3, Q, Pinv = self._uniform_parts(g, B)
        table = np.empty((g.size, kmax + 1), dtype=complex)
        table[:, 0] = 0.0
        phi0 = np.zeros(g.size, dtype=complex)
        for k0 in range(0, kmax, B):
            bb = min(B, kmax - k0)
            T = self._terms(E, c2, c3, k0, bb)
            T *= Pinv[:, :bb]
            W = np.cumsum(T, axis=1)
            W += phi0[:, None]
            blk = table[:, k0 + 1:k0 + bb + 1]
            np.multiply(Q[:, :bb], W, out=blk)
            blk += W
            phi0 = blk[:, -1]
        return table

    def _uniform_full(self, g, B):
        """Φ(γ) = Φ(γ, ξ_N) for equal spacing: block sums by pairwise summation, then the
        carry over the N/B blocks (as ``_uniform_table``, without storing the nodes)."""
        E, c2, c3, Q, Pinv = self._uniform_parts(g, B)
        n = self.n
        phi0 = np.zeros(g.size, dtype=complex)
        for k0 in range(0, n, B):
            bb = min(B, n - k0)
            T = self._terms(E, c2, c3, k0, bb)
            T *= Pinv[:, :bb]
            W = phi0 + np.sum(T, axis=1)
            phi0 = W + Q[:, bb - 1] * W
        return phi0

    def _nodes(self, g, kmax):
        """(G, kmax + 1) node table: blocked when equally spaced, else the sweep."""
        B = self._block(g * self.h[0]) if self.uniform and g.size <= _BLOCKED_MAX else 0
        if B:
            return self._uniform_table(g, kmax, B)
        table = np.empty((g.size, kmax + 1), dtype=complex)

        def fill(k, phi):
            table[:, k] = phi
            return k >= kmax

        self._sweep(g, collect=fill)
        return table

    # ------------------------------------------------------------------ Φ
    def phi(self, gamma):
        """Φ(γ) = γ ∫₀¹ e^{γ(1−ξ)} r̃(ξ) dξ (paper Eq. 13), exactly for the pieces.

        Parameters
        ----------
        gamma : array_like of complex
            γ = λb/v, any shape, finite.

        Returns
        -------
        complex or numpy.ndarray
            Φ(γ), gamma's shape (a scalar for a scalar γ).

        Raises
        ------
        NonFiniteDAF
            γ is NaN or inf, or Φ overflows (module docstring).
        """
        g = np.asarray(gamma, dtype=complex)
        self._check_gamma(g)
        flat = g.ravel()
        out = np.empty(flat.shape, dtype=complex)
        step = _SWEEP_BLOCK
        with np.errstate(over="ignore", invalid="ignore"):
            for s0 in range(0, flat.size, step):
                blk = flat[s0:s0 + step]
                B = self._block(blk * self.h[0]) if self.uniform and \
                    blk.size <= _BLOCKED_MAX else 0
                out[s0:s0 + step] = self._uniform_full(blk, B) if B else self._sweep(blk)
        out = out.reshape(g.shape)
        self._check_result(out, g, 1.0)
        return out[()] if out.ndim == 0 else out

    def phi_nodes(self, gamma):
        """Φ(γ, ξ_k) at every node k = 0 … N.

        Parameters
        ----------
        gamma : array_like of complex
            Any shape, finite.

        Returns
        -------
        numpy.ndarray
            Complex, shape gamma.shape + (N + 1,).

        Raises
        ------
        NonFiniteDAF
            γ is NaN or inf, or a node value overflows.
        """
        g = np.asarray(gamma, dtype=complex)
        self._check_gamma(g)
        flat = g.ravel()
        out = np.empty((flat.size, self.n + 1), dtype=complex)
        step = max(1, min(_SWEEP_BLOCK, _TABLE_LIMIT // (self.n + 1)))
        with np.errstate(over="ignore", invalid="ignore"):
            for s0 in range(0, flat.size, step):
                out[s0:s0 + step] = self._nodes(flat[s0:s0 + step], self.n)
        out = out.reshape(g.shape + (self.n + 1,))
        self._check_result(out, g[..., None], self.xi)
        return out

    def phi_partial(self, gamma, s):
        """Φ(γ, s) = γ ∫₀^s e^{γ(s−ξ)} r̃(ξ) dξ, exactly for the pieces.

        Node values by one sweep over the nodes up to max(s), vectorised over the distinct
        γ values, then the partial segment in closed form. Φ(γ, 0) = 0 and Φ(γ, 1) =
        phi(γ) exactly.

        Parameters
        ----------
        gamma : array_like of complex
            Finite, broadcast against ``s``.
        s : array_like of float
            Fractions of the feature crossed, in [0, 1].

        Returns
        -------
        complex or numpy.ndarray
            Φ(γ, s), complex, the broadcast shape.

        Raises
        ------
        NonFiniteDAF
            γ is NaN or inf, or Φ overflows (module docstring).
        ValueError
            An s outside [0, 1] (or NaN).
        """
        g = np.asarray(gamma, dtype=complex)
        s = np.asarray(s, dtype=float)
        self._check_gamma(g)
        if not np.all((s >= 0.0) & (s <= 1.0)):  # also catches NaN
            bad = s[~((s >= 0.0) & (s <= 1.0))].ravel()[0]
            raise ValueError(f"s must be in [0, 1] (fraction of the profile crossed); got "
                             f"{bad!r}")
        out_shape = np.broadcast_shapes(g.shape, s.shape)
        if s.ndim == 0 and float(s) == 1.0:
            return np.broadcast_to(self.phi(g), out_shape).copy()[()]
        gflat, gmap = _distinct_rows(g)
        gidx = np.broadcast_to(gmap, out_shape).ravel()
        sflat = np.broadcast_to(s, out_shape).ravel()
        seg = np.searchsorted(self.xi, sflat, side="right") - 1  # ξ_seg ≤ s, seg ∈ [0, N]
        np.clip(seg, 0, self.n, out=seg)
        with np.errstate(over="ignore", invalid="ignore"):
            node = self._gather_nodes(gflat, gidx, seg)
            delta = sflat - self.xi[seg]
            hseg = np.append(self.h, 1.0)[seg]
            tfrac = delta / hseg  # fraction of segment seg crossed
            mdelta = np.append(self.dy, 0.0)[seg] * tfrac  # linear part of r̃(s) − y_seg
            zd = gflat[gidx] * delta
            # e^{zd}Φ_k + zd[y_k φ₁(zd) + (d1 t) φ₂(zd) + 2 (q t²) φ₃(zd)]
            #   = Φ_k + E(Φ_k + y_k) + (d1 t)·zd φ₂(zd) + (q t²)·2 zd φ₃(zd), E = expm1(zd)
            E = np.expm1(zd)
            out = node + E * (node + self.y[seg])
            zp2 = z_phi2(zd, E)
            out += mdelta * zp2
            if self.q is not None:
                qt = np.append(self.q, 0.0)[seg] * tfrac * tfrac
                out += qt * z_phi3(zd, zp2)
        out = out.reshape(out_shape)
        self._check_result(out, g, s)
        return out[()] if out.ndim == 0 else out

    def _gather_nodes(self, gflat, gidx, seg):
        """Φ(γ_gidx, ξ_seg) for flat index arrays gidx, seg.

        Few distinct γ (the engine's pattern: many s per case): one sweep fills a table
        (nodes × γ) and a fancy index reads it. Many γ: per block of γ, the requests are
        sorted by node and collected during the sweep (memory O(M + G)).
        """
        M = seg.size
        node = np.zeros(M, dtype=complex)
        if M == 0:
            return node
        G = gflat.size
        kmax = int(seg.max())
        if G * (kmax + 1) <= _TABLE_LIMIT:
            return self._nodes(gflat, kmax)[gidx, seg]
        for g0 in range(0, G, _SWEEP_BLOCK):
            g1 = min(G, g0 + _SWEEP_BLOCK)
            if G > _SWEEP_BLOCK:
                sel = np.flatnonzero((gidx >= g0) & (gidx < g1))
            else:
                sel = np.arange(M)
            if sel.size == 0:
                continue
            sg = seg[sel]
            order = np.argsort(sg, kind="stable")
            sorted_seg = sg[order]
            kmax = int(sorted_seg[-1])
            bounds = np.searchsorted(sorted_seg, np.arange(kmax + 2))
            targets = sel[order]
            local = gidx[targets] - g0

            def keep(k, phi, bounds=bounds, targets=targets, local=local, kmax=kmax):
                lo, hi = bounds[k], bounds[k + 1]
                if hi > lo:
                    node[targets[lo:hi]] = phi[local[lo:hi]]
                return k >= kmax

            self._sweep(gflat[g0:g1], collect=keep)
        return node
