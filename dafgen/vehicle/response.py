"""Tire forces after a pothole: the result of :meth:`dafgen.vehicle.vehicle.Vehicle.pothole`.

Paper Sections 4.3–6. After the last contact point has left the pothole (time T_p), mode j
adds to contact force i the harmonic (Eqs. 28–31)

    F_c^{j,i}(t) = Re{c_ij e^{λ_j t}} = f_j^i e^{α_j t} cos(ω_j t + φ_ij),   t ≥ 0 from T_p,

with the complex amplitude c_ij = a·G_ij·D_j(v)·Φ(λ_j b/v) [N] and a = −depth (the road is
r = −depth·r̃, so a positive depth is a depression). For a repeated eigenvalue the group's
eigenvectors are summed into one c_ij before any magnitude is taken (Section 6), so amplitude,
phase and peak of such a mode describe the one physical harmonic at that λ.

Peak of one harmonic (replaces the printed Eq. 32)
--------------------------------------------------
Write c = |c| e^{iφ}, λ = α + iω = |λ| e^{iθ}, ω > 0, α < 0, θ ∈ (π/2, π). The derivative of
Re{c e^{λt}} is Re{cλ e^{λt}} = |c||λ| e^{αt} cos(ωt + φ + θ), zero at ωt + φ + θ = π/2 + kπ.
There |F| = |c| e^{αt} |sin θ| = |c| (ω/|λ|) e^{αt}, and successive extrema shrink by e^{απ/ω},
so on t ≥ 0 only the first one, t* = ((π/2 − φ − θ) mod π)/ω, and the end point t = 0 matter:

    peak = max(|Re c|, |c| (ω/|λ|) e^{α t*}).

A real (overdamped) eigenvalue gives F = Re{c} e^{λt}, monotonic: peak = |Re c| at t = 0.
(The printed Eq. 32 uses ξ = arctan(ω/α) inconsistently with its t* and omits e^{αt*} from one
branch; this derivation is checked against dense sampling in the tests.)

Units: forces N, times s, depth/width m, speed m/s.
"""

from __future__ import annotations

import numpy as np

from dafgen.checks import finite_array, positive
from dafgen.vehicle.harmonics import signed_extremes

__all__ = ["PotholeResponse", "harmonic_peak", "resolve_shape", "total_peak", "signed_extremes"]



def resolve_shape(shape, need=("phi",)):
    """A DAF module from a library name (``dafgen.daf``) or an object with the attributes."""
    if isinstance(shape, str):
        from dafgen.library import daf

        shape = daf(shape)
    missing = [a for a in need if not callable(getattr(shape, a, None))]
    if missing:
        raise ValueError(
            f"shape must be a library shape name or a generated DAF module with "
            f"{', '.join(need)}; {shape!r} lacks {', '.join(missing)}"
        )
    return shape


_BLOCK = 131072  # harmonics per block in harmonic_peak (temporaries stay in L2 cache)


def harmonic_peak(c, lam):
    """max_{t ≥ 0} |Re{c e^{λt}}| in closed form, and the time where it occurs.

    ``c`` [N] and ``lam`` [rad/s] broadcast; Re λ < 0. Returns (peak [N], t_peak [s]).
    When ``lam`` is one value per mode along the last axis of ``c`` (the vehicle case) the
    per-mode constants are computed once and ``c`` is processed in cache-sized blocks.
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


_MAX_TIME_SCALE = 1e12
"""Largest accepted b/v and T_p [s]: beyond it (e.g. a speed of 1e-300 m/s) the passage
lasts longer than 3e4 years and the event's time grid is meaningless in floating point."""


MIN_WIDTH = 1e-6
"""Narrowest accepted feature width b [m]. Below a micrometre the point-contact road slope
(depth/b) and the sample positions (v t − l)/b leave floating point (found by a property
test: b = 1e-236 m gave NaN fractions s), and no tire or profile resolves such a feature."""


