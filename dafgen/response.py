"""Tyre forces after a pothole: the result of :meth:`dafgen.vehicle.Vehicle.pothole`.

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

__all__ = ["PotholeResponse", "harmonic_peak", "resolve_shape"]

_SAMPLES_PER_PERIOD = 32
_NEWTON_STEPS = 8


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


def harmonic_peak(c, lam):
    """max_{t ≥ 0} |Re{c e^{λt}}| in closed form, and the time where it occurs.

    ``c`` [N] and ``lam`` [rad/s] broadcast; Re λ < 0. Returns (peak [N], t_peak [s]).
    """
    c = np.asarray(c, dtype=complex)
    lam = np.asarray(lam, dtype=complex)
    if np.any(lam.imag < 0):
        # Re{c e^{λt}} = Re{c̄ e^{λ̄t}}: work with Im λ ≥ 0.
        flip = lam.imag < 0
        c = np.where(flip, c.conj(), c)
        lam = np.where(flip, lam.conj(), lam)
    omega = lam.imag
    osc = omega > 0
    inv_omega = np.where(osc, 1.0 / np.where(osc, omega, 1.0), 0.0)
    ratio = omega / np.abs(lam)  # sin θ, 0 for a real mode
    # ω t* = (π/2 − θ − φ) mod π; π/2 − θ ∈ (−π/2, 0] and φ ∈ (−π, π], so at most two
    # additions of π bring it into [0, π).
    x = np.asarray(np.arctan2(c.imag, c.real))
    np.subtract(0.5 * np.pi - np.angle(lam), x, out=x)
    x += np.pi * (x < 0)
    x += np.pi * (x < 0)
    x *= inv_omega  # t*  (0 for a real mode)
    t_star = x
    later = np.asarray(np.exp(lam.real * t_star))
    later *= np.abs(c)
    later *= ratio
    at_zero = np.abs(c.real)
    use_later = later > at_zero
    peak = np.where(use_later, later, at_zero)
    t_star *= use_later
    return peak[()], t_star[()]


class PotholeResponse:
    """Harmonics of the tyre forces after one or many potholes (arrays broadcast).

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

    def __init__(self, vehicle, shape, depth, width, speed):
        self.shape = resolve_shape(shape)
        self.depth = finite_array("depth", depth)
        self.width = positive("width", width)
        self.speed = positive("speed", speed)
        self.eigenvalues = vehicle.eigenvalues
        self.axle_positions = vehicle.axle_positions
        lam = self.eigenvalues
        self.batch_shape = np.broadcast_shapes(self.depth.shape, self.width.shape,
                                               self.speed.shape)
        gamma = lam * (self.width / self.speed)[..., None]
        Phi = np.asarray(self.shape.phi(gamma), dtype=complex)
        GD = vehicle.GD(self.speed)
        aPhi = Phi * (-self.depth)[..., None]  # a·Φ, batch + (p,), a = −depth
        c = GD * aPhi[..., None, :]
        out_shape = self.batch_shape + GD.shape[-2:]
        self.complex_amplitude = np.broadcast_to(c, out_shape)
        self._cache = {}

    # -------------------------------------------------------------- per harmonic
    @property
    def amplitude(self):
        """f_j^i = |c_ij| [N] (Eq. 30)."""
        return np.abs(self.complex_amplitude)

    @property
    def phase(self):
        """φ_ij = arg c_ij [rad] (Eq. 31); F^{j,i} = f e^{αt} cos(ωt + φ)."""
        return np.angle(self.complex_amplitude)

    def _peaks(self):
        if "peak" not in self._cache:
            self._cache["peak"] = harmonic_peak(self.complex_amplitude, self.eigenvalues)
        return self._cache["peak"]

    @property
    def peak(self):
        """max_{t ≥ T_p} |F_c^{j,i}(t)| [N] per harmonic (closed form, module doc)."""
        return self._peaks()[0]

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

        Numerical: samples at 32 points per period of the fastest mode (2π/max|λ|) until the
        envelope bound Σ_j |c_ij| e^{α_j t} falls below the best value found (so no later
        maximum is missed), then refines every sampled local maximum that could be the global
        one by Newton's method on dF/dt = 0. The result is the exact maximum to ~1e-12
        relative (it is tested against dense sampling to 1e-9).
        """
        return self._total()[0]

    @property
    def total_peak_time(self):
        """Time after T_p [s] at which ``total_peak`` occurs."""
        return self._total()[1]


def _series(c, lam, t, order=0):
    """Re Σ_j c_j λ_j^order e^{λ_j t} for rows c (N, p) and times t (N,) or (N, T)."""
    w = lam**order
    if t.ndim == 1:
        return np.real(np.sum(c * w * np.exp(t[:, None] * lam), axis=-1))
    E = np.exp(t[..., None] * lam)  # (N, T, p)
    return np.real(np.einsum("np,ntp->nt", c * w, E))


def total_peak(c, lam, chunk=1024):
    """max_{t ≥ 0} |Re Σ_j c_j e^{λ_j t}| per row of ``c`` (N, p); returns (value, time)."""
    c = np.asarray(c, dtype=complex)
    lam = np.asarray(lam, dtype=complex)
    N = c.shape[0]
    value = np.empty(N)
    when = np.empty(N)
    for s in range(0, N, chunk):
        value[s:s + chunk], when[s:s + chunk] = _total_peak_chunk(c[s:s + chunk], lam)
    return value, when


def _total_peak_chunk(c, lam):
    N, p = c.shape
    h = 2 * np.pi / (_SAMPLES_PER_PERIOD * np.max(np.abs(lam)))
    block = 512
    abs_c = np.abs(c)
    alpha = lam.real
    curv = np.sum(abs_c * np.abs(lam) ** 2, axis=1)  # bound on |F''| for t ≥ 0
    samples = []
    best = np.abs(np.real(np.sum(c, axis=1)))  # value at t = 0
    t0 = 0.0
    while True:
        tb = t0 + h * np.arange(block + 1)
        E = np.exp(np.multiply.outer(tb, lam))  # (block+1, p)
        F = c.real @ E.real.T - c.imag @ E.imag.T  # (N, block+1)
        samples.append(F if t0 == 0.0 else F[:, 1:])
        best = np.maximum(best, np.max(np.abs(F), axis=1))
        t0 = tb[-1]
        envelope = abs_c @ np.exp(alpha * t0)
        if np.all(envelope <= best) or t0 * np.min(-alpha) > 50:
            break
    A = np.abs(np.concatenate(samples, axis=1))
    # candidate local maxima: within the sampling error of the best sample
    thr = best - 0.125 * curv * h * h
    locmax = np.zeros_like(A, dtype=bool)
    locmax[:, 1:-1] = (A[:, 1:-1] >= A[:, :-2]) & (A[:, 1:-1] >= A[:, 2:])
    locmax[:, 0] = A[:, 0] >= A[:, 1]
    locmax &= A >= thr[:, None]
    rows, ks = np.nonzero(locmax)
    t = ks * h
    lo, hi = np.maximum(t - h, 0.0), t + h
    cr = c[rows]
    for _ in range(_NEWTON_STEPS):
        d1 = _series(cr, lam, t, 1)
        d2 = _series(cr, lam, t, 2)
        step = np.where(d2 != 0, -d1 / np.where(d2 != 0, d2, 1.0), 0.0)
        t = np.clip(t + step, lo, hi)
    val = np.abs(_series(cr, lam, t, 0))
    sampled = A[rows, ks]
    better = val >= sampled
    val = np.where(better, val, sampled)
    t = np.where(better, t, ks * h)
    value = np.zeros(N)
    when = np.zeros(N)
    order = np.lexsort((val, rows))  # per row, the largest last
    last = np.r_[rows[order][1:] != rows[order][:-1], True]
    sel = order[last]
    value[rows[sel]] = val[sel]
    when[rows[sel]] = t[sel]
    return value, when
