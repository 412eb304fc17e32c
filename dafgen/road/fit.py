"""Fit a library shape to a measured pothole: ``Profile.fit(shapes=...)`` (issue 10 item 5).

Model, for each candidate shape r̃ (peak-to-peak 1, 0 outside [0, 1]) on the samples
(x_k, z_k) of the profile (optionally only those in ``window``):

    z(x) ≈ c0 [+ c1·x] − depth · r̃((x − start)/width)        [m]

(depth > 0 is a depression, as everywhere in dafgen; c0, c1 describe the road around the
pothole: a constant level, or a level and a grade with ``baseline="linear"``). The fit is
least squares over all samples used. It is made robust by separating the parameters:

1. for each shape and each width on a geometric grid (from 2 sample spacings to half the
   data length), every start on a grid of width/8 steps is scored by *linear* least
   squares in (c0, [c1], depth) — exact and cheap (sums over the samples inside the shape);
2. the best grid point of each shape is refined by ``scipy.optimize.least_squares`` over
   (start, log width), with the linear parameters eliminated at every step (variable
   projection), so no starting guess for depth is needed.

The result ranks the shapes by RMS residual. Units: metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dafgen.road.road import Road, traverse

__all__ = ["fit_profile", "ProfileFit", "ShapeFit"]


@dataclass(frozen=True)
class ShapeFit:
    """Best fit of one shape: ``start`` [m] (profile coordinates), ``width`` [m], ``depth``
    [m] (> 0 a depression), ``baseline`` (c0 [m], c1 [m/m]), ``rms`` and ``max_residual``
    [m] of the residual over the samples used, ``n_samples``."""

    shape: str
    module: object = field(repr=False)
    start: float
    width: float
    depth: float
    baseline: tuple
    rms: float
    max_residual: float
    n_samples: int

    def model(self, x):
        """The fitted road height: baseline − depth·r̃.

        Parameters
        ----------
        x : array_like
            Positions [m] (profile coordinates).

        Returns
        -------
        numpy.ndarray
            Heights [m], up positive, x's shape.
        """
        x = np.asarray(x, dtype=float)
        c0, c1 = self.baseline
        u = np.asarray(self.module.shape((x - self.start) / self.width), dtype=float)
        return c0 + c1 * x - self.depth * u


@dataclass(frozen=True)
class ProfileFit:
    """Result of :func:`fit_profile`: the ``best`` :class:`ShapeFit` and the ``ranking`` of
    every shape tried (best first). ``shape``, ``depth``, ``width``, ``start``, ``rms`` are
    the best fit's; ``relative_rms`` = rms / depth."""

    best: ShapeFit
    ranking: tuple
    profile: object = field(repr=False)
    window: tuple

    shape = property(lambda self: self.best.shape)
    depth = property(lambda self: self.best.depth)
    width = property(lambda self: self.best.width)
    start = property(lambda self: self.best.start)
    rms = property(lambda self: self.best.rms)

    @property
    def relative_rms(self):
        """rms / |depth| of the best fit (inf for a zero depth)."""
        return self.best.rms / abs(self.best.depth) if self.best.depth else np.inf

    def road(self, fit=None):
        """A :class:`dafgen.Road` of the fitted shape, placed where it sits on the profile.

        Parameters
        ----------
        fit : ShapeFit, optional
            One of ``ranking`` (default: ``best``).

        Returns
        -------
        dafgen.Road
            One library feature at position start − (first sample of the window used).
        """
        f = self.best if fit is None else fit
        x_lo = self.window[0]
        return Road([(f.start - x_lo, f.module, f.depth, f.width)])

    def compare_forces(self, vehicle, speed, fit=None):
        """Whole-event forces of the fitted shape against the profile's (issue 10 item 5).

        Both are traversed by ``vehicle`` at ``speed`` [m/s] (array_like): the profile cut
        to the fit window (relative to its first sample, as every profile), and the fitted
        shape alone at the same place. Returns a dict of arrays (speed.shape + (m,)):
        ``profile_peak``, ``shape_peak`` (event peaks [N]) and ``relative_difference`` =
        (shape − profile)/profile. Needs library modules with phi_partial.

        Parameters
        ----------
        vehicle : dafgen.Vehicle
            The vehicle.
        speed : array_like
            Speeds [m/s].
        fit : ShapeFit, optional
            One of ``ranking`` (default: ``best``).

        Returns
        -------
        dict of numpy.ndarray
            ``profile_peak``, ``shape_peak`` [N] and ``relative_difference``.
        """
        prof = self.profile.window(*self.window)
        rp = traverse(vehicle, prof, speed)
        rs = traverse(vehicle, self.road(fit), speed)
        a, b = rp.event_peak, rs.event_peak
        return dict(profile_peak=a, shape_peak=b, relative_difference=(b - a) / a)

    def summary(self):
        """The ranking as a text table (start, width [m], depth, rms [mm] per shape).

        Returns
        -------
        str
        """
        lines = [f"{'shape':<14} {'start [m]':>10} {'width [m]':>10} {'depth [mm]':>11} "
                 f"{'rms [mm]':>9}"]
        for f in self.ranking:
            lines.append(f"{f.shape:<14} {f.start:10.4f} {f.width:10.4f} {f.depth * 1e3:11.3f} "
                         f"{f.rms * 1e3:9.3f}")
        return "\n".join(lines)


