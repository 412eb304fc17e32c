"""Whole-event tire forces: before, during and after the passage of every contact.

The derivation is in ``docs/whole_event.md``. Conventions (SI units throughout):

* F is the paper's Eq. (2) dynamic contact force, F = K_int(S z − r) + C_int(S ż − ṙ) [N],
  **positive when the tire unloads** (z above r); the wheel load is static_load − F
  (positive pressing on the road).
* Times t [s] are measured from the moment the first contact is at road position x = 0,
  the start of a pothole placed at x0 = 0 (for ``vehicle.pothole`` this is the moment the
  first contact enters the pothole). The after-T_p harmonics of
  :class:`dafgen.vehicle.response.PotholeResponse` use t − T_p instead.

A road is a list of *features* (start x0 [m], scale a [m], width b [m], shape module with
``phi``, ``phi_partial``, ``shape``, ``slope``, ``BREAKPOINTS``, ``END_LEVEL``): road
r(x) = Σ a·r̃((x − x0)/b). Contact i reaches position x at time (x + l_i)/v. The system is
linear, so the force is a sum of one contribution per (feature, contact) pair
(:func:`_pair_terms`, the only place the formulas live). With s = (v t − x0 − l_i)/b and
γ_k = λ_k b/v, the pair's modal coordinate and direct term are

* before (s < 0): 0;
* on the feature (0 ≤ s ≤ 1): q_k = a [D_{k,i} Φ(γ_k, s) + d2_{k,i} r̃(s)],
  direct −a K_int[:, i] r̃(s) − a (v/b) C_int[:, i] r̃′(s);
* after (s > 1, E = r̃(1) = END_LEVEL, Δ = t − (x0 + l_i + b)/v):
  q_k = a [D_{k,i} (Φ(γ_k) + E) e^{λ_k Δ} − d1_{k,i} E/λ_k], direct −a K_int[:, i] E,

and F = Re Σ_k G_k q_k + Σ direct. Here d1 = ψ*B1, d2 = ψ*B2 (rows over contacts) and
D = d1/λ + d2 (Section 4.3).

The force is smooth between the event times (x0 + l_i + b ξ_bp)/v over every pair and every
breakpoint ξ_bp of the shape; r̃′ may jump there, and so may F (the C_int ṙ term). Extremes
are suprema: both one-sided limits count. They are found by sampling every smooth segment
(at most h = 2π/(8 max|λ|) apart, at least 8 samples on a segment where a contact is on a
feature), then refining every sampled local extremum that is within a curvature margin of
the best sample: F′ at the candidate and its neighbours comes from the Φ values kept from
the sampling pass (the ODE form q′ = λq + a[d1 r̃ + d2 (v/b) r̃′], i.e. ∂Φ/∂s = γ(Φ + r̃)),
the bracket where F′ changes sign is solved from the maximum of the cubic Hermite
interpolant of the end data, then secant steps, each iterate giving F and F′ from one Φ
evaluation. On the samples Φ is MARCHED along each segment (:func:`_phi_march`: exact
propagator e^{γδ} and Gauss–Legendre increments, checked against ``phi_partial`` at the
segment's middle and end, ``phi_partial`` everywhere if the check fails), and a refinement
iterate carries Φ from its bracket's sample (:func:`_phi_near`); shapes with an unbounded
slope at a breakpoint and profiles take ``phi_partial`` (one call per feature for all
contacts, samples of several axles at the same s sharing one evaluation). When every
feature is a profile (linear pieces, or quadratic for a moving average), each segment is
first bounded from its two end values by the chord bound with a rigorous |F″| bound (for
linear pieces Σ_k |G_ok||q_k″(t_a)|, since q‴ = λq″ there), and only segments that can
beat the best end value are sampled densely (:meth:`WholeEvent._can_beat`). Stretches with
no contact on a feature (between passages; after the last exit) are sums of harmonics,
searched by :func:`dafgen.vehicle.harmonics.signed_extremes` after the on-feature segments, with
their extremes as floors (only a better value has to be found).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Feature", "ModalTerms", "WholeEvent", "check_event_shape"]

_PER_PERIOD = 8  # samples per period of the fastest mode (on a feature)
_MIN_ON = 8  # samples on a segment where a contact is on a feature
_EDGE = 1e-15  # slope is evaluated this far inside a piece (one-sided limits)
_ROOT_STEPS = 40
# Gauss–Legendre rule on [0, 1] for the increments of the marched Φ (see _phi_march)
_GL_M = 6
_GL_X, _GL_W = np.polynomial.legendre.leggauss(_GL_M)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W
_GL_1X = 1.0 - _GL_X
_MARCH_TOL = 1e-12  # marched Φ against phi_partial at a segment's middle and end
_NEED = ("phi", "phi_partial", "shape", "slope")


def empty_extremes(N, m):
    """The dict of extremes that the engines fill ((N, m) arrays): window_max/min and
    passage_max/min at ∓inf with their times _t (0) and window_max_on/min_on (−1)."""
    out = {}
    for k in ("window_max", "window_min", "passage_max", "passage_min"):
        out[k] = np.full((N, m), -np.inf if k.endswith("max") else np.inf)
        out[k + "_t"] = np.zeros((N, m))
    out["window_max_on"] = np.full((N, m), -1)
    out["window_min_on"] = np.full((N, m), -1)
    return out


def check_event_shape(shape):
    """The shape module, if it has what the whole-event engine needs; ValueError if not."""
    missing = [a for a in _NEED if not callable(getattr(shape, a, None))]
    missing += [a for a in ("BREAKPOINTS", "END_LEVEL") if not hasattr(shape, a)]
    if missing:
        raise ValueError(
            f"whole-event forces need a shape module with phi_partial, BREAKPOINTS and "
            f"END_LEVEL; {getattr(shape, '__name__', shape)!r} lacks {', '.join(missing)}: "
            "regenerate the package with this dafgen (`dafgen generate`)")
    bp = np.asarray(shape.BREAKPOINTS, dtype=float)
    if bp.ndim != 1 or bp.size < 2 or bp[0] != 0.0 or bp[-1] != 1.0 or np.any(np.diff(bp) <= 0):
        raise ValueError(f"shape {getattr(shape, '__name__', shape)!r}: BREAKPOINTS must be "
                         f"increasing from 0.0 to 1.0; got {tuple(bp)}")
    return shape


class Feature(NamedTuple):
    """One road feature: r(x) = scale·r̃((x − x0)/width) for x in [x0, x0 + width]."""

    x0: np.ndarray
    """Start position [m] (≥ 0; time 0 is the first contact at x = 0)."""
    scale: np.ndarray
    """a [m]: the road is a·r̃ (a = −depth for a pothole of positive depth)."""
    width: np.ndarray
    """b [m] > 0."""
    shape: object
    """Shape module (phi, phi_partial, shape, slope, BREAKPOINTS, END_LEVEL)."""


class ModalTerms(NamedTuple):
    """What the engine needs of a vehicle (per eigenvector k, contact i, output contact o)."""

    lam: np.ndarray  # (p,) λ_k [rad/s]
    G: np.ndarray  # (m, p)  Eq. (27)
    D: np.ndarray  # (p, m)  d1/λ + d2
    d2: np.ndarray  # (p, m)  ψ*B2
    d1: np.ndarray  # (p, m)  ψ*B1
    K_int: np.ndarray  # (m, m)
    C_int: np.ndarray  # (m, m)
    l: np.ndarray  # noqa: E741  (m,) axle positions l_i [m]


class WholeEvent:
    """Forces over the whole event for N flat cases (speed (N,), features of (N,) arrays).

    ``force(t)``: t (N, T) from time 0 → (N, T, m). ``extremes()``: a dict of arrays (N, m)
    (see :meth:`extremes`).
    """

    def __init__(self, terms: ModalTerms, features, speed):
        self.terms = terms
        self.v = np.asarray(speed, dtype=float)
        N = self.v.shape[0]
        self.features = []
        for f in features:
            x0 = np.broadcast_to(np.asarray(f.x0, dtype=float), (N,))
            a = np.broadcast_to(np.asarray(f.scale, dtype=float), (N,))
            b = np.broadcast_to(np.asarray(f.width, dtype=float), (N,))
            mod = check_event_shape(f.shape)
            gamma = terms.lam[None, :] * (b / self.v)[:, None]  # (N, p)
            E = float(mod.END_LEVEL)
            phi1 = np.asarray(mod.phi(gamma), dtype=complex).reshape(N, -1)
            amp_after = [a[:, None] * terms.D[:, i] * (phi1 + E) for i in range(terms.l.size)]
            bp = np.asarray(mod.BREAKPOINTS, dtype=float)
            with np.errstate(all="ignore"):
                edge_slopes = np.asarray(mod.slope(bp), dtype=float)
            if not np.all(np.isfinite(edge_slopes)) and np.any(terms.C_int != 0):
                bad = bp[~np.isfinite(edge_slopes)]
                raise ValueError(
                    f"shape {getattr(mod, 'NAME', mod.__name__)!r} has an unbounded slope at "
                    f"ξ = {', '.join(f'{x:g}' for x in bad)} and the vehicle has tire damping "
                    "(C_int ≠ 0): with a point contact C_int·ṙ, and so the force, is unbounded "
                    "there; use a shape with finite slopes or a vehicle without tire damping")
            damped = [bool(np.any(terms.C_int[:, i] != 0)) for i in range(terms.l.size)]
            # Φ may be marched along a segment (_phi_march) where the shape is smooth inside
            # every piece up to its ends and cheap to evaluate (6 shape values per sample
            # replace one phi_partial value per sample and mode): generated modules (the
            # one-expression shape, EXPRESSION), not a profile (its own cheap Φ), not a
            # shape whose slope is unbounded at a breakpoint (√ at the ends of the circular
            # arc), not a derived module such as a moving average (dafgen.road.footprint: every
            # shape value is itself a quadrature, 16 µs). A module may say EVENT_MARCH =
            # True/False itself.
            march = getattr(mod, "EVENT_MARCH", None)
            if march is None:
                march = hasattr(mod, "EXPRESSION") and not hasattr(mod, "phi_nodes")
            march = bool(march) and bool(np.all(np.isfinite(edge_slopes)))
            self.features.append(dict(x0=x0, a=a, b=b, mod=mod, gamma=gamma, E=E, phi1=phi1,
                                      amp_after=amp_after, damped=damped, march=march,
                                      bp=np.asarray(mod.BREAKPOINTS, dtype=float)))
        self.N = N
        # Re(q Gᵀ) = [Re q, Im q] · [Re Gᵀ; −Im Gᵀ] (interleaved as q.view(float))
        G = np.asarray(terms.G, dtype=complex)
        self._Gs = np.empty((2 * G.shape[1], G.shape[0]))
        self._Gs[0::2] = G.real.T
        self._Gs[1::2] = -G.imag.T
        # every feature a profile (linear or quadratic pieces): extremes may be bounded per
        # segment before sampling (``_can_beat``)
        self._linear = all(getattr(f["mod"], "degree", None) in (1, 2)
                           and hasattr(f["mod"], "phi_nodes") for f in self.features)

    # ------------------------------------------------------------------ the pair terms
    def _pair_terms(self, f, g, t, t_ref, Q, direct, Qd, directd, phi=None, Qdd=None,
                    curv=None, skip_after=False):
        """Add the contribution of feature ``f`` under every contact at samples (time t) to
        Q (S, p) [modal coordinates] and direct (S, m); with ``Qd`` (not None) also their time
        derivatives to Qd, directd, from the SAME Φ values (∂Φ/∂s = γ(Φ + r̃) in the ODE form
        q′ = λq + a[d1 r̃ + d2 (v/b) r̃′]: no second Φ evaluation).

        ``g`` holds the per-sample gathers of the feature's case data (case index g["c"],
        v, x0, a, b). The state (before / on piece p / after) is that at ``t_ref`` (a time
        in the same smooth stretch as t). This is the only place the formulas live
        (docs/whole_event.md):

        * on:    q = a [D Φ(γ, s) + d2 r̃(s)],  direct −a K r̃(s) − a (v/b) C r̃′(s);
        * after: q = a [D (Φ(γ) + E) e^{λΔ} − d1 E/λ],  direct −a K E.

        Φ(γ, s) of all contacts on the feature is taken in ONE ``phi_partial`` call. ``phi``:
        None, or a dict: with "keep" True the Φ values and their (sample, contact) → row map
        are stored in it ("Phi", "map"); with "rows" (indices of these samples in an earlier
        call on the same samples, t and t_ref) Φ is read from that call's "Phi", "map".
        ``Qdd`` (with ``Qd``): also the second time derivatives of the modal coordinates,
        q″ = λq′ + a[d1 (v/b) r̃′ + d2 (v/b)² r̃″] on, λ²·(the decaying part) after.
        ``curv`` (a dict of arrays "C" (S, p), "D2" (S, m), with ``Qdd``; profiles only): for
        the pieces' constant r̃″ = ρ (0 if linear, 2q_k/h_k² for a moving average), adds
        C = a d1 (v/b)² ρ/λ (q‴ = λ(q″ + C) inside the piece) and the direct terms' F″,
        −a (v/b)² K_int ρ.
        """
        T = self.terms
        c, v, x0, a, b = g["c"], g["v"], g["x0"], g["a"], g["b"]
        mod = f["mod"]
        bp = f["bp"]
        deriv = Qd is not None
        on_parts = []
        for i in range(T.l.size):
            lead = x0 + T.l[i]
            s_ref = (v * t_ref - lead) / b
            on = (s_ref >= 0.0) & (s_ref < 1.0)
            after = s_ref >= 1.0
            if on.any():
                k = np.flatnonzero(on)
                s = (v[k] * t[k] - lead[k]) / b[k]
                if bp.size == 2:
                    lo, hi = 0.0, 1.0
                    piece = np.zeros(k.size, dtype=int)
                else:
                    piece = np.clip(np.searchsorted(bp, s_ref[k], side="right") - 1, 0,
                                    bp.size - 2)
                    lo, hi = bp[piece], bp[piece + 1]
                # (snapped to the piece's ends where Φ is marched: finite slopes there)
                s_on = _snap(s, lo, hi) if f["march"] else np.clip(s, lo, hi)
                on_parts.append((i, k, s_on, lo, hi))
                if curv is not None:
                    pq = getattr(mod, "_q", None)
                    if pq is not None:  # a moving average: r̃″ = 2 q_k / h_k² on piece k
                        rho = 2.0 * pq[piece] / mod._h[piece] ** 2
                        w = (a[k] * (v[k] / b[k]) ** 2 * rho)[:, None]
                        curv["C"][k] += w * (T.d1[:, i] / T.lam)
                        curv["D2"][k] -= w * T.K_int[:, i]
            if after.any() and not skip_after:  # (else added by _after_grouped)
                k = np.flatnonzero(after)
                ck = c[k]
                E = f["E"]
                delta = np.maximum(t[k] - (lead[k] + b[k]) / v[k], 0.0)
                e = np.exp(delta[:, None] * T.lam)
                e *= f["amp_after"][i][ck]  # a D (Φ(γ) + E)
                if deriv:
                    Qd[k] += e * T.lam
                if Qdd is not None:
                    Qdd[k] += e * (T.lam * T.lam)
                if E != 0.0:
                    ak = a[k]
                    e -= (ak * E)[:, None] * (T.d1[:, i] / T.lam)
                    direct[k] -= (ak * E)[:, None] * T.K_int[:, i]
                Q[k] += e
        if not on_parts:
            return
        ks = np.concatenate([p[1] for p in on_parts])
        s_all = np.concatenate([p[2] for p in on_parts])
        if phi is not None and "rows" in phi:
            rows = phi["rows"]
            Phi_all = phi["Phi"][np.concatenate(
                [phi["map"][rows[k], i] for i, k, _, _, _ in on_parts])]
        elif phi is not None and "seg" in phi and f["march"]:
            # samples uniform in t on whole segments (the sampling pass): march Φ along them
            # (all contacts in one call: each part is a run of whole segments)
            Phi_all = _phi_march(mod, f["gamma"], c[ks], s_all,
                                 np.concatenate([phi["j"][k] for _, k, _, _, _ in on_parts]),
                                 f["phi1"])
        elif phi is not None and "base" in phi and f["march"]:
            # refinement iterates: Φ carried from the kept Φ of a sample within one step
            parts = []
            for i, k, s_on, lo, hi in on_parts:
                brow = phi["map"][phi["base"][k], i]
                tb = phi["base_t"][k]
                s0 = _snap((v[k] * tb - (x0[k] + T.l[i])) / b[k], lo, hi)
                parts.append(_phi_near(mod, f["gamma"][c[k]], phi["Phi"][brow], s0, s_on))
            Phi_all = np.concatenate(parts)
        else:
            Phi_all = _phi_shared(mod, f["gamma"], c[ks], s_all, len(on_parts) > 1)
        if phi is not None and phi.get("keep") and "Phi" not in phi:
            pmap = np.full((t.shape[0], T.l.size), -1)
            pos = 0
            for i, k, _, _, _ in on_parts:
                pmap[k, i] = np.arange(pos, pos + k.size)
                pos += k.size
            phi["Phi"], phi["map"] = Phi_all, pmap
        r_all = np.asarray(mod.shape(s_all), dtype=float)
        pos = 0
        for i, k, s_on, lo, hi in on_parts:
            n = k.size
            Phi = Phi_all[pos:pos + n]
            r = r_all[pos:pos + n]
            pos += n
            ak, vb = a[k], v[k] / b[k]
            damped = f["damped"][i]  # C_int[:, i] ≠ 0 (then the slope is finite, checked)
            if damped or deriv:
                # slope(ξ) is the right derivative at a breakpoint (the left one at ξ = 1):
                # right for this piece at lo; at an inner hi step just inside
                s_sl = np.where((s_on >= hi) & (hi < 1.0), hi - _EDGE, s_on)
                rp = np.asarray(mod.slope(s_sl), dtype=float)
            q = Phi * T.D[:, i]
            q += r[:, None] * T.d2[:, i]
            q *= ak[:, None]
            Q[k] += q
            direct[k] -= (ak * r)[:, None] * T.K_int[:, i]
            if damped:
                direct[k] -= (ak * vb * rp)[:, None] * T.C_int[:, i]
            if deriv:
                q *= T.lam
                q += ak[:, None] * r[:, None] * T.d1[:, i]
                if damped:  # d2 = ψ*B2 = 0 without tire damping at contact i
                    q += ak[:, None] * (vb * rp)[:, None] * T.d2[:, i]
                Qd[k] += q
                directd[k] -= (ak * vb * rp)[:, None] * T.K_int[:, i]
                if damped:
                    rpp = _second_derivative(mod, s_on, lo, hi)
                    directd[k] -= (ak * vb * vb * rpp)[:, None] * T.C_int[:, i]
                if Qdd is not None:
                    q *= T.lam
                    q += (ak * vb * rp)[:, None] * T.d1[:, i]
                    if damped:
                        q += (ak * vb * vb * rpp)[:, None] * T.d2[:, i]
                    Qdd[k] += q

    def _evaluate(self, c, t, t_ref, deriv=False, phis=None, curv=None):
        """F [N] at samples: case index c (S,), time t (S,), state time t_ref; with
        ``deriv`` the pair (F, dF/dt [N/s]) from one Φ evaluation; with ``deriv=2`` also the
        modal q″ (S, p) [per s²]. ``phis``: None or one dict per feature (see
        :meth:`_pair_terms`: keep Φ, or reuse a kept Φ)."""
        T = self.terms
        S = t.shape[0]
        Q = np.zeros((S, T.lam.size), dtype=complex)
        direct = np.zeros((S, T.l.size))
        Qd = np.zeros_like(Q) if deriv else None
        directd = np.zeros_like(direct) if deriv else None
        Qdd = np.zeros_like(Q) if deriv == 2 else None
        v = self.v[c]
        grouped = len(self.features) > 1
        for n_f, f in enumerate(self.features):
            g = dict(c=c, v=v, x0=f["x0"][c], a=f["a"][c], b=f["b"][c])
            self._pair_terms(f, g, t, t_ref, Q, direct, Qd, directd,
                             None if phis is None else phis[n_f], Qdd, curv,
                             skip_after=grouped)
        if grouped:
            self._after_grouped(c, t, t_ref, Q, direct, Qd, Qdd)
        F = _re_matmul(Q, self._Gs)  # Re(Q Gᵀ)
        F += direct
        if not deriv:
            return F
        dF = _re_matmul(Qd, self._Gs)
        dF += directd
        if deriv == 2:
            return F, dF, Qdd
        return F, dF

    def _after_grouped(self, c, t, t_ref, Q, direct, Qd, Qdd):
        """The 'after' terms of every (feature, contact) pair past its feature at t_ref,
        summed once per distinct (case, t_ref) (one stretch) and carried to each sample:
        Σ a D (Φ(γ) + E) e^{λ(t − t_exit)} = e^{λ(t − t_ref)} Σ a D (Φ(γ) + E) e^{λ(t_ref −
        t_exit)}, plus the constants −a E d1/λ (modal) and −a K_int E (direct). The same
        formulas and the same 'past' test (s(t_ref) ≥ 1) as :meth:`_pair_terms`; for a road
        of many features this takes one exponential per sample instead of one per feature."""
        T = self.terms
        o = np.lexsort((t_ref, c))
        cs, ts = c[o], t_ref[o]
        new = np.r_[True, (cs[1:] != cs[:-1]) | (ts[1:] != ts[:-1])]
        inv = np.empty(c.size, dtype=int)
        inv[o] = np.cumsum(new) - 1
        cu, tu = cs[new], ts[new]
        nG = cu.size
        A = np.zeros((nG, T.lam.size), dtype=complex)
        Cq = np.zeros_like(A)
        Dd = np.zeros((nG, T.l.size))
        any_const = False
        vu = self.v[cu]
        for f in self.features:
            x0, a, b = f["x0"][cu], f["a"][cu], f["b"][cu]
            for i in range(T.l.size):
                lead = x0 + T.l[i]
                past = (vu * tu - lead) / b >= 1.0
                if not past.any():
                    continue
                k = np.flatnonzero(past)
                delta = np.maximum(tu[k] - (lead[k] + b[k]) / vu[k], 0.0)
                A[k] += f["amp_after"][i][cu[k]] * np.exp(delta[:, None] * T.lam)
                if f["E"] != 0.0:
                    any_const = True
                    aE = (a[k] * f["E"])[:, None]
                    Cq[k] -= aE * (T.d1[:, i] / T.lam)
                    Dd[k] -= aE * T.K_int[:, i]
        e = np.exp((t - t_ref)[:, None] * T.lam)
        e *= A[inv]
        if Qd is not None:
            Qd += e * T.lam
        if Qdd is not None:
            Qdd += e * (T.lam * T.lam)
        Q += e
        if any_const:
            Q += Cq[inv]
            direct += Dd[inv]

    # ------------------------------------------------------------------ public pieces
    def force(self, t):
        """F [N] at times t (N, T) ≥ 0 from time 0; (N, T, m). At a jump: the right limit."""
        N, nt = t.shape
        c = np.repeat(np.arange(N), nt)
        tf = t.reshape(-1)
        F = self._evaluate(c, tf, tf)
        return F.reshape(N, nt, -1)

    def event_times(self):
        """Sorted event times (N, E) [s]: every pair's entry, breakpoints and exit."""
        T = self.terms
        cols = []
        for f in self.features:
            for i in range(T.l.size):
                x = f["x0"][:, None] + T.l[i] + f["b"][:, None] * f["bp"][None, :]
                cols.append(x / self.v[:, None])
        return np.sort(np.concatenate([np.zeros((self.N, 1))] + cols, axis=1), axis=1)

    def end_time(self):
        """T_end [s] (N,): the last exit of any contact from any feature (T_p)."""
        T = self.terms
        ends = [(f["x0"] + T.l[-1] + f["b"]) / self.v for f in self.features]
        return np.max(np.stack(ends), axis=0)

    def after_terms(self, cases=None, t_start=None):
        """Harmonic form from ``t_start`` (default T_end) while no contact is on a feature:
        F(t_start + τ) = Re Σ_k c[o, k] e^{λ_k τ} + offset[o]. Only pairs already past their
        feature at t_start contribute (the others are still before it).

        Returns (c (n, m, p) complex, offset (n, m)) [N] for the rows ``cases``.
        """
        T = self.terms
        cases = np.arange(self.N) if cases is None else cases
        t0 = self.end_time()[cases] if t_start is None else t_start
        n = cases.size
        c_mod = np.zeros((n, T.lam.size), dtype=complex)
        offset_q = np.zeros((n, T.lam.size), dtype=complex)
        direct = np.zeros((n, T.l.size))
        v = self.v[cases]
        for f in self.features:
            a, b, x0 = f["a"][cases], f["b"][cases], f["x0"][cases]
            for i in range(T.l.size):
                t_exit = (x0 + T.l[i] + b) / v
                past = t_exit <= t0 * (1 + 1e-14)
                ap = np.where(past, a, 0.0)
                lag = np.maximum(t0 - t_exit, 0.0)[:, None]
                c_mod += ap[:, None] * T.D[:, i] * (f["phi1"][cases] + f["E"]) \
                    * np.exp(T.lam * lag)
                if f["E"] != 0.0:
                    offset_q -= (ap * f["E"])[:, None] * (T.d1[:, i] / T.lam)
                    direct -= (ap * f["E"])[:, None] * T.K_int[:, i]
        c = c_mod[:, None, :] * T.G[None, :, :]  # per output contact o
        offset = _re_matmul(offset_q, self._Gs) + direct
        return c, offset

    # ------------------------------------------------------------------ extremes
    def extremes(self, chunk_samples=400_000):
        """Signed extremes of F over the window [0, T_end] and over the passage.

        Returns a dict of (N, m) arrays: ``window_max``, ``window_max_t``, ``window_min``,
        ``window_min_t`` (sup/inf over 0 ≤ t ≤ T_end), ``passage_max``, ``passage_min`` (and
        ``_t``) over the times some contact is on some feature, ``window_max_on`` /
        ``window_min_on``: index of the lowest contact on a feature at that extreme (−1 none).
        """
        T = self.terms
        m = T.l.size
        h = 2 * np.pi / (_PER_PERIOD * np.max(np.abs(T.lam)))
        ev = self.event_times()
        out = empty_extremes(self.N, m)
        # cases in chunks of about chunk_samples samples
        L = np.diff(ev, axis=1)
        est = np.sum(L, axis=1) / h + _MIN_ON * L.shape[1]
        start = 0
        while start < self.N:
            csum = np.cumsum(est[start:])
            stop = start + max(1, int(np.searchsorted(csum, chunk_samples)))
            self._extremes_chunk(np.arange(start, min(stop, self.N)), ev, h, out)
            start = stop
        return out

    def _on_index(self, c, t_ref):
        """Lowest contact index on any feature at t_ref (−1 if none); and the on mask."""
        T = self.terms
        idx = np.full(t_ref.shape, -1)
        for i in range(T.l.size - 1, -1, -1):
            on_i = np.zeros(t_ref.shape, dtype=bool)
            for f in self.features:
                s = (self.v[c] * t_ref - f["x0"][c] - T.l[i]) / f["b"][c]
                on_i |= (s >= 0.0) & (s < 1.0)
            idx = np.where(on_i, i, idx)
        return idx

    def _extremes_chunk(self, cases, ev, h, out):
        evc = ev[cases]
        L = np.diff(evc, axis=1)  # (n, nseg)
        ta = evc[:, :-1]
        mid = ta + 0.5 * L
        ncase, nseg = L.shape
        cc = np.repeat(cases[:, None], nseg, axis=1)
        on_idx = self._on_index(cc.ravel(), mid.ravel()).reshape(L.shape)
        scale = np.maximum(evc[:, -1:], 1e-300)
        keep = L > 1e-14 * scale
        # free segments (no contact on a feature): a harmonic sum, searched by harmonics
        # after the on-segments, with their extremes as floors (only a better value counts)
        free = keep & (on_idx < 0)
        cnt = np.where(keep & ~free, np.maximum(np.ceil(L / h).astype(int) + 1, _MIN_ON), 0)
        if self._linear and np.any(cnt):
            cnt = np.where(self._can_beat(cc, ta, L, mid, cnt > 0), cnt, 0)
        if cnt.sum():
            self._on_segments(cnt, cc, ta, L, mid, on_idx, h, out)
        if np.any(free):
            self._free_segments(cc[free], ta[free], L[free], out)

    def _on_segments(self, cnt, cc, ta, L, mid, on_idx, h, out):
        """Window and passage extremes on the segments with a contact on a feature: sampled
        (cnt samples per segment, 0 = skipped), candidates refined."""
        cnt_f = cnt.ravel()
        seg_case = cc.ravel()
        seg_ta, seg_L, seg_mid = ta.ravel(), L.ravel(), mid.ravel()
        seg_on = on_idx.ravel()
        sel = cnt_f > 0
        seg_case, seg_ta, seg_L, seg_mid, seg_on, cnt_f = (
            seg_case[sel], seg_ta[sel], seg_L[sel], seg_mid[sel], seg_on[sel], cnt_f[sel])
        nseg_f = cnt_f.size
        offs = np.concatenate([[0], np.cumsum(cnt_f)[:-1]])
        S = int(cnt_f.sum())
        seg_of = np.repeat(np.arange(nseg_f), cnt_f)
        j = np.arange(S) - offs[seg_of]
        n1 = (cnt_f - 1)[seg_of]
        t = seg_ta[seg_of] + seg_L[seg_of] * (j / n1)
        c = seg_case[seg_of]
        t_ref = seg_mid[seg_of]
        # F at every sample; Φ kept, so that F′ at the few samples next to a candidate
        # costs no further Φ evaluation
        phis = [dict(keep=True, seg=seg_of, j=j) for _ in self.features]
        F = self._evaluate(c, t, t_ref, phis=phis)  # (S, m)
        first = j == 0
        last = j == n1
        m = F.shape[1]
        case_start = np.flatnonzero(np.r_[True, c[1:] != c[:-1]])
        pos = np.searchsorted(case_start, np.arange(S), side="right") - 1
        prevF = np.roll(F, 1, axis=0)
        nxtF = np.roll(F, -1, axis=0)
        # curvature margin per sample: half the largest second difference about it (a
        # maximum between samples is within |F''|h²/8 of its nearest sample); the same for
        # both signs
        d2 = np.where((first | last)[:, None], 0.0, np.abs(nxtF - 2 * F + prevF))
        marg = np.maximum(d2, np.maximum(np.roll(d2, 1, axis=0), np.roll(d2, -1, axis=0)))
        marg *= 0.5
        found = []
        for sign in (1.0, -1.0):
            A = sign * F
            # candidates: sampled local maxima of sign·F within a segment (ends one-sided)
            loc = (first[:, None] | (A >= sign * prevF)) & (last[:, None] | (A >= sign * nxtF))
            best_s = np.maximum.reduceat(A, case_start, axis=0)  # (ncase_present, m)
            thr = best_s[pos] - marg - 1e-12 * np.abs(best_s[pos])
            rows, cols = np.nonzero(loc & (A >= thr))
            found.append((sign, rows, cols))
        # F′ at the candidates of both signs and their neighbours, from the kept Φ
        allrows = np.concatenate([f_[1] for f_ in found])
        U = np.unique(np.concatenate([allrows, np.maximum(allrows - 1, 0),
                                      np.minimum(allrows + 1, S - 1)]))
        for ph in phis:
            ph["rows"] = U
        dU = self._evaluate(c[U], t[U], t_ref[U], deriv=True, phis=phis)[1]

        def dF(r, o):
            return dU[np.searchsorted(U, r), o]

        # one bracket per candidate: the side of t_k where sign·F' says the maximum is; the
        # brackets of both signs refined together
        br = []
        for sign, rows, cols in found:
            gk = sign * dF(rows, cols)
            go_right = (gk > 0) & ~last[rows] | first[rows]
            il = np.where(go_right, rows, rows - 1)
            ir = np.where(go_right, rows + 1, rows)
            ok = ~(first[rows] & last[rows])
            br.append((il[ok], ir[ok], cols[ok], np.full(np.count_nonzero(ok), sign)))
        il, ir, io, sg = (np.concatenate(x) for x in zip(*br, strict=True))
        t_val, val = self._refine(c[il], t[il], t[ir], t_ref[il], io, sg, h,
                                  sg * F[il, io], sg * F[ir, io], sg * dF(il, io),
                                  sg * dF(ir, io), base=il, phis=phis)
        for sign, rows, cols in found:
            k = sg == sign
            kil = il[k]
            # candidate set: all candidate samples and refined points (values sign·F)
            all_case = np.concatenate([c[rows], c[kil]])
            all_o = np.concatenate([cols, io[k]])
            all_val = np.concatenate([sign * F[rows, cols], val[k]])
            all_t = np.concatenate([t[rows], t_val[k]])
            all_on = np.concatenate([seg_on[seg_of[rows]], seg_on[seg_of[kil]]])
            name = "max" if sign > 0 else "min"
            for window in (True, False):
                mask = np.ones(all_val.shape, bool) if window else all_on >= 0
                if not np.any(mask):
                    continue
                key = ("window_" if window else "passage_") + name
                self._reduce(out, key, all_case[mask], all_o[mask], sign * all_val[mask],
                             all_t[mask], all_on[mask] if window else None, sign, m)
        # passage extremes of a case with no on-segment stay ±inf → set to nan later

    def _can_beat(self, cc, ta, L, mid, on):
        """Which on-segments can hold an extreme (n, nseg) bool, every feature a profile
        with linear or quadratic pieces (r̃″ = ρ constant inside every piece).

        On such a segment the direct terms' F″ is the constant D2 = Σ −a (v/b)² K_int ρ and
        every modal coordinate obeys q‴ = λ(q″ + C), C = Σ a d1 (v/b)² ρ/λ (the forcing of
        q″ is constant there), so q″(t) + C = e^{λ(t − t_a)}(q″(t_a) + C) and
        |F_o″| ≤ K_o = Σ_k |G_ok|(|q_k″(t_a) + C_k| + |C_k|) + |D2_o| on the whole segment
        (Re λ ≤ 0; for linear pieces C = D2 = 0), and
        sup F_o ≤ max(F_o(t_a), F_o(t_b)) + K_o L²/8 (the chord bound), likewise for −F_o.
        The ends are true values (one-sided limits), so the largest end value of a case is a
        lower bound of its extremes: a segment whose bound is below it for every output and
        both signs cannot hold the maximum and is not sampled densely."""
        T = self.terms
        sc, sa, sL, smid = cc[on], ta[on], L[on], mid[on]
        nS = sc.size
        c2 = np.repeat(sc, 2)
        t2 = np.stack([sa, sa + sL], axis=1).ravel()
        curv = dict(C=np.zeros((c2.size, T.lam.size), dtype=complex),
                    D2=np.zeros((c2.size, T.l.size)))
        F2, _, Qdd = self._evaluate(c2, t2, np.repeat(smid, 2), deriv=2, curv=curv)
        m = F2.shape[1]
        F2 = F2.reshape(nS, 2, m)
        Ca = curv["C"][0::2]
        K = np.einsum("sk,ok->so", np.abs(Qdd[0::2] + Ca) + np.abs(Ca), np.abs(T.G)) \
            + np.abs(curv["D2"][0::2])
        K *= 1.0 + 1e-9  # rounding of the bound itself
        bump = K * (sL * sL / 8.0)[:, None]
        case_start = np.flatnonzero(np.r_[True, sc[1:] != sc[:-1]])
        pos = np.repeat(np.arange(case_start.size), np.diff(np.r_[case_start, nS]))
        need = np.zeros(nS, dtype=bool)
        for sign in (1.0, -1.0):
            ends = np.max(sign * F2, axis=1)  # (nS, m)
            best = np.maximum.reduceat(ends, case_start, axis=0)[pos]
            need |= np.any(ends + bump >= best - 1e-12 * np.abs(best), axis=1)
        out = np.zeros(on.shape, dtype=bool)
        out[on] = need
        return out

    def _free_segments(self, case, ta, L, out):
        """Window extremes on stretches with no contact on a feature (harmonic form)."""
        from dafgen.vehicle.harmonics import signed_extremes

        c, off = self.after_terms(case, ta)
        n, m, p = c.shape
        # the window extremes found so far are floors: only a better value must be exact
        fmax, tmax, fmin, tmin = signed_extremes(
            c.reshape(-1, p), self.terms.lam, off.reshape(-1), np.repeat(L, m),
            floor_hi=out["window_max"][case].reshape(-1),
            floor_lo=out["window_min"][case].reshape(-1))
        cs = np.repeat(case, m)
        os_ = np.tile(np.arange(m), n)
        t0 = np.repeat(ta, m)
        none = np.full(cs.size, -1)
        self._reduce(out, "window_max", cs, os_, fmax, t0 + tmax, none, 1.0, m)
        self._reduce(out, "window_min", cs, os_, fmin, t0 + tmin, none, -1.0, m)

    @staticmethod
    def _reduce(out, key, case, o, val, t, on, sign, m):
        """out[key][case, o] = extreme (max for sign > 0, min otherwise) of val, with t."""
        sval = sign * val
        order = np.lexsort((sval, o, case))
        cs, os_ = case[order], o[order]
        lastg = np.r_[(cs[1:] != cs[:-1]) | (os_[1:] != os_[:-1]), True]
        pick = order[lastg]
        cur = out[key][case[pick], o[pick]]
        better = sign * val[pick] > sign * cur
        pick = pick[better]
        out[key][case[pick], o[pick]] = val[pick]
        out[key + "_t"][case[pick], o[pick]] = t[pick]
        if on is not None:
            out[key + "_on"][case[pick], o[pick]] = on[pick]

    def _refine(self, c, ta, tb, t_ref, o, sign, h, fa, fb, ga, gb, base=None, phis=None):
        """Maximize sign·F_o on [ta, tb] given the sampled sign·F_o (fa, fb) and sign·F_o′
        (ga, gb) at the ends: the root of sign·F_o′ if it changes sign from + to −, else
        ``ta`` (value fa).

        The first iterate is the maximum of the cubic Hermite interpolant of the end data;
        then secant steps on F_o′ through the last two iterates (the first through the
        iterate and the bracket end on the other side of the root), kept strictly inside the
        bracket (else the Hermite maximum of the current bracket); every iterate gives F_o
        and F_o′ from one Φ evaluation. Stops when the estimated value error ½|F′·δ| (δ the
        next secant step; at a maximum F(x) ≈ F* − ½F″δ² = F* + ½F′δ) is below 1e-13·|F_o|,
        when the step is below 1e-7·h, or the bracket is shorter than that. Returns
        (t, sign·F_o(t)) at the last iterate (or ``ta``). ``sign``: ±1, one for all or one
        per bracket."""
        n = c.size
        if n == 0:
            return np.zeros(0), np.zeros(0)
        sign = np.broadcast_to(np.asarray(sign, dtype=float), (n,))
        x = ta.copy()
        t_base = ta  # the left sample of every bracket (its Φ is kept)
        val = np.asarray(fa, dtype=float).copy()
        act = np.flatnonzero((ga > 0) & (gb < 0))
        a, b = ta[act], tb[act]
        fa_, fb_, ga_, gb_ = fa[act], fb[act], ga[act], gb[act]
        xp = np.full(act.size, np.nan)  # previous iterate (none yet)
        gp = np.full(act.size, np.nan)
        xc, gx = a, ga_  # the last iterate and its sign·F′ (set from the first iteration on)
        tol = 1e-7 * h
        for it in range(_ROOT_STEPS):
            if act.size == 0:
                break
            herm = _hermite_max(a, b, fa_, fb_, ga_, gb_)
            if it == 0:
                xn = herm
            else:
                # secant through the last iterate and the previous one (or the far end)
                x0_ = np.where(np.isfinite(xp), xp, np.where(gx > 0, b, a))
                g0_ = np.where(np.isfinite(gp), gp, np.where(gx > 0, gb_, ga_))
                den = gx - g0_
                with np.errstate(divide="ignore", invalid="ignore"):
                    sec = xc - gx * (xc - x0_) / den
                inside = np.isfinite(sec) & (sec > a) & (sec < b)
                xn = np.where(inside, sec, herm)
            near = None
            if phis is not None:  # Φ from the kept Φ of the bracket's left sample
                near = [dict(base=base[act], base_t=t_base[act], Phi=ph["Phi"], map=ph["map"])
                        for ph in phis]
            Fv, dFv = self._evaluate(c[act], xn, t_ref[act], deriv=True, phis=near)
            sel = np.arange(act.size)
            fx = sign[act] * Fv[sel, o[act]]
            gn = sign[act] * dFv[sel, o[act]]
            x[act] = xn
            val[act] = fx
            # the bracket keeps the sign change of F′ (+ at a, − at b)
            right = gn > 0
            a = np.where(right, xn, a)
            fa_ = np.where(right, fx, fa_)
            ga_ = np.where(right, gn, ga_)
            b = np.where(right, b, xn)
            fb_ = np.where(right, fb_, fx)
            gb_ = np.where(right, gb_, gn)
            if it == 0:
                xp, gp = np.full(act.size, np.nan), np.full(act.size, np.nan)
            else:
                xp, gp = xc, gx
            # estimated distance to the root (next secant step) and value error ½|F′δ|
            x0_ = np.where(np.isfinite(xp), xp, np.where(right, b, a))
            g0_ = np.where(np.isfinite(gp), gp, np.where(right, gb_, ga_))
            with np.errstate(divide="ignore", invalid="ignore"):
                dstep = np.abs(gn * (xn - x0_) / (gn - g0_))
            dstep = np.where(np.isfinite(dstep), dstep, b - a)
            moved = np.abs(xn - xp) if it else np.full(act.size, np.inf)
            done = (gn == 0) | (b - a <= tol) | (moved <= tol) | (dstep <= tol) | \
                (0.5 * np.abs(gn) * dstep <= 1e-13 * np.abs(fx))
            keep = ~done
            xc, gx = xn[keep], gn[keep]
            act, a, b = act[keep], a[keep], b[keep]
            fa_, fb_, ga_, gb_ = fa_[keep], fb_[keep], ga_[keep], gb_[keep]
            xp, gp = xp[keep], gp[keep]
        return x, val


