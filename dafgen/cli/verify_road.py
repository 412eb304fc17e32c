"""A road as one "shape" for the time integrator: ``dafgen verify --profile/--road/--footprint``.

:func:`dafgen.simulate` integrates Eq. (1) over one pothole given by a shape module's own
``shape(ξ)`` and ``slope(ξ)`` (no Φ), restarting at its ``BREAKPOINTS``. :class:`RoadAsShape`
presents a whole road (a :class:`dafgen.Road`, a profile, or the moving average of either
over a footprint) the same way: ξ = x / X over [0, X], X the road's end, so that with
depth −1 and width X the integrator's road input is r(x) = Σ_f a_f r̃_f((x − x0_f)/b_f), the
sum of the features' own shapes (up positive), with the slope summed the same way and every
feature's breakpoints as restart points. Nothing of the DAF engines is used: the reference
stays independent.

Conventions: positions x [m] along the road, t = 0 when the first contact is at x = 0 (with
a footprint, the averaged road's position 0: the convention of :func:`dafgen.traverse`);
the road before x = 0 is level at 0, after X at the road's end level.
"""

from __future__ import annotations

import numpy as np

__all__ = ["RoadAsShape", "road_as_shape"]


class RoadAsShape:
    """A road in the shape-module interface of :func:`dafgen.simulate` (depth −1, width X).

    Parameters
    ----------
    road : dafgen.Road
        Already averaged over the footprint, if any (``Road.with_footprint``).

    Attributes
    ----------
    width : float
        X [m], where the last feature ends (the "pothole" width to pass to simulate).
    BREAKPOINTS : tuple of float
        Every feature's breakpoints in ξ = x / X, with 0 and 1.
    END_LEVEL : float
        The road's level after X [m], relative to before 0.
    """

    def __init__(self, road):
        feats = list(road.features)
        if not feats:
            raise ValueError("the road has no features")
        if min(f.position for f in feats) < 0:
            raise ValueError("a road feature starts before position 0; the integrator's "
                             "road starts at 0")
        self._features = feats
        self.width = float(road.length)
        X = self.width
        bps = {0.0, 1.0}
        for f in feats:
            for b in np.asarray(getattr(f.module, "BREAKPOINTS", (0.0, 1.0)), dtype=float):
                bps.add(float(min(1.0, max(0.0, (f.position + f.width * b) / X))))
        self.BREAKPOINTS = tuple(sorted(bps))
        self.END_LEVEL = float(sum(f.scale * float(getattr(f.module, "END_LEVEL", 0.0))
                                   for f in feats)) + 0.0

    def _each(self, xi, what):
        x = np.asarray(xi, dtype=float) * self.width
        out = np.zeros(x.shape)
        for f in self._features:
            u = (x - f.position) / f.width
            inside = (u >= 0.0) & (u <= 1.0)
            uc = np.clip(u, 0.0, 1.0)
            if what == "shape":
                val = np.asarray(f.module.shape(uc), dtype=float)
                level = float(getattr(f.module, "END_LEVEL", 0.0))
                out += f.scale * np.where(u > 1.0, level, np.where(inside, val, 0.0))
            else:   # dr/dξ = X · a_f / b_f · r̃_f'(u)
                with np.errstate(all="ignore"):
                    val = np.asarray(f.module.slope(uc), dtype=float)
                out += np.where(inside, f.scale * self.width / f.width * val, 0.0)
        return out

    def shape(self, xi):
        """Road height r [m] (up positive) at x = ξ·X."""
        return self._each(xi, "shape")

    def slope(self, xi):
        """dr/dξ [m] at x = ξ·X (X times the road's slope dr/dx)."""
        return self._each(xi, "slope")


def road_as_shape(road, footprint=None):
    """The road (a :class:`dafgen.Road` or :class:`dafgen.Profile`), averaged over
    ``footprint`` [m] if given, as a :class:`RoadAsShape`.

    Parameters
    ----------
    road : dafgen.Road or dafgen.Profile
    footprint : float, optional
        Tire contact length L [m].

    Returns
    -------
    RoadAsShape
        Pass it to ``simulate(vehicle, it, -1.0, it.width, speed, ...)``.
    """
    from dafgen.road.profile import Profile
    from dafgen.road.road import Road

    if isinstance(road, Profile):
        road = Road([(0.0, road)])
    if footprint is not None:
        road = road.with_footprint(footprint)
    return RoadAsShape(road)