def _modules(shapes):
    from dafgen.library import daf, known_shapes

    if shapes is None:
        shapes = known_shapes()
    if isinstance(shapes, str):
        shapes = [shapes]
    out = []
    for s in shapes:
        mod = daf(s) if isinstance(s, str) else s
        if not callable(getattr(mod, "shape", None)):
            raise ValueError(f"fit: shape {s!r} has no shape(xi) function")
        name = s if isinstance(s, str) else getattr(mod, "NAME", getattr(mod, "__name__",
                                                                          repr(mod)))
        out.append((str(name), mod))
    if not out:
        raise ValueError("fit: no shapes to try")
    return out


def _linear_ls(x, z, u, linear):
    """Least squares z ≈ c0 [+ c1 x] + β u; returns (coefficients, residual vector)."""
    cols = [np.ones_like(x)] + ([x - x.mean()] if linear else []) + [u]
    A = np.stack(cols, axis=1)
    coef, *_ = np.linalg.lstsq(A, z, rcond=None)
    return coef, z - A @ coef


def fit_profile(profile, shapes=None, *, window=None, baseline="constant", n_widths=40,
                min_width=None, max_width=None, refine=True):
    """Fit each shape to ``profile`` (module docstring) and rank them by RMS residual.

    ``shapes``: library names or modules (default: every library shape). ``window``:
    (x_lo, x_hi) [m], the part of the profile used (default: all of it). ``baseline``:
    "constant" or "linear". ``min_width``/``max_width`` [m] bound the widths tried (default
    2 sample spacings … half the window). Returns a :class:`ProfileFit`.

    Parameters
    ----------
    profile : dafgen.road.piecewise.PiecewiseProfile
        The samples (x, z [m]).
    shapes : str, module or sequence, optional
        Library names or modules (default: every library shape).
    window : (float, float), optional
        (x_lo, x_hi) [m]: the samples used.
    baseline : {"constant", "linear"}
        The road around the pothole: a level, or a level and a grade.
    n_widths : int
        Widths on the geometric grid.
    min_width, max_width : float, optional
        Bounds of the widths tried [m].
    refine : bool
        Refine each shape's best grid point by least squares (default True).

    Returns
    -------
    ProfileFit
        ``best`` and ``ranking`` (by RMS residual).
    """
    if baseline not in ("constant", "linear"):
        raise ValueError(f"baseline must be 'constant' or 'linear'; got {baseline!r}")
    linear = baseline == "linear"
    x_all, z_all = profile.x, profile.z
    if window is None:
        lo, hi = float(x_all[0]), float(x_all[-1])
    else:
        try:
            lo, hi = (float(v) for v in window)
        except (TypeError, ValueError):
            raise ValueError(f"window must be (x_lo, x_hi) in metres; got {window!r}") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ValueError(f"window must be (x_lo, x_hi) with x_lo < x_hi; got {window!r}")
    sel = (x_all >= lo) & (x_all <= hi)
    x, z = x_all[sel], z_all[sel]
    if x.size < 8:
        raise ValueError(f"fit: the window {lo:g}…{hi:g} m holds {x.size} samples; at least 8 "
                         "are needed")
    lo, hi = float(x[0]), float(x[-1])
    L = hi - lo
    dx = float(np.median(np.diff(x)))
    wmin = 2 * dx if min_width is None else float(min_width)
    wmax = 0.5 * L if max_width is None else float(max_width)
    if not (0 < wmin < wmax <= L):
        raise ValueError(f"fit: widths {wmin:g}…{wmax:g} m do not fit the data length {L:g} m")
    widths = np.geomspace(wmin, wmax, int(n_widths))
    xc = x - x.mean()
    fits = []
    for name, mod in _modules(shapes):
        best = None
        for b in widths:
            starts = np.arange(lo - 0.25 * b, hi - 0.75 * b, b / 8.0)
            if starts.size == 0:
                continue
            score, coef = _scan(x, xc, z, mod, b, starts, linear)
            k = int(np.argmin(score))
            if best is None or score[k] < best[0]:
                best = (score[k], starts[k], b)
        if best is None:
            continue
        _, s0, b0 = best
        if refine:
            s0, b0 = _refine(x, xc, z, mod, s0, b0, linear, wmin, L)
        u = np.asarray(mod.shape((x - s0) / b0), dtype=float)
        coef, res = _linear_ls(x, z, u, linear)
        c0 = float(coef[0] - (coef[1] * x.mean() if linear else 0.0))
        c1 = float(coef[1]) if linear else 0.0
        fits.append(ShapeFit(name, mod, float(s0), float(b0), float(-coef[-1]), (c0, c1),
                             float(np.sqrt(np.mean(res ** 2))), float(np.max(np.abs(res))),
                             int(x.size)))
    fits.sort(key=lambda f: f.rms)
    return ProfileFit(fits[0], tuple(fits), profile, (lo, hi))