def _check_time_scales(width, speed, axle_positions):
    """Refuse b < MIN_WIDTH, and b/v or T_p = (b + l_m)/v that are not finite or exceed
    _MAX_TIME_SCALE [s]."""
    if np.any(width < MIN_WIDTH):
        b_k = float(np.min(width))
        raise ValueError(f"width must be ≥ {MIN_WIDTH:g} m (a narrower feature has no physical "
                         f"meaning for a tire and leaves floating point); got {b_k:g} m")
    l_m = float(np.max(axle_positions)) if np.size(axle_positions) else 0.0
    with np.errstate(over="ignore", divide="ignore"):
        tp = (width + l_m) / speed
    if np.all(np.isfinite(tp)) and np.all(tp <= _MAX_TIME_SCALE):
        return
    bad = ~(np.isfinite(tp) & (tp <= _MAX_TIME_SCALE))
    b_k = np.broadcast_to(width, bad.shape)[bad].flat[0].item()
    v_k = np.broadcast_to(speed, bad.shape)[bad].flat[0].item()
    raise ValueError(
        f"speed v = {v_k:g} m/s is too small for width b = {b_k:g} m: the passage time "
        f"T_p = (b + l_m)/v must be ≤ {_MAX_TIME_SCALE:g} s (finite in floating point); "
        "use a realistic speed")


MAX_EVENT_SAMPLES = 2e7
"""Largest number of samples the whole-event search may need for one case (the engine takes
8 per period of the fastest mode wherever a contact is on a feature, dafgen.vehicle.event): beyond
it (e.g. a 0.5 m pothole at 1e-5 m/s) the case is refused instead of exhausting memory."""


def _check_event_samples(w):
    """Refuse a whole event whose on-feature sampling would exceed MAX_EVENT_SAMPLES."""
    lam_max = float(np.max(np.abs(w.terms.lam)))
    ev = w.event_times()
    on_time = np.sum(np.diff(ev, axis=1), axis=1)  # upper bound of the on-feature time [s]
    need = on_time * 8 * lam_max / (2 * np.pi)
    k = int(np.argmax(need))
    if need[k] > MAX_EVENT_SAMPLES:
        raise ValueError(
            f"the whole event of case {k} lasts {on_time[k]:.3g} s: searching it needs about "
            f"{need[k]:.3g} samples (8 per period of the fastest mode, "
            f"{lam_max / (2 * np.pi):.3g} Hz), more than MAX_EVENT_SAMPLES = "
            f"{MAX_EVENT_SAMPLES:g}: the speed is too small for this "
            "width (raise the speed; the after-passage harmonics are still available)")