_SHARE_TOL = 1e-9  # s values of one case closer than this share one Φ evaluation


def _phi_shared(mod, gamma, case, s, share):
    """Φ(γ_case, s) for samples (case (n,), s (n,)) → (n, p), by ``mod.phi_partial``.

    With ``share`` (several contacts on the feature: a vehicle's contacts cross the same s
    at different times, so the samples of its axles repeat the same s up to rounding) the
    s values of one case within ``_SHARE_TOL`` of each other take ONE evaluation at a
    representative s_r, carried to s by the exact ODE ∂Φ/∂s = γ(Φ + r̃) to first order:
    Φ(s) = Φ(s_r) + (s − s_r)·γ(Φ(s_r) + r̃(s_r)) + O(|γ|²δ²(|Φ| + |r̃|) + |γ|δ²|r̃′|),
    δ = |s − s_r| ≤ 1e-9 and in practice ~1e-14, so the remainder is below rounding. A
    profile (cheap Φ, samples rarely shared) is evaluated directly."""
    if not share or hasattr(mod, "phi_nodes") or s.size < 2:
        return np.asarray(mod.phi_partial(gamma[case], s[:, None]), dtype=complex)
    order = np.lexsort((s, case))
    cs, ss = case[order], s[order]
    new = np.r_[True, (cs[1:] != cs[:-1]) | (np.diff(ss) > _SHARE_TOL)]
    if new.all():
        return np.asarray(mod.phi_partial(gamma[case], s[:, None]), dtype=complex)
    grp = np.cumsum(new) - 1
    rep = order[new]  # one sample per group
    Phi_r = np.asarray(mod.phi_partial(gamma[case[rep]], s[rep][:, None]), dtype=complex)
    r_r = np.asarray(mod.shape(s[rep]), dtype=float)
    out = np.empty((s.size, Phi_r.shape[1]), dtype=complex)
    g = grp
    delta = ss - s[rep][g]
    corr = Phi_r[g] + (delta[:, None] * gamma[cs]) * (Phi_r[g] + r_r[g][:, None])
    out[order] = corr
    return out