def _scan(x, xc, z, mod, b, starts, linear):
    """Residual sum of squares of the linear LS for every start (vectorised)."""
    n = x.size
    first = np.searchsorted(x, starts, side="left")
    K = int(np.ceil(b / np.min(np.diff(x)))) + 2
    idx = first[:, None] + np.arange(K)[None, :]
    valid = idx < n
    idx = np.minimum(idx, n - 1)
    xi = (x[idx] - starts[:, None]) / b
    after = np.searchsorted(x, starts + b, side="right")   # first sample past the feature
    valid &= (xi >= 0) & (idx < after[:, None])
    u = np.where(valid, np.asarray(mod.shape(np.clip(xi, 0.0, 1.0)), dtype=float), 0.0)
    zi = z[idx]
    Su, Suu, Suz = u.sum(1), (u * u).sum(1), (u * zi).sum(1)
    S1, Sz, Szz = float(n), z.sum(), (z * z).sum()
    E = float(getattr(mod, "END_LEVEL", 0.0))
    if E != 0.0:
        # a step or settlement: u = END_LEVEL on every sample after the feature (prefix sums)
        cz = np.concatenate([[0.0], np.cumsum(z)])
        n_after = n - after
        Su = Su + E * n_after
        Suu = Suu + E * E * n_after
        Suz = Suz + E * (cz[-1] - cz[after])
    if not linear:
        # normal equations [[n, Su], [Su, Suu]] (c0, β) = (Sz, Suz)
        det = S1 * Suu - Su * Su
        ok = det > 1e-300
        det = np.where(ok, det, 1.0)
        c0 = (Suu * Sz - Su * Suz) / det
        beta = (S1 * Suz - Su * Sz) / det
        rss = Szz - c0 * Sz - beta * Suz
        rss = np.where(ok, rss, np.inf)
        return rss, (c0, beta)
    xci = xc[idx]
    Sx, Sxx, Sxz = xc.sum(), (xc * xc).sum(), (xc * z).sum()
    Sux = (u * xci).sum(1)
    if E != 0.0:
        cx = np.concatenate([[0.0], np.cumsum(xc)])
        Sux = Sux + E * (cx[-1] - cx[after])
    A = np.empty((starts.size, 3, 3))
    A[:, 0, 0], A[:, 0, 1], A[:, 0, 2] = S1, Sx, Su
    A[:, 1, 0], A[:, 1, 1], A[:, 1, 2] = Sx, Sxx, Sux
    A[:, 2, 0], A[:, 2, 1], A[:, 2, 2] = Su, Sux, Suu
    rhs = np.stack([np.full(starts.size, Sz), np.full(starts.size, Sxz), Suz], axis=1)
    ok = np.abs(np.linalg.det(A)) > 1e-300
    A[~ok] = np.eye(3)
    theta = np.linalg.solve(A, rhs[..., None])[..., 0]
    rss = Szz - np.sum(theta * rhs, axis=1)
    return np.where(ok, rss, np.inf), theta


def _refine(x, xc, z, mod, s0, b0, linear, wmin, L):
    from scipy.optimize import least_squares

    def resid(p):
        s, lb = p
        u = np.asarray(mod.shape((x - s) / np.exp(lb)), dtype=float)
        if not np.any(u):
            return z - z.mean()
        return _linear_ls(x, z, u, linear)[1]

    lo_b, hi_b = np.log(wmin * 0.5), np.log(L)
    p0 = np.array([s0, np.clip(np.log(b0), lo_b + 1e-9, hi_b - 1e-9)])
    try:
        r = least_squares(resid, p0, bounds=([x[0] - L, lo_b], [x[-1], hi_b]),
                          x_scale=[b0, 1.0], diff_step=1e-6, max_nfev=400)
    except ValueError:
        return s0, b0
    base = np.sum(resid(p0) ** 2)
    if np.sum(r.fun ** 2) <= base:
        return float(r.x[0]), float(np.exp(r.x[1]))
    return s0, b0
