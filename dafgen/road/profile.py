"""Measured road profiles as exact DAF features: ``dafgen.Profile``.

A profile is a list of samples (x_k, z_k), k = 0 … N: positions x [m], strictly increasing,
and road heights z [m], **up positive** (a pothole is negative z; note that a library
shape's ``depth`` > 0 is a depression, r = −depth·r̃). Between samples the road is the
piecewise-linear interpolant. The forces are exact for that interpolant: Φ and the partial
Φ of a piecewise-linear r̃ have a closed form per segment (below); no quadrature, no time
stepping.

Feature interface (what the event engine uses; the same as a generated shape module)
-----------------------------------------------------------------------------------
A profile is the feature (x0, a, b, profile) with start x0 = x[0] [m], width
b = x[N] − x[0] [m], scale a = ``SCALE`` = 1 m, and on ξ = (x − x0)/b ∈ [0, 1]

    r̃(ξ) = (z(x0 + bξ) − z[0]) / a        (so the road is r = a·r̃ = z − z[0], in metres).

The profile is taken **relative to its first sample**: the vehicle stands at rest on the
level z[0] before the profile starts, and r̃(0) = 0 as the engine requires. The end level
``END_LEVEL`` = r̃(1) = z[N] − z[0] [m] need not be 0 (a profile may end higher or lower;
the forces then decay to the static load at the new level). ``BREAKPOINTS`` = every ξ_k
(0.0 and 1.0 included): the slope of the interpolant jumps at every sample.

- ``phi(gamma)``: Φ(γ) = γ ∫₀¹ e^{γ(1−ξ)} r̃(ξ) dξ (paper Eq. 13), complex γ of any shape;
- ``phi_partial(gamma, s)``: Φ(γ, s) = γ ∫₀^s e^{γ(s−ξ)} r̃(ξ) dξ, γ broadcast against
  s ∈ [0, 1];
- ``phi_nodes(gamma)``: Φ(γ, ξ_k) at every sample, shape gamma.shape + (N + 1,);
- ``shape(xi)``, ``slope(xi)``: r̃ and dr̃/dξ (right-hand at a sample, left-hand at ξ = 1).
  Outside [0, 1] the road keeps its end levels: r̃ = 0 for ξ < 0, END_LEVEL for ξ > 1;
  the slope is 0 there.

Closed form per segment
-----------------------
On segment k (ξ_k ≤ ξ ≤ ξ_{k+1}, h_k = ξ_{k+1} − ξ_k, values y_k = r̃(ξ_k), Δy_k =
y_{k+1} − y_k), with u = ξ_{k+1} − ξ,

    γ ∫_{ξ_k}^{ξ_{k+1}} e^{γ(ξ_{k+1}−ξ)} r̃(ξ) dξ = T_k(γ) = z [y_k φ₁(z) + Δy_k φ₂(z)],  z = γ h_k,

with the exponential-integrator functions φ₁(z) = (e^z − 1)/z, φ₂(z) = (e^z − 1 − z)/z²
(Taylor series for |z| < 1, where the quotients cancel; ``expm1`` beyond). So the node
values obey the exact recursion

    Φ(γ, ξ_{k+1}) = e^{γ h_k} Φ(γ, ξ_k) + T_k(γ),     Φ(γ, 0) = 0,

and inside a segment Φ(γ, ξ_k + δ) = e^{γδ} Φ(γ, ξ_k) + γδ [y_k φ₁(γδ) + (r̃(ξ_k + δ) − y_k) φ₂(γδ)].
Each segment's removable point (γ h_k → 0) is handled inside φ₁, φ₂; nothing divides by γ.
A sweep over the samples costs O(N) per γ (vectorised over all γ at once, then a gather
for the requested s), so ``phi_partial`` with γ shaped (N_v, 1, p) against s shaped
(N_v, K, 1) costs O(N_v·p·(N + K)).

Accuracy guarantee
------------------
For Re γ ≤ 0 every factor |e^{γh}| ≤ 1, so the sweep never amplifies an earlier rounding
error. Writing A(γ, s) = Σ_k |T_k(γ)|·|e^{γ(s − ξ_{k+1})}| over the segments before s (the
sum of the absolute segment contributions, a partial segment included), the computed value
satisfies |Φ̂ − Φ| ≤ c·n·ε·A in the worst case, n = number of segments swept (the classic
bound for recursive summation; rounding errors add like a random walk in practice). The
tests measure it against mpmath (exact integration of each linear segment at raised
precision): see ``tests/test_profile.py`` and the README section "Real roads". A(γ, s) ≤
|γ|·s·max|r̃| for Re γ ≤ 0, and for a profile that does not change sign (a pothole on a
level road) A = |Φ| at γ = 0⁻, i.e. the result is then relatively accurate for small |γ|.
Cancellation between segments can only come from the data (a profile with both signs, or
large |γ| on the imaginary axis); the error is then small relative to A, not to |Φ|.

Measured (tests/test_profile.py, mpmath at 40–60 digits): ≤ 1.9 ε·A with 10⁴ segments,
equally or unequally spaced; the tests assert ≤ 16 ε·A.

Moving averages (tire footprint)
--------------------------------
:meth:`Profile.moving_average` returns the profile a tire of contact length L follows: the
centred average of the interpolant, piecewise *quadratic* (C¹) with breakpoints x_k ± L/2.
Its pieces r̃ = y_k + d1_k t + q_k t² (t = (ξ − ξ_k)/h_k) add the term 2 z φ₃(z)·q_k
(φ₃ = (e^z − 1 − z − z²/2)/z³) to T_k and to the partial segment; everything else is shared.

Re γ > 0 does not occur for a stable vehicle (Re λ < 0, so γ = λb/v is in the open left
half-plane). It is accepted: the recursion is still exact, the factor e^{γh} > 1 grows
the terms and their rounding errors alike (the bound relative to A still holds), and
e^{Re γ} beyond ~709 overflows to inf.

Uniform spacing: if the positions are equally spaced to rounding (|x_k − x_0 − k·Δx| ≤
64·ε·max|x|, the accuracy to which the positions are stored), the sweep uses one step
h = 1/N for every segment (one exponential per γ instead of N); the positions are then
taken as exactly x_0 + k·Δx, a change below the precision of the stored x.

Units: x, z, start, width, scale in m; γ dimensionless (λ [rad/s]·b [m]/v [m/s]).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Profile", "phi1_phi2", "SCALE"]

SCALE = 1.0
"""Scale a [m] of a profile feature: r = a·r̃, so r̃ is the height in metres above z[0]."""

_EPS = np.finfo(float).eps
_SERIES_RADIUS = 1.0
_SERIES_TERMS = 19  # 1/(19 + 2)! < 2e-20: below rounding for |z| < 1
_SWEEP_BLOCK = 8192  # γ values per sweep block (temporaries stay in cache)
_BLOCKED_MAX = 1024  # up to this many γ, blocks beat the per-sample sweep (fewer loops)
_TABLE_LIMIT = 1 << 21  # node-table entries (32 MB) below which phi_partial tabulates


def _series_coefficients(k):
    # φ_k(z) = Σ_j z^j / (j + k)!, highest power first for Horner.
    return [1.0 / math.factorial(j + k) for j in range(_SERIES_TERMS, -1, -1)]


_C1 = _series_coefficients(1)
_C2 = _series_coefficients(2)
# φ₂ for |z| < 1/2: 0.5**15/17! < 1e-19
_C2S = [1.0 / math.factorial(j + 2) for j in range(15, -1, -1)]


def phi1_phi2(z):
    """φ₁(z) = (e^z − 1)/z and φ₂(z) = (e^z − 1 − z)/z² for complex z (any shape).

    Series Σ z^j/(j+k)! for |z| < 1 (normwise error ≤ a few ε there); for |z| ≥ 1,
    φ₁ = expm1(z)/z and φ₂ = (φ₁ − 1)/z, whose cancellation is at most a factor ~3 at
    |z| = 1. φ₁(0) = 1, φ₂(0) = 1/2 exactly. Returns (φ₁, φ₂) as complex arrays.
    """
    z = np.asarray(z, dtype=complex)
    p1 = np.empty(z.shape, dtype=complex)
    p2 = np.empty(z.shape, dtype=complex)
    small = np.abs(z) < _SERIES_RADIUS
    if small.all():
        zs = z
        sel = None
    else:
        sel = small
        zs = z[small]
    if zs.size:
        a = np.full(zs.shape, _C1[0], dtype=complex)
        b = np.full(zs.shape, _C2[0], dtype=complex)
        for c1, c2 in zip(_C1[1:], _C2[1:]):
            a *= zs
            a += c1
            b *= zs
            b += c2
        if sel is None:
            p1[...] = a
            p2[...] = b
        else:
            p1[sel] = a
            p2[sel] = b
    if sel is not None:
        big = ~small
        zb = z[big]
        with np.errstate(over="ignore", invalid="ignore"):
            q1 = np.expm1(zb) / zb
            p1[big] = q1
            p2[big] = (q1 - 1.0) / zb
    return p1, p2


def _z_phi2(z, E):
    """z·φ₂(z) = (e^z − 1 − z)/z given E = expm1(z): series for |z| < 1/2, else E/z − 1."""
    small = np.abs(z) < 0.5
    if small.all():  # the usual case inside a profile segment: no gathers
        b = np.full(z.shape, _C2S[0], dtype=complex)
        for c in _C2S[1:]:
            b *= z
            b += c
        b *= z
        return b
    out = np.empty(z.shape, dtype=complex)
    zs = z[small]
    if zs.size:
        b = np.full(zs.shape, _C2S[0], dtype=complex)
        for c in _C2S[1:]:
            b *= zs
            b += c
        out[small] = zs * b
    big = ~small
    with np.errstate(over="ignore", invalid="ignore"):
        out[big] = E[big] / z[big] - 1.0
    return out


_C3S = [1.0 / math.factorial(j + 3) for j in range(17, -1, -1)]


def _z_phi3(z, zp2):
    """2·z·φ₃(z) = 2(e^z − 1 − z − z²/2)/z² given zp2 = z·φ₂(z): series for |z| < 1, else
    2(zp2/z − 1/2). (The quadratic-piece term of a segment.)"""
    out = np.zeros(z.shape, dtype=complex)
    small = np.abs(z) < 1.0
    zs = z[small]
    if zs.size:
        b = np.full(zs.shape, _C3S[0], dtype=complex)
        for c in _C3S[1:]:
            b *= zs
            b += c
        out[small] = 2.0 * zs * b
    big = ~small
    if big.any():
        with np.errstate(over="ignore", invalid="ignore"):
            out[big] = 2.0 * (zp2[big] / z[big] - 0.5)
    return out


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


def _as_samples(name, value):
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 1-D sequence of numbers [m]; got {value!r:.80}") \
            from None
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-dimensional (one value per sample); got shape "
                         f"{arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"{name}[{bad[0]}] is {float(arr[bad[0]])!r}: every sample must be "
                         f"a finite number [m] ({bad.size} non-finite value(s))")
    return arr


class Profile:
    """A measured road profile: samples (x [m], z [m], up positive), piecewise-linear between.

    Build it with :meth:`from_samples` or :meth:`read` (CSV or ERD text files). It is a
    feature for the event engine (module docstring): start ``start`` = x[0], width
    ``width`` = x[N] − x[0], scale ``SCALE`` = 1 m, r̃(ξ) = z(x[0] + width·ξ) − z[0] [m].
    The road before the profile is level at z[0] (the vehicle starts at rest there).
    """

    SCALE = SCALE

    def __init__(self, x, z, *, name=None, source=None, _pieces=None):
        x = _as_samples("x", x)
        z = _as_samples("z", z)
        if x.shape != z.shape:
            raise ValueError(f"x and z must have the same length (one height per position); "
                             f"got {x.size} positions and {z.size} heights")
        if x.size < 2:
            raise ValueError(f"a profile needs at least 2 samples (one segment); got {x.size}")
        dx = np.diff(x)
        bad = np.flatnonzero(dx <= 0)
        if bad.size:
            k = bad[0] + 1
            what = "repeated position" if dx[bad[0]] == 0 else "positions go backwards"
            raise ValueError(f"x must be strictly increasing: x[{k}] = {float(x[k])!r} m "
                             f"after x[{k - 1}] = {float(x[k - 1])!r} m ({what}; {bad.size} "
                             "such place(s))")
        self.name = name
        self.source = source
        self._x = x
        self._z = z
        self._x.setflags(write=False)
        self._z.setflags(write=False)
        n = x.size - 1
        b = x[-1] - x[0]
        if not b > 0 or not np.isfinite(b):
            raise ValueError(f"profile length x[-1] - x[0] must be a finite positive number "
                             f"[m]; got {b!r}")
        self._n = n
        self._b = float(b)
        step = b / n
        dev = np.max(np.abs(x - (x[0] + step * np.arange(n + 1))))
        self._uniform = bool(dev <= 64 * _EPS * np.max(np.abs(x)))
        if self._uniform:
            xi = np.arange(n + 1) / n
        else:
            xi = (x - x[0]) / b
        xi[0] = 0.0
        xi[-1] = 1.0
        if np.any(np.diff(xi) <= 0):
            raise ValueError("x: two positions are too close to be told apart after "
                             "normalising to the profile length (spacing below rounding)")
        self._xi = xi
        self._h = np.diff(xi)
        y = z - z[0]
        self._y = y
        if _pieces is None:
            # piecewise linear: r̃ = y_k + d1_k t on segment k, t = (ξ − ξ_k)/h_k ∈ [0, 1]
            self._dy = np.diff(y)
            self._q = None
        else:
            # piecewise quadratic (a moving average): r̃ = y_k + d1_k t + q_k t²
            slope_x, curv_x = (np.asarray(a, dtype=float) for a in _pieces)
            hx = np.diff(x)
            self._dy = slope_x * hx
            self._q = 0.5 * curv_x * hx * hx
            self._q.setflags(write=False)
        self._m = self._dy / self._h  # dr̃/dξ at the left end of each segment
        for arr in (self._xi, self._h, self._y, self._dy, self._m):
            arr.setflags(write=False)
        self.BREAKPOINTS = self._xi
        self.END_LEVEL = float(y[-1])

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_samples(cls, x, z, *, name=None):
        """Profile from positions x [m] (strictly increasing) and heights z [m] (up positive).

        At least 2 samples; NaN/inf, repeated or decreasing x raise ValueError naming the
        first offending index.
        """
        return cls(x, z, name=name, source=None)

    @classmethod
    def read(cls, path, *, units=None, channel=None, format=None):
        """Read a profile file: CSV (two columns x, z) or ERD text; see :mod:`dafgen.road.io`.

        ``units``: "m", "mm", "cm", "km", "in", "ft", or a pair (x units, z units); it must
        agree with units stated in the file's header (else ValueError). ``channel``: which
        ERD channel (1-based, default 1). ``format``: "csv" or "erd" (default: ERD if the
        first line starts with ERDFILEV2, else CSV).
        """
        from dafgen.road.io import read_profile

        return read_profile(path, units=units, channel=channel, format=format)

    def write_csv(self, path, *, header_lines=(), units="m", digits=None):
        """Write ``x, z`` columns [``units``] with ``# `` comment lines first (atomic write)."""
        from dafgen.road.io import write_csv

        write_csv(path, self, header_lines=header_lines, units=units, digits=digits)

    def write_erd(self, path, *, title="", units="mm", comments=(), digits=None):
        """Write a one-channel ERD text file (equal spacing required; atomic write)."""
        from dafgen.road.io import write_erd

        write_erd(path, self, title=title, units=units, comments=comments, digits=digits)

    # ------------------------------------------------------------------ data
    @property
    def x(self):
        """Positions [m] of the samples (read-only)."""
        return self._x

    @property
    def z(self):
        """Road heights [m] of the samples, up positive (read-only)."""
        return self._z

    @property
    def start(self):
        """x0 = x[0] [m]: where the feature starts."""
        return float(self._x[0])

    @property
    def width(self):
        """b = x[N] − x[0] [m]: the feature's length."""
        return self._b

    @property
    def n_segments(self):
        return self._n

    @property
    def uniform(self):
        """True when the samples are equally spaced (to rounding): one exponential per γ."""
        return self._uniform

    def __len__(self):
        return self._n + 1

    def __repr__(self):
        label = f" {self.name!r}" if self.name else ""
        return (f"<Profile{label}: {self._n + 1} samples, x {self.start:g}…"
                f"{self.start + self._b:g} m, z {self._z.min():.4g}…{self._z.max():.4g} m>")

    def feature(self, position=None):
        """(x0 [m], a [m], b [m], self): the engine's feature tuple (x0 = ``start`` by default)."""
        x0 = self.start if position is None else float(position)
        return (x0, self.SCALE, self._b, self)

    @classmethod
    def from_shape(cls, shape, depth, width, samples=2001, *, start=0.0):
        """The library shape r = −depth·r̃((x − start)/width) sampled at ``samples`` equally
        spaced points (a piecewise-linear approximation: its Φ differs from the shape's by
        the interpolation error, O(h²); forces during the passage by O(h))."""
        from dafgen.vehicle.response import resolve_shape

        mod = resolve_shape(shape, need=("shape",))
        n = int(samples)
        if n < 2:
            raise ValueError(f"samples must be ≥ 2; got {samples!r}")
        b = float(width)
        if not b > 0:
            raise ValueError(f"width must be > 0 m; got {width!r}")
        x = float(start) + b * np.arange(n) / (n - 1)
        z = -float(depth) * np.asarray(mod.shape(np.arange(n) / (n - 1)), dtype=float)
        name = shape if isinstance(shape, str) else getattr(mod, "NAME", None)
        return cls(x, z, name=f"sampled {name}" if name else None)

    def moving_average(self, length):
        """The profile seen by a tire of contact length L = ``length`` [m]: the centred
        moving average r_L(x) = (1/L)∫_{x−L/2}^{x+L/2} r(u) du of the interpolant, with the
        road level at z[0] before the profile and z[N] after it.

        Exact: r_L is piecewise quadratic (C¹) with breakpoints x_k ± L/2; it is nonzero on
        [x[0] − L/2, x[N] + L/2], so the result starts L/2 earlier and is L longer. Its
        slope at the breakpoints is (r(x + L/2) − r(x − L/2))/L (exact for the linear
        interpolant), its values the exact trapezoid sums of that linear slope. Only a
        piecewise-linear profile can be averaged (not an average again).
        """
        L = float(length) if isinstance(length, (int, float, np.floating, np.integer)) and \
            not isinstance(length, bool) else float("nan")
        if not (np.isfinite(L) and L > 0):
            raise ValueError(f"footprint (tire contact length) must be a number > 0 m; got "
                             f"{length!r}")
        if self._q is not None:
            raise ValueError("moving_average: this profile is already a moving average")
        x = self._x
        nodes = np.unique(np.concatenate([x - 0.5 * L, x + 0.5 * L]))
        tol = 1e-9 * float(np.min(np.diff(x)))
        nodes = nodes[np.r_[True, np.diff(nodes) > tol]]
        nodes[-1] = x[-1] + 0.5 * L

        def r(u):  # original, relative to z[0]: 0 before, END_LEVEL after
            return np.interp(u, x, self._y)

        sl = (r(nodes + 0.5 * L) - r(nodes - 0.5 * L)) / L  # dr_L/dx at the nodes
        h = np.diff(nodes)
        vals = np.concatenate([[0.0], np.cumsum(0.5 * h * (sl[:-1] + sl[1:]))])
        curv = np.diff(sl) / h
        name = f"{self.name}, {L:g} m footprint" if self.name else f"{L:g} m footprint"
        return Profile(nodes, self._z[0] + vals, name=name, source=self.source,
                       _pieces=(sl[:-1], curv))

    def window(self, x_lo, x_hi):
        """The samples with x_lo ≤ x ≤ x_hi [m] as a new Profile (at least 2 of them)."""
        sel = (self._x >= x_lo) & (self._x <= x_hi)
        if np.count_nonzero(sel) < 2:
            raise ValueError(f"window {x_lo!r}…{x_hi!r} m holds fewer than 2 samples of the "
                             f"profile ({self.start:g}…{self.start + self._b:g} m)")
        return Profile(self._x[sel], self._z[sel], name=self.name, source=self.source)

    @property
    def degree(self):
        """Polynomial degree of the pieces: 1 for samples, 2 for a moving average."""
        return 1 if self._q is None else 2

    def height(self, x):
        """Road height z [m] of the interpolant at positions x [m] (z[0] before, z[N] after)."""
        x = np.asarray(x, dtype=float)
        if self._q is None:
            return np.interp(x, self._x, self._z)
        return self._z[0] + self.shape((x - self._x[0]) / self._b)

    # ------------------------------------------------------------------ shape interface
    def shape(self, xi):
        """r̃(ξ) = (z − z[0])/1 m at ξ = (x − x0)/b; 0 for ξ < 0, END_LEVEL for ξ > 1."""
        xi = np.asarray(xi, dtype=float)
        if self._q is None:
            out = np.interp(xi, self._xi, self._y, left=0.0, right=self.END_LEVEL)
        else:
            k = np.clip(np.searchsorted(self._xi, xi, side="right") - 1, 0, self._n - 1)
            t = np.clip((xi - self._xi[k]) / self._h[k], 0.0, 1.0)
            out = self._y[k] + t * (self._dy[k] + t * self._q[k])
            out = np.where(xi < 0.0, 0.0, np.where(xi > 1.0, self.END_LEVEL, out))
        return out[()] if out.ndim == 0 else out

    def slope(self, xi):
        """dr̃/dξ: right-hand at a sample, left-hand at ξ = 1; 0 outside [0, 1]."""
        xi = np.asarray(xi, dtype=float)
        k = np.searchsorted(self._xi, xi, side="right") - 1
        k = np.clip(k, 0, self._n - 1)
        m = self._m[k]
        if self._q is not None:
            t = np.clip((xi - self._xi[k]) / self._h[k], 0.0, 1.0)
            m = m + 2.0 * self._q[k] * t / self._h[k]
        out = np.where((xi >= 0.0) & (xi <= 1.0), m, 0.0)
        return out[()] if out.ndim == 0 else out

    # ------------------------------------------------------------------ DAF
    def _steps(self, h, g):
        """Per-γ step constants for a segment of length h: E = e^{γh} − 1 (= γh φ₁(γh),
        by expm1, relatively accurate also for tiny γh) and c₂ = γh φ₂(γh)."""
        zz = g * h
        with np.errstate(over="ignore", invalid="ignore"):
            E = np.expm1(zz)
        c2 = _z_phi2(zz, E)
        if self._q is None:
            return E, c2, None
        return E, c2, _z_phi3(zz, c2)

    def _sweep(self, g, collect=None):
        """Node values Φ(γ, ξ_k) by the exact recursion, γ flat (G,).

        Φ_{k+1} = Φ_k + [E_k (Φ_k + y_k) + c₂ Δy_k] with E_k = expm1(γh_k): the factor e^{γh}
        is applied as 1 + E so that its rounding is relative to γh (a rounded e^{γh} itself
        would act like a perturbation of γh by ε, coherent over all N steps, which matters
        when |γh| ≪ 1). ``collect`` = None: return Φ(γ, ξ_N) (G,). Else a
        callable(k, phi_k) invoked at every node k = 0 … kmax (phi_k is the live (G,)
        array: copy what you keep); the sweep stops after the callable returns True.
        """
        y = self._y
        dy = self._dy
        q = self._q
        phi = np.zeros(g.shape, dtype=complex)
        tmp = np.empty_like(phi)
        tmp2 = np.empty_like(phi)
        if self._uniform:
            E, c2, c3 = self._steps(self._h[0], g)
        for k in range(self._n):
            if collect is not None and collect(k, phi):
                return phi
            if not self._uniform:
                E, c2, c3 = self._steps(self._h[k], g)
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
            collect(self._n, phi)
        return phi

    def _block(self, zz):
        """Block length B for the blocked uniform evaluation: |e^{−γhB}| ≤ e (so the
        rescaled terms grow by at most e within a block); 0 when blocks would be too short
        to pay (then the plain sweep runs)."""
        worst = float(np.max(-zz.real)) if zz.size else 0.0
        B = self._n if worst <= 1.0 / self._n else int(1.0 / worst)
        return min(B, self._n) if B >= 8 else 0

    def _uniform_parts(self, g, B):
        zz = g * self._h[0]
        E, c2, c3 = self._steps(self._h[0], g)
        jj = np.arange(1, B + 1)
        with np.errstate(over="ignore", invalid="ignore"):
            Q = np.expm1(zz[:, None] * jj)  # a^j − 1, j = 1 … B
            Pinv = np.exp(-zz[:, None] * jj)  # a^{−j}
        return E, c2, c3, Q, Pinv

    def _terms(self, E, c2, c3, k0, bb):
        """Segment terms T_k, k = k0 … k0 + bb − 1, for every γ: shape (G, bb)."""
        y, dy, q = self._y, self._dy, self._q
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
        n = self._n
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
        B = self._block(g * self._h[0]) if self._uniform and g.size <= _BLOCKED_MAX else 0
        if B:
            return self._uniform_table(g, kmax, B)
        table = np.empty((g.size, kmax + 1), dtype=complex)

        def fill(k, phi):
            table[:, k] = phi
            return k >= kmax

        self._sweep(g, collect=fill)
        return table

    def phi(self, gamma):
        """Φ(γ) = γ ∫₀¹ e^{γ(1−ξ)} r̃(ξ) dξ (Eq. 13) of the interpolant; complex, γ's shape."""
        g = np.asarray(gamma, dtype=complex)
        if not np.all(np.isfinite(g)):
            raise ValueError("gamma contains NaN or inf; Φ is defined for finite complex γ")
        flat = g.ravel()
        out = np.empty(flat.shape, dtype=complex)
        step = _SWEEP_BLOCK
        for s0 in range(0, flat.size, step):
            blk = flat[s0:s0 + step]
            B = self._block(blk * self._h[0]) if self._uniform and blk.size <= _BLOCKED_MAX \
                else 0
            out[s0:s0 + step] = self._uniform_full(blk, B) if B else self._sweep(blk)
        out = out.reshape(g.shape)
        return out[()] if out.ndim == 0 else out

    def phi_nodes(self, gamma):
        """Φ(γ, ξ_k) at every sample k = 0 … N, shape gamma.shape + (N + 1,)."""
        g = np.asarray(gamma, dtype=complex)
        if not np.all(np.isfinite(g)):
            raise ValueError("gamma contains NaN or inf; Φ is defined for finite complex γ")
        flat = g.ravel()
        out = np.empty((flat.size, self._n + 1), dtype=complex)
        step = max(1, min(_SWEEP_BLOCK, _TABLE_LIMIT // (self._n + 1)))
        for s0 in range(0, flat.size, step):
            out[s0:s0 + step] = self._nodes(flat[s0:s0 + step], self._n)
        return out.reshape(g.shape + (self._n + 1,))

    def phi_partial(self, gamma, s):
        """Φ(γ, s) = γ ∫₀^s e^{γ(s−ξ)} r̃(ξ) dξ for complex γ broadcast against s ∈ [0, 1].

        Exact for the interpolant (module docstring): node values by one sweep over the
        samples up to max(s), vectorised over the distinct γ values, then the partial
        segment in closed form. Φ(γ, 0) = 0 and Φ(γ, 1) = phi(γ) exactly.
        """
        g = np.asarray(gamma, dtype=complex)
        s = np.asarray(s, dtype=float)
        if not np.all(np.isfinite(g)):
            raise ValueError("gamma contains NaN or inf; Φ is defined for finite complex γ")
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
        seg = np.searchsorted(self._xi, sflat, side="right") - 1  # ξ_seg ≤ s, seg ∈ [0, N]
        np.clip(seg, 0, self._n, out=seg)
        node = self._gather_nodes(gflat, gidx, seg)
        delta = sflat - self._xi[seg]
        hseg = np.append(self._h, 1.0)[seg]
        tfrac = delta / hseg  # fraction of segment seg crossed
        mdelta = np.append(self._dy, 0.0)[seg] * tfrac  # linear part of r̃(s) − y_seg
        zd = gflat[gidx] * delta
        # e^{zd}Φ_k + zd[y_k φ₁(zd) + (d1 t) φ₂(zd) + 2 (q t²) φ₃(zd)]
        #   = Φ_k + E(Φ_k + y_k) + (d1 t)·zd φ₂(zd) + (q t²)·2 zd φ₃(zd), E = expm1(zd)
        with np.errstate(over="ignore", invalid="ignore"):
            E = np.expm1(zd)
        out = node + E * (node + self._y[seg])
        zp2 = _z_phi2(zd, E)
        out += mdelta * zp2
        if self._q is not None:
            qt = np.append(self._q, 0.0)[seg] * tfrac * tfrac
            out += qt * _z_phi3(zd, zp2)
        out = out.reshape(out_shape)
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

    # ------------------------------------------------------------------ fitting
    def fit(self, shapes=None, **options):
        """Best library shape (depth, width, start) by least squares.

        See :func:`dafgen.road.fit.fit_profile` for the options and the result.
        """
        from dafgen.road.fit import fit_profile

        return fit_profile(self, shapes=shapes, **options)