_SNAP = 1e-12  # s within this fraction of a piece's width from its end is that end


def _snap(s, lo, hi):
    """s clipped to its piece [lo, hi], and taken as the end itself within _SNAP·(hi − lo)
    of it: a sample at an event time of its own contact (its entry, exit or a breakpoint) is
    exactly at the end in exact arithmetic; (v·t − x0 − l)/b leaves ~1e-14 of rounding
    (the half-car's exits: up to 2.1e-14), which would keep the axles' equal samples from
    being recognised as equal (see _phi_march). Only for shapes with finite slopes at the
    piece ends (the marched ones): near an unbounded slope (the circular arc's √ ends) a
    shift of 1e-14 in s matters for the one-sided slope and the refinement there."""
    s = np.clip(s, lo, hi)
    tol = _SNAP * (hi - lo)
    s = np.where(s - lo <= tol, lo, s)
    return np.where(hi - s <= tol, hi, s)


def _re_matmul(q, Gs):
    """Re(q Gᵀ) for complex q (n, p) and Gs (2p, m) from WholeEvent._Gs, row by row
    (dafgen.vehicle.harmonics.rows_matmul: einsum, no BLAS)."""
    from dafgen.vehicle.harmonics import rows_matmul

    return rows_matmul(np.ascontiguousarray(q, dtype=complex).view(float), Gs)