class PotholeResponse:
    """Harmonics of the tire forces after one or many potholes (arrays broadcast).

    With B = broadcast(depth, width, speed).shape, m contacts and p modes:

    - ``complex_amplitude`` (B + (m, p)) [N]: c_ij = a G_ij D_j(v) Φ(λ_j b/v), a = −depth;
    - ``amplitude`` (B + (m, p)) [N]: f_j^i = |c_ij| (Eq. 30);
    - ``phase`` (B + (m, p)) [rad]: φ_ij = arg c_ij ∈ (−π, π] (Eq. 31);
    - ``peak`` (B + (m, p)) [N]: max_{t ≥ T_p} |F_c^{j,i}(t)|, closed form (module doc);
    - ``peak_time`` (B + (m, p)) [s]: where that peak occurs, measured from T_p;
    - ``total_peak`` (B + (m,)) [N]: max_{t ≥ T_p} |F_c^i(t)| of the summed force;
    - ``total_peak_time`` (B + (m,)) [s]: where it occurs, from T_p;
    - ``passage_time`` (B) [s]: T_p = (b + l_m)/v, when the last contact leaves the pothole;
    - ``contact_force(t)`` (B + t.shape + (m,)) [N]: F_c(t) summed over modes, t ≥ 0 from T_p.

    ``eigenvalues`` (p,) [rad/s] are the vehicle's, in the same mode order.
    """

    def __init__(self, vehicle, shape, depth, width, speed, workers=None):
        self.shape = resolve_shape(shape)
        self.workers = _check_workers(workers)
        self.depth = finite_array("depth", depth)
        self.width = positive("width", width)
        self.speed = positive("speed", speed)
        self.eigenvalues = vehicle.eigenvalues
        self.axle_positions = vehicle.axle_positions
        lam = self.eigenvalues
        self.batch_shape = np.broadcast_shapes(self.depth.shape, self.width.shape,
                                               self.speed.shape)
        _check_time_scales(self.width, self.speed, self.axle_positions)
        gamma = lam * (self.width / self.speed)[..., None]
        Phi = np.asarray(self.shape.phi(gamma), dtype=complex)
        end_level = float(getattr(self.shape, "END_LEVEL", 0.0))
        if end_level != 0.0:
            Phi = Phi + end_level  # after a step: D·(Φ + E), docs/whole_event.md
        GD = vehicle.GD(self.speed)
        if self.depth.ndim == 0:   # one depth: a = −depth folded into the small GD factor
            GD = GD * (-float(self.depth))
            aPhi = Phi
        else:
            aPhi = Phi * (-self.depth)[..., None]  # a·Φ, batch + (p,), a = −depth
        c = GD * aPhi[..., None, :]
        # c is finite when both factors are and their magnitudes cannot overflow the product
        # (checking the factors costs far less than a pass over c); otherwise c itself
        # (max of |Re|, |Im| over aPhi: NaN or inf anywhere makes it non-finite; √2 times it
        # bounds |aPhi|)
        a_max = float(np.max(np.abs(np.ascontiguousarray(aPhi).view(float)), initial=0.0))
        cheap_ok = (np.all(np.isfinite(GD)) and np.isfinite(a_max)
                    and float(np.max(np.abs(GD), initial=0.0)) * 2.0 * a_max < 1e300)
        if not cheap_ok and not np.all(np.isfinite(c)):
            bad = np.argwhere(~np.isfinite(np.broadcast_to(c, self.batch_shape + c.shape[-2:])))
            k = tuple(bad[0][:-2])
            b_k = np.broadcast_to(self.width, self.batch_shape)[k].item()
            v_k = np.broadcast_to(self.speed, self.batch_shape)[k].item()
            raise ValueError(
                f"the harmonic amplitudes are not finite for width b = {b_k:g} m, speed "
                f"v = {v_k:g} m/s (b/v = {b_k / v_k:.3g} s, max|γ| = "
                f"{np.max(np.abs(lam)) * b_k / v_k:.3g}): this case is outside what the "
                "shape's Φ and the modes can represent in floating point; refused rather than "
                "returning NaN")
        out_shape = self.batch_shape + GD.shape[-2:]
        self.complex_amplitude = np.broadcast_to(c, out_shape)
        self._cache = {}
        self._vehicle = vehicle
        self.static_load = vehicle.static_load

    # -------------------------------------------------------------- per harmonic
    @property
    def amplitude(self):
        """f_j^i = |c_ij| [N] (Eq. 30)."""
        return np.abs(self.complex_amplitude)

    @property
    def phase(self):
        """φ_ij = arg c_ij [rad] (Eq. 31); F^{j,i} = f e^{αt} cos(ωt + φ)."""
        return np.angle(self.complex_amplitude)

    def _peaks(self, want_time=True):
        """(peak, peak_time) per harmonic; with ``want_time`` False the time may be None."""
        if "peak" not in self._cache and not ("peak_only" in self._cache and not want_time):
            c, lam = self.complex_amplitude, self.eigenvalues
            veh = self._vehicle
            simple = (np.all(veh.multiplicity == 1) and np.all(lam.imag >= 0)
                      and c.ndim >= 2 and c.shape[-1] == lam.size)
            if simple:  # every contact's harmonic of a mode in phase up to arg G (factored)
                G = np.asarray(veh.modal_terms().G, dtype=complex)
                pk, tk = _harmonic_peak_factored(np.ascontiguousarray(c), lam, G, want_time)
            else:
                pk, tk = harmonic_peak(c, lam)
            if tk is None:
                self._cache["peak_only"] = pk
                return pk, None
            self._cache["peak"] = (pk[()], tk[()])
        if not want_time and "peak" not in self._cache:
            return self._cache["peak_only"], None
        return self._cache["peak"]

    @property
    def peak(self):
        """max_{t ≥ T_p} |F_c^{j,i}(t)| [N] per harmonic (closed form, module doc)."""
        return self._peaks(want_time=False)[0]

    @property
    def peak_time(self):
        """Time after T_p [s] of each harmonic's peak (0 when it is at T_p)."""
        return self._peaks()[1]

    @property
    def passage_time(self):
        """T_p = (b + l_m) / v [s]."""
        return np.broadcast_to((self.width + self.axle_positions[-1]) / self.speed,
                               self.batch_shape)

    # -------------------------------------------------------------- summed force
    def contact_force(self, t):
        """F_c(t) [N] summed over modes, at times ``t`` [s] ≥ 0 measured from T_p.

        Shape: batch + t.shape + (m,). (During the passage, t < 0, the harmonic form does not
        hold, paper footnote 1, so negative times are rejected.)
        """
        t = finite_array("t", t)
        if np.any(t < 0):
            raise ValueError("contact_force(t) is valid only after the pothole: t is measured "
                             "from T_p and must be ≥ 0")
        E = np.exp(np.multiply.outer(t, self.eigenvalues))  # t.shape + (p,)
        c = self.complex_amplitude
        m, p = c.shape[-2:]
        cb = c.reshape(-1, m, p)
        Ef = E.reshape(-1, p)
        F = np.einsum("bmp,tp->btm", cb.real, Ef.real) - np.einsum("bmp,tp->btm", cb.imag,
                                                                    Ef.imag)
        return F.reshape(self.batch_shape + t.shape + (m,))

    def _total(self):
        if "total" not in self._cache:
            c = self.complex_amplitude
            m, p = c.shape[-2:]
            val, tim = total_peak(c.reshape(-1, p), self.eigenvalues)
            self._cache["total"] = (val.reshape(self.batch_shape + (m,)),
                                    tim.reshape(self.batch_shape + (m,)))
        return self._cache["total"]

    @property
    def total_peak(self):
        """max_{t ≥ T_p} |F_c^i(t)| [N] of the force summed over modes, shape batch + (m,).

        Numerical (:mod:`dafgen.vehicle.harmonics`): samples at 16 points per period of the fastest
        mode still significant (multi-rate) until the envelope bound Σ_j |c_ij| e^{α_j t}
        falls below the best value found (so no later maximum is missed), then refines every
        sampled local extremum that could be the global one by Newton's method on dF/dt = 0.
        The result is the exact maximum to ~1e-12 relative (tested against dense sampling to
        1e-9). This is the peak AFTER T_p only; see ``event_peak`` for the whole event.
        """
        return self._total()[0]

    @property
    def total_peak_time(self):
        """Time after T_p [s] at which ``total_peak`` occurs."""
        return self._total()[1]


    # -------------------------------------------------------------- the whole event
    def _whole(self):
        if "whole" not in self._cache:
            from dafgen.vehicle.event import Feature, WholeEvent, check_event_shape

            check_event_shape(self.shape)
            B = self.batch_shape
            a = np.broadcast_to(-self.depth, B).ravel()
            b = np.broadcast_to(self.width, B).ravel()
            v = np.broadcast_to(self.speed, B).ravel()
            feat = Feature(np.zeros(a.size), a, b, self.shape)
            self._cache["whole"] = WholeEvent(self._vehicle.modal_terms(), [feat], v)
        return self._cache["whole"]

    def force(self, t):
        """Dynamic contact force F [N] at times ``t`` [s] measured from the moment the FIRST
        contact enters the pothole (t = 0), for every t ≥ 0: before a contact enters, during
        each contact's passage and after. Shape batch + t.shape + (m,).

        F is Eq. (2), positive when the tire unloads (wheel load = static_load − F). Compare
        :meth:`contact_force`, whose t is measured from T_p (the last exit):
        ``force(T_p + τ) == contact_force(τ)``. Where F jumps (a slope jump at an edge, C_int ≠
        0) the right-hand limit is returned.
        """
        t = finite_array("t", t)
        if np.any(t < 0):
            raise ValueError("force(t): t is measured from the moment the first contact enters "
                             "the pothole and must be ≥ 0 s")
        w = self._whole()
        tt = np.broadcast_to(t.reshape(-1), (w.N, t.size))
        F = w.force(np.ascontiguousarray(tt))
        return F.reshape(self.batch_shape + t.shape + (F.shape[-1],))

    def _event(self):
        if "event" not in self._cache:
            w = self._whole()
            _check_event_samples(w)
            self._cache["event"] = self._combine(w)
        return self._cache["event"]

    def _combine(self, w):
        """combine_event(w), in ``workers`` processes when asked and worth it."""
        workers = _event_workers(getattr(self, "workers", 1), getattr(w, "N", None))
        return _combine_event_parallel(self, workers) if workers > 1 else combine_event(w)

    def _event_subset(self, idx):
        """combine_event of the flat cases ``idx`` alone (a task of the parallel search)."""
        from dafgen.vehicle.event import Feature, WholeEvent

        B = self.batch_shape
        a = np.broadcast_to(-self.depth, B).ravel()[idx]
        b = np.broadcast_to(self.width, B).ravel()[idx]
        v = np.broadcast_to(self.speed, B).ravel()[idx]
        feat = Feature(np.zeros(a.size), a, b, self.shape)
        return combine_event(WholeEvent(self._vehicle.modal_terms(), [feat], v))

    def _shaped(self, x):
        return x.reshape(self.batch_shape + x.shape[1:])

    def _abs_pick(self, prefix=""):
        e = self._event()
        hi, lo = e[prefix + "max"], e[prefix + "min"]
        use_hi = hi >= -lo
        return use_hi, np.where(use_hi, hi, -lo), np.where(use_hi, e[prefix + "max_t"],
                                                          e[prefix + "min_t"])

    @property
    def event_peak(self):
        """sup over t ≥ 0 of |F| [N] per contact over the whole event (during and after every
        passage; one-sided limits at slope jumps count), shape batch + (m,).

        With undamped modes (Re λ = 0) the after-T_p part is the sum bound of the undamped
        harmonics (see :func:`_signed_extremes_any`: approached as t → ∞, time inf)."""
        return self._shaped(self._abs_pick()[1])

    @property
    def event_peak_time(self):
        """Time [s] of ``event_peak``, measured from the first contact's entry (t = 0)."""
        return self._shaped(self._abs_pick()[2])

    @property
    def event_peak_contact(self):
        """Where ``event_peak`` is: the index (0-based) of the lowest-numbered contact on the
        pothole at that time, or −1 if no contact is on it (between passages or after T_p)."""
        e = self._event()
        use_hi = self._abs_pick()[0]
        return self._shaped(np.where(use_hi, e["max_on"], e["min_on"]))

    @property
    def event_peak_after(self):
        """True where ``event_peak`` occurs after T_p (after the last contact left)."""
        e = self._event()
        use_hi = self._abs_pick()[0]
        return self._shaped(np.where(use_hi, e["max_after"], e["min_after"]))

    @property
    def event_peak_where(self):
        """Text per contact: "during the passage of contact k" (1-based), "after the passage
        (t > T_p)" or "between passages (no contact on the pothole)"."""
        on = self.event_peak_contact
        after = self.event_peak_after
        out = np.empty(on.shape, dtype=object)
        for idx in np.ndindex(on.shape):
            if on[idx] >= 0:
                out[idx] = f"during the passage of contact {on[idx] + 1}"
            elif after[idx]:
                out[idx] = "after the passage (t > T_p)"
            else:
                out[idx] = "between passages (no contact on the pothole)"
        return out

    @property
    def passage_peak(self):
        """sup of |F| [N] over the times some contact is on the pothole, batch + (m,)."""
        return self._shaped(self._abs_pick("passage_")[1])

    @property
    def passage_peak_time(self):
        """Time [s] of ``passage_peak``, from the first contact's entry."""
        return self._shaped(self._abs_pick("passage_")[2])

    @property
    def after_peak(self):
        """max over t ≥ T_p of |F| [N] (the same as ``total_peak``), batch + (m,)."""
        return self.total_peak

    @property
    def max_force(self):
        """sup over the event of the signed F [N] (largest unloading), batch + (m,)."""
        return self._shaped(self._event()["max"])

    @property
    def min_force(self):
        """inf over the event of the signed F [N] (largest extra compression), batch + (m,)."""
        return self._shaped(self._event()["min"])

    def _static(self):
        if self.static_load is None:
            raise ValueError(
                "loads need the vehicle's static wheel load: build it with "
                "Vehicle(..., static_load=[N per contact]) or static_load=\"gravity\" with "
                "vertical_dofs=[...], or add static_load = [...] to the TOML vehicle file")
        return self.static_load

    @property
    def max_load(self):
        """Largest wheel load over the event [N] = static_load − min F (positive pressing on
        the road), batch + (m,)."""
        return self._static() - self.min_force

    @property
    def max_load_time(self):
        """Time [s] of ``max_load``, from the first contact's entry."""
        self._static()
        return self._shaped(self._event()["min_t"])

    @property
    def min_load(self):
        """Smallest wheel load over the event [N] = static_load − max F; < 0 means the tire
        would have to pull on the road: it lifts off. Shape batch + (m,)."""
        return self._static() - self.max_force

    @property
    def min_load_time(self):
        """Time [s] of ``min_load``, from the first contact's entry."""
        self._static()
        return self._shaped(self._event()["max_t"])

    @property
    def lift_off(self):
        """True where ``min_load`` < 0: the tire leaves the road somewhere in the event, and the
        linear point-contact model (which assumes contact) is not valid from there on."""
        return self.min_load < 0

    @property
    def load_ratio(self):
        """max_load / static_load (the peak load ratio, impact factor), batch + (m,)."""
        return self.max_load / self._static()


