"""Tire footprint on a library shape: the moving average of the shape over the contact length.

A tire of contact length L [m] follows the centred moving average of the road over L (the
enveloping filter of road-roughness practice, the IRI's 250 mm moving average). For a library
shape of width b, with c = L/b and the shape extended as r̃_ext = 0 before it and
E = END_LEVEL after it,

    r̄(ξ) = (1/c) ∫_{ξ−c/2}^{ξ+c/2} r̃_ext(u) du,        −c/2 ≤ ξ ≤ 1 + c/2,

a shape of width b(1 + c) that starts L/2 before the original one. :class:`MovingAverage`
presents r̄ to the whole-event engine as a shape module (``phi``, ``phi_partial``, ``shape``,
``slope``, ``BREAKPOINTS``, ``END_LEVEL``) in its own coordinate η ∈ [0, 1]
(ξ = −c/2 + η(1 + c), γ' = γ(1 + c)). Its Φ come exactly from the original module's:

* since r̄ is an average of shifted copies of r̃_ext and Φ is linear in the shape,
  Φ̄(γ, σ) = γ∫_{−c/2}^{σ} e^{γ(σ−ξ)} r̄(ξ) dξ = (1/c)∫_{σ−c/2}^{σ+c/2} Φ_ext(γ, x) dx, where
  Φ_ext(γ, x) = 0 (x ≤ 0), Φ(γ, x) (0 ≤ x ≤ 1), e^{γ(x−1)}(Φ(γ) + E) − E (x ≥ 1);
* ∂Φ_ext/∂x = γ(Φ_ext + r̃_ext) integrates that average in closed form:
  Φ̄(γ, σ) = [Φ_ext(γ, σ + c/2) − Φ_ext(γ, σ − c/2)]/(cγ) − r̄(σ)   (Φ̄ = 0 at γ = 0);
* after the passage (σ = 1 + c/2): Φ̄(γ) = (Φ(γ) + E)(e^{γc} − 1)/(γc) − E; for E = 0 each
  harmonic is the point contact's times e^{γc/2}·sinh(γc/2)/(γc/2): the issue's sinh factor,
  and e^{γc/2} is the time shift by L/(2v) of the averaged shape's later end.

The only quantity not taken from the generated module is r̄ itself, the integral of r̃ over a
window: it is computed by Gauss–Legendre quadrature (24 nodes) on each half of every piece,
and on the halves at the shape's two ends as a difference of the antiderivative anchored at
that end with the substitution u = x t² (so that an algebraic end r̃ ~ ξ^{k/2}, the circular
arc's, integrates as smoothly as an analytic one, also for windows that end just short of
it). Measured against mpmath quadrature at 30 digits (tests/test_footprint.py):
≤ 4e-16 of max|r̃| for every library shape. The division by cγ loses digits as |γ| → 0: the
absolute error of Φ̄ is about ε·max|r̄|·(1 + 1/|γ|) (|γ| ≥ 1e-3 in practice: γ = λb/v), far
below the force accuracy the runtime states.

Units: positions [m], ξ, η, c dimensionless; the time origin of a road or pothole with a
footprint is the moment the FRONT edge of the first contact patch reaches the feature's start
(the averaged shape starts L/2 before the original one).
"""

from __future__ import annotations

import numpy as np

from dafgen.road.piecewise_phi import NonFiniteDAF

__all__ = ["MovingAverage"]

_N = 24
_T, _W = np.polynomial.legendre.leggauss(_N)  # nodes, weights on [−1, 1]