def _phi_exact(mod, gamma_c, s, phi1_c, case=None):
    """Φ(γ, s) (n, p) by ``phi_partial``, except Φ(γ, 0) = 0 and Φ(γ, 1) = Φ(γ) (``phi``, the
    values ``phi1_c`` already computed; the generated modules guarantee both identities).
    With ``case`` (n,), points of the same case at the same s (the end of one segment is the
    start of the next) take one evaluation."""
    out = np.zeros((s.size, gamma_c.shape[1]), dtype=complex)
    one = s == 1.0
    out[one] = phi1_c[one]
    rest = np.flatnonzero((s != 0.0) & ~one)
    if rest.size == 0:
        return out
    if case is not None and rest.size > 1:
        o = rest[np.lexsort((s[rest], case[rest]))]
        new = np.r_[True, (case[o][1:] != case[o][:-1]) | (s[o][1:] != s[o][:-1])]
        if not new.all():
            first = o[new]
            vals = np.asarray(mod.phi_partial(gamma_c[first], s[first][:, None]))
            out[o] = vals[np.cumsum(new) - 1]
            return out
    out[rest] = mod.phi_partial(gamma_c[rest], s[rest][:, None])
    return out


def _phi_march(mod, gamma, case, s, j, phi1):
    """Φ(γ_case, s) (n, p) on whole segments of uniform samples (j = 0 … n1 in each, in
    order, segment after segment; s clipped to the segment's piece of the shape), marched:

        Φ(γ, s + δ) = e^{γδ} Φ(γ, s) + γδ ∫₀¹ e^{γδ(1−x)} r̃(s + δx) dx,

    the integral by the _GL_M-point Gauss–Legendre rule (nodes strictly inside the step, so
    only the piece's own smooth values are used). The first sample takes ``phi_partial``;
    |e^{γδ}| ≤ 1 (Re γ ≤ 0), so the error of each increment is carried, not amplified. The
    sampling step has |λ|h ≤ 2π/8 for the fastest mode and δ ≤ 1/7 of the width. The
    M-point rule's remainder is (M!)⁴/((2M+1)((2M)!)³)·δ^{2M+1}·|f^{(2M)}| for the integrand
    f(u) = γe^{γ(δ−u)}r̃(s+u), about (M!)⁴/((2M+1)((2M)!)³)·(|γδ| + δρ)^{2M} relative, ρ the
    shape's rate of variation: for M = 6 and the worst step of a cosine (|γδ| = π/4,
    δρ = 2π/7) 1e-13, and measured ≤ 1.6e-13 of max|Φ| on every library shape over
    |γ| 1e-6 … 2e3 (tests/test_event_march.py; 8 points give 4e-14, phi_partial's own
    level, for 4/3 of the cost). This is CHECKED on every
    segment: the marched values at its middle and last sample are compared with
    ``phi_partial`` there and must agree to _MARCH_TOL of the segment's largest |Φ| (per
    mode); a segment that fails is evaluated by ``phi_partial`` at every sample. The middle
    and last samples keep the ``phi_partial`` values.

    Segments of the same case with the same first and last s and the same count (the axles
    of a vehicle crossing one feature one after the other: the same γ and the same s grid)
    are marched once and the values copied: Φ depends on (γ, s) only."""
    n = s.size
    starts = np.flatnonzero(j == 0)
    ends = np.r_[starts[1:], n] - 1
    n1 = ends - starts
    if n < 8 or np.any(n1 < 4):  # (a sampling pass has at least 8 samples per segment)
        return np.asarray(mod.phi_partial(gamma[case], s[:, None]), dtype=complex)
    if starts.size > 1:
        cs, s0, s1 = case[starts], s[starts], s[ends]
        o = np.lexsort((n1, s1, s0, cs))
        new = np.r_[True, (cs[o][1:] != cs[o][:-1]) | (s0[o][1:] != s0[o][:-1])
                    | (s1[o][1:] != s1[o][:-1]) | (n1[o][1:] != n1[o][:-1])]
        if not new.all():
            rep = np.empty(starts.size, dtype=int)
            rep[o] = o[new][np.cumsum(new) - 1]  # the representative segment of each
            keep = np.unique(rep)
            cnt = n1[keep] + 1
            sub = np.concatenate([np.arange(starts[g], ends[g] + 1) for g in keep])
            out_sub = _phi_march(mod, gamma, case[sub], s[sub], j[sub], phi1)
            sub_start = np.r_[0, np.cumsum(cnt)[:-1]]
            pos_of = np.empty(starts.size, dtype=int)
            pos_of[keep] = sub_start
            src_start = pos_of[rep]  # (G,) where each segment's values start in out_sub
            seg = np.repeat(np.arange(starts.size), n1 + 1)
            return out_sub[src_start[seg] + j]
    gamma_c = gamma[case]
    mids = starts + n1 // 2
    G = starts.size
    exact_at = np.concatenate([starts, mids, ends])
    Pex = _phi_exact(mod, gamma_c[exact_at], s[exact_at], phi1[case[exact_at]],
                     case[exact_at])
    P0, Pmid, Pend = Pex[:G], Pex[G:2 * G], Pex[2 * G:]
    s0 = s[starts]
    delta = (s[ends] - s0) / n1
    gam = gamma_c[starts]  # (G, p)
    gd = gam * delta[:, None]
    E = np.exp(gd)
    W = gd[:, :, None] * _GL_W * np.exp(gd[:, :, None] * _GL_1X)  # (G, p, M)
    p = gam.shape[1]
    W = np.ascontiguousarray(np.concatenate([W.real, W.imag], axis=1).transpose(0, 2, 1))
    grp = np.repeat(np.arange(G), n1 + 1)
    nodes = s0[grp, None] + (j - 1.0)[:, None] * delta[grp, None] + _GL_X * delta[grp, None]
    R = np.asarray(mod.shape(nodes), dtype=float)  # row of sample j: the step j−1 → j
    order = np.argsort(-n1, kind="stable")
    st, n1s, Es, Ws = starts[order], n1[order], E[order], W[order]
    out = np.empty((n, p), dtype=complex)
    cur = P0[order]
    out[st] = cur
    neg = -n1s
    for jj in range(1, int(n1s[0]) + 1):
        na = int(np.searchsorted(neg, -jj, side="right"))
        idx = st[:na] + jj
        inc = np.einsum("am,amk->ak", R[idx], Ws[:na])  # (na, 2p): real parts, imaginary
        cur = Es[:na] * cur[:na]
        cur.real += inc[:, :p]
        cur.imag += inc[:, p:]
        out[idx] = cur
    scale = np.maximum.reduceat(np.abs(out), starts, axis=0)
    scale = np.maximum(scale, np.maximum(np.abs(Pmid), np.abs(Pend)))
    err = np.maximum(np.abs(out[mids] - Pmid), np.abs(out[ends] - Pend))
    bad = np.flatnonzero(np.any(err > _MARCH_TOL * scale, axis=1))
    out[mids] = Pmid
    out[ends] = Pend
    if bad.size:
        rows = np.concatenate([np.arange(starts[g], ends[g] + 1) for g in bad])
        out[rows] = mod.phi_partial(gamma_c[rows], s[rows][:, None])
    return out