_UNDAMPED_TAIL = 1e-13
"""With undamped and damped modes together, the damped part is followed until its envelope
is below this fraction of |offset| + Σ|c| (then only the undamped sum bound remains)."""


MIN_CASES_PER_WORKER = 2000
"""Fewest cases per process of the parallel whole-event search (``workers=``): below it
starting the processes costs more than it saves, and the search runs in this process."""


TASK_CASES = 25_000
"""Most cases per task of the parallel search (bounded memory per process)."""


def _check_workers(workers):
    """``workers``: None or 1 (this process), or an int ≥ 1 of processes for the whole-event
    search of many cases."""
    if workers is None:
        return 1
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ValueError(f"workers must be an integer ≥ 1 (processes for the whole-event "
                         f"search); got {workers!r}")
    return int(workers)


def _event_workers(workers, n_cases):
    import multiprocessing

    if workers <= 1 or n_cases is None or "fork" not in multiprocessing.get_all_start_methods():
        return 1   # (without fork the search stays in this process)
    return max(1, min(workers, n_cases // MIN_CASES_PER_WORKER))


_FORK_JOBS = {}
"""Results being searched in forked processes, by key: a forked process inherits them, so
nothing (shape modules, roads, vehicles) has to be pickled; only the results come back."""


def _fork_task(key, idx):
    return _FORK_JOBS[key]._event_subset(idx)


def _combine_event_parallel(res, workers):
    """combine_event over the cases of ``res`` (a PotholeResponse or RoadResponse) in
    ``workers`` forked processes: case k goes to task k mod T (T tasks of ≤ TASK_CASES
    cases: the cost of a case grows with b/v, so contiguous chunks of a width × speed grid
    would give one process most of the work), the tasks run as processes free up, and the
    results are joined back in case order. Every case is searched by the same code as in
    one process; the results agree to rounding (≤ 1e-13 relative: the search's internal
    blocks depend on the batch)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    n = int(np.prod(res.batch_shape))
    tasks = max(workers, -(-n // TASK_CASES))
    picks = [np.arange(k, n, tasks) for k in range(tasks)]
    key = id(res)
    _FORK_JOBS[key] = res
    # one task per worker: this process takes the first itself (one fork fewer, its caches
    # warm); more tasks than workers: all go to the pool, which balances them
    here = tasks == workers
    try:
        ctx = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(max_workers=workers - here, mp_context=ctx) as pool:
            futs = [pool.submit(_fork_task, key, i) for i in picks[here:]]
            first = [res._event_subset(picks[0])] if here else []
            parts = first + [f.result() for f in futs]   # in task order
    finally:
        _FORK_JOBS.pop(key, None)
    out = {}
    for name in parts[0]:
        first = parts[0][name]
        arr = np.empty((n,) + first.shape[1:], dtype=first.dtype)
        for i, part in zip(picks, parts):
            arr[i] = part[name]
        out[name] = arr
    return out


def combine_event(w):
    """The whole-event extremes of an engine ``w`` (WholeEvent or ProfileEvent): the window
    [0, T_end] from ``w.extremes()``, then the after-T_end harmonics, a dict of (N, m) arrays
    (max/min [N] with _t [s from t = 0], _on, _after; passage_max/min with _t).

    After T_end, |F − offset| ≤ Σ|c| (Re λ ≤ 0, τ ≥ 0): rows where offset ± Σ|c| cannot beat
    the window's extreme keep it without a search; the others are searched with the window's
    extremes as floors (only a better value must be exact)."""
    ext = w.extremes()  # (undamped modes: stretches between contacts are finite)
    c, off = w.after_terms()
    N, m, p = c.shape
    env = np.sum(np.abs(c), axis=-1)
    need = ((off + env) > ext["window_max"]) | ((off - env) < ext["window_min"])
    fmax, fmin = np.full(N * m, -np.inf), np.full(N * m, np.inf)
    tmax, tmin = np.zeros(N * m), np.zeros(N * m)
    rows = np.flatnonzero(need.ravel())
    if rows.size:
        found = _signed_extremes_any(
            c.reshape(-1, p)[rows], w.terms.lam, off.reshape(-1)[rows],
            floor_hi=ext["window_max"].reshape(-1)[rows],
            floor_lo=ext["window_min"].reshape(-1)[rows])
        fmax[rows], tmax[rows], fmin[rows], tmin[rows] = found
    t_end = w.end_time()[:, None]
    after = dict(max=fmax.reshape(N, m), max_t=tmax.reshape(N, m) + t_end,
                 min=fmin.reshape(N, m), min_t=tmin.reshape(N, m) + t_end)
    r = {}
    for name, better in (("max", np.greater), ("min", np.less)):
        win, win_t = ext["window_" + name], ext["window_" + name + "_t"]
        use_after = better(after[name], win)
        r[name] = np.where(use_after, after[name], win)
        r[name + "_t"] = np.where(use_after, after[name + "_t"], win_t)
        r[name + "_on"] = np.where(use_after, -1, ext["window_" + name + "_on"])
        r[name + "_after"] = use_after
        r["passage_" + name] = ext["passage_" + name]
        r["passage_" + name + "_t"] = ext["passage_" + name + "_t"]
    return r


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
    """max_{t ≥ 0} |Re Σ_j c_j e^{λ_j t}| per row of ``c`` (N, p); returns (value, time).

    The larger of the signed extremes of :func:`dafgen.vehicle.harmonics.signed_extremes`. A vehicle
    with undamped modes only (Re λ = 0) gets the sum bound Σ|c_j| with time inf, one with
    undamped and damped modes the larger of the searched early extreme and the undamped
    sum bound (see _signed_extremes_any); one undamped mode alone: its amplitude, attained.
    """
    del chunk
    fmax, tmax, fmin, tmin = _signed_extremes_any(np.asarray(c, dtype=complex), lam)
    use_max = fmax >= -fmin
    return np.where(use_max, fmax, -fmin), np.where(use_max, tmax, tmin)