class MovingAverage:
    """The moving average of a shape module ``mod`` over c = L/b (> 0), as a shape module.

    On the road it has width b(1 + c) and starts c b/2 [m] before the original shape
    (:meth:`dafgen.road.road.Road.with_footprint` places it).

    Parameters
    ----------
    mod : module
        A library shape module (``phi``, ``phi_partial``, ``shape``, ``BREAKPOINTS``,
        ``END_LEVEL``).
    c : float
        L/b > 0: the footprint in widths of the shape.
    """

    def __init__(self, mod, c):
        c = float(c)
        if not np.isfinite(c) or c <= 0:
            raise ValueError(f"footprint: c = L/b must be a finite number > 0; got {c!r}")
        self.mod = mod
        self.c = c
        self.END_LEVEL = float(getattr(mod, "END_LEVEL", 0.0))
        bp = np.asarray(mod.BREAKPOINTS, dtype=float)
        self._bp = bp
        eta = (np.r_[bp - c / 2, bp + c / 2] + c / 2) / (1 + c)
        eta = np.unique(np.clip(np.r_[0.0, eta, 1.0], 0.0, 1.0))
        # merge points closer than rounding (c/2 + bp coinciding with another bp − c/2)
        keep = np.r_[True, np.diff(eta) > 1e-15]
        eta = eta[keep]
        eta[-1] = 1.0
        self.BREAKPOINTS = tuple(float(x) for x in eta)
        name = getattr(mod, "NAME", getattr(mod, "__name__", "shape"))
        self.NAME = f"{name}, moving average over c = {c:g} widths"
        self.__name__ = self.NAME

    # ------------------------------------------------------------------ geometry
    def _xi(self, eta):
        return -self.c / 2 + np.asarray(eta, dtype=float) * (1 + self.c)

    def _shape_ext(self, x):
        x = np.asarray(x, dtype=float)
        inside = np.asarray(self.mod.shape(np.clip(x, 0.0, 1.0)), dtype=float)
        return np.where(x <= 0.0, 0.0, np.where(x >= 1.0, self.END_LEVEL, inside))

    def _integral(self, x1, x2):
        """∫_{x1}^{x2} r̃_ext(u) du for arrays x1 ≤ x2 (same shape).

        Every piece is cut at its midpoint; on a half that touches the shape's start (end)
        the integral is a difference of the anchored antiderivative A(x) = ∫_0^x (∫_x^1),
        each by Gauss–Legendre in t with u = x t² (u = 1 − (1 − x)t²), smooth for
        r̃ ~ (distance to the end)^{k/2}; on the other halves plain Gauss–Legendre."""
        x1, x2 = np.broadcast_arrays(np.asarray(x1, float), np.asarray(x2, float))
        out = self.END_LEVEL * np.maximum(x2 - np.maximum(x1, 1.0), 0.0)
        bp = self._bp
        for p in range(bp.size - 1):
            m = 0.5 * (bp[p] + bp[p + 1])
            for a, b in ((bp[p], m), (m, bp[p + 1])):
                lo, hi = np.clip(x1, a, b), np.clip(x2, a, b)
                if not np.any(hi > lo):
                    continue
                u = 0.5 * (lo + hi)[..., None] + 0.5 * (hi - lo)[..., None] * _T
                plain = 0.5 * (hi - lo) * np.sum(_W * self._r(u), axis=-1)
                # a window at least its own length away from an end is plain (the end's
                # singularity is then outside the Bernstein ellipse ρ ≥ 5.8: ρ^{-48} ≈ 1e-37)
                if a == 0.0:
                    anchored = self._from_start(hi) - self._from_start(lo)
                    plain = np.where(lo >= hi - lo, plain, anchored)
                elif b == 1.0:
                    anchored = self._to_end(lo) - self._to_end(hi)
                    plain = np.where(1.0 - hi >= hi - lo, plain, anchored)
                out = out + plain
        return out

    def _r(self, u):
        return np.asarray(self.mod.shape(np.clip(u, 0.0, 1.0)), dtype=float)

    def _from_start(self, x):
        """∫_0^x r̃ (x on the first half-piece), u = x t²."""
        t = 0.5 * (_T + 1.0)
        u = x[..., None] * t * t
        return x * np.sum(_W * t * self._r(u), axis=-1)  # ∫_0^1 r̃(x t²) 2x t dt

    def _to_end(self, x):
        """∫_x^1 r̃ (x on the last half-piece), u = 1 − (1 − x) t²."""
        t = 0.5 * (_T + 1.0)
        h = 1.0 - x
        u = 1.0 - h[..., None] * t * t
        return h * np.sum(_W * t * self._r(u), axis=-1)

    def _rbar_xi(self, xi):
        c = self.c
        return self._integral(xi - c / 2, xi + c / 2) / c

    def shape(self, eta):
        """r̄ at η (the averaged shape in its own coordinate).

        Parameters
        ----------
        eta : array_like
            η, any shape.

        Returns
        -------
        numpy.ndarray
            r̄, real; exactly 0 for η ≤ 0 and END_LEVEL for η ≥ 1 (the window wholly
            before / after the shape).
        """
        eta = np.asarray(eta, dtype=float)
        r = self._rbar_xi(self._xi(eta))
        return np.where(eta >= 1.0, self.END_LEVEL, np.where(eta <= 0.0, 0.0, r))

    def slope(self, eta):
        """dr̄/dη = (1 + c)(r̃_ext(ξ + c/2) − r̃_ext(ξ − c/2))/c (continuous).

        Parameters
        ----------
        eta : array_like
            η, any shape.

        Returns
        -------
        numpy.ndarray
            The slope, real, eta's shape.
        """
        xi = self._xi(eta)
        c = self.c
        return (1 + c) * (self._shape_ext(xi + c / 2) - self._shape_ext(xi - c / 2)) / c

    # ------------------------------------------------------------------ Φ
    def _checked(self, what, values, g, x):
        """``values`` of the original module (Φ at γ, s = x); a NaN or inf raises
        :class:`~dafgen.road.piecewise_phi.NonFiniteDAF` naming the module, γ and s (a
        non-finite Φ is never averaged into a force)."""
        if values.size == 0 or np.isfinite(np.sum(values)):
            return values
        bad = ~np.isfinite(values)
        if not bad.any():
            return values
        k = int(np.flatnonzero(bad.ravel())[0])
        gg = complex(np.broadcast_to(g, values.shape).ravel()[k])
        ss = float(np.broadcast_to(x, values.shape).ravel()[k])
        name = getattr(self.mod, "NAME", getattr(self.mod, "__name__", "shape"))
        raise NonFiniteDAF(
            f"{self.NAME}: {name}.{what}(γ={gg:.6g}, s={ss:.6g}) is "
            f"{complex(values.ravel()[k])!r} ({int(bad.sum())} non-finite of {values.size}); "
            "a non-finite Φ is never averaged into a force")

    def _phi_ext(self, g, x):
        mod, E = self.mod, self.END_LEVEL
        x = np.asarray(x, dtype=float)
        xc = np.clip(x, 0.0, 1.0)
        inside = self._checked("phi_partial",
                               np.asarray(mod.phi_partial(g, xc), dtype=complex), g, xc)
        whole = self._checked("phi", np.asarray(mod.phi(g), dtype=complex), g, 1.0)
        with np.errstate(over="ignore", invalid="ignore"):
            after = np.exp(g * np.maximum(x - 1.0, 0.0)) * (whole + E) - E
        past = x > 1.0
        if np.any(past):
            self._checked("phi", np.where(past, after, 0.0), g, x)
        return np.where(x <= 0.0, 0.0, np.where(past, after, inside))

    def phi_partial(self, gamma, s):
        """Φ̄(γ', η) of the averaged shape (module docstring).

        Parameters
        ----------
        gamma : array_like of complex
            γ' = λ b (1 + c)/v, broadcast against ``s``.
        s : array_like of float
            η ∈ [0, 1].

        Returns
        -------
        numpy.ndarray
            Complex, the broadcast shape. A NaN or inf (from the original module or an
            overflow) raises :class:`~dafgen.road.piecewise_phi.NonFiniteDAF` instead.
        """
        c = self.c
        g = np.asarray(gamma, dtype=complex) / (1 + c)
        sigma = self._xi(s)
        d = self._phi_ext(g, sigma + c / 2) - self._phi_ext(g, sigma - c / 2)
        rb = self._rbar_xi(sigma)
        zero = g == 0
        with np.errstate(divide="ignore", invalid="ignore"):
            out = d / (c * np.where(zero, 1.0, g)) - rb
        out = np.where(zero, 0.0, out)
        return self._checked("phi_partial (averaged)", out, g, s)

    def phi(self, gamma):
        """Φ̄(γ') after the averaged shape: (Φ(γ) + E)(e^{γc} − 1)/(γc) − E, γ = γ'/(1 + c).

        Parameters
        ----------
        gamma : array_like of complex
            γ', any shape.

        Returns
        -------
        numpy.ndarray
            Complex, gamma's shape (NonFiniteDAF instead of a NaN or inf).
        """
        c, E = self.c, self.END_LEVEL
        g = np.asarray(gamma, dtype=complex) / (1 + c)
        z = g * c
        zero = z == 0
        with np.errstate(divide="ignore", invalid="ignore"):
            f = np.where(zero, 1.0, np.expm1(z) / np.where(zero, 1.0, z))
        whole = self._checked("phi", np.asarray(self.mod.phi(g), dtype=complex), g, 1.0)
        out = (whole + E) * f - E
        out = np.where(g == 0, 0.0, out)
        return self._checked("phi (averaged)", out, g, 1.0)