def _phi_near(mod, gamma_c, Phi0, s0, s):
    """Φ(γ, s) (n, p) from Φ0 = Φ(γ, s0) at a point s0 within one sampling step of s (the
    same piece of the shape): Φ(s) = e^{γd}Φ0 + γd ∫₀¹ e^{γd(1−x)} r̃(s0 + dx) dx, d = s − s0,
    by the Gauss–Legendre rule of _phi_march on a sub-interval of a step it was checked on."""
    d = s - s0
    gd = gamma_c * d[:, None]
    R = np.asarray(mod.shape(s0[:, None] + d[:, None] * _GL_X), dtype=float) * _GL_W
    out = np.exp(gd) * Phi0
    out += gd * np.einsum("nm,npm->np", R, np.exp(gd[:, :, None] * _GL_1X))
    return out


def _hermite_max(a, b, fa, fb, ga, gb):
    """Where the cubic Hermite interpolant of (f, f′) at a and b has its maximum in (a, b),
    given f′(a) = ga > 0 > gb = f′(b) (one root of its quadratic derivative there)."""
    H = b - a
    m0, m1 = ga * H, gb * H
    # p′(u) = A u² + B u + C on u ∈ [0, 1], p′(0) = m0 > 0 > m1 = p′(1)
    A = 6.0 * (fa - fb) + 3.0 * (m0 + m1)
    B = -6.0 * (fa - fb) - 4.0 * m0 - 2.0 * m1
    C = m0
    disc = np.maximum(B * B - 4.0 * A * C, 0.0)
    qq = -0.5 * (B + np.copysign(np.sqrt(disc), B))
    with np.errstate(divide="ignore", invalid="ignore"):
        r1 = qq / A
        r2 = C / qq
    ok1 = np.isfinite(r1) & (r1 > 0.0) & (r1 < 1.0)
    ok2 = np.isfinite(r2) & (r2 > 0.0) & (r2 < 1.0)
    lin = m0 / (m0 - m1)  # the secant root of f′: always inside
    u = np.where(ok2, r2, np.where(ok1, r1, lin))
    x = a + H * u
    # strictly inside the bracket
    return np.where((x > a) & (x < b), x, a + H * lin)


def _second_derivative(mod, s, lo, hi):
    """r̃″(s) by central differences of slope inside the piece [lo, hi] (one-sided at ends)."""
    d = 1e-5 * (hi - lo)
    sa = np.clip(s - d, lo + _EDGE, hi - _EDGE)
    sb = np.clip(s + d, lo + _EDGE, hi - _EDGE)
    sb = np.where(sb - sa < d, np.minimum(sa + 2 * d, hi - _EDGE), sb)
    sa = np.where(sb - sa < d, np.maximum(sb - 2 * d, lo + _EDGE), sa)
    return (np.asarray(mod.slope(sb), float) - np.asarray(mod.slope(sa), float)) / (sb - sa)
