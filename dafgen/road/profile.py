"""Measured road profiles: ``dafgen.Profile``.

:class:`Profile` is :class:`dafgen.road.piecewise.PiecewiseProfile` (samples x [m], z [m]
up positive, piecewise linear between them; the exact DAF feature; files; windows; moving
averages — see that module for the conventions and :mod:`dafgen.road.piecewise_phi` for the
closed form and its accuracy guarantee) plus :meth:`Profile.fit`, the least-squares fit of
library shapes (:mod:`dafgen.road.fit`).

The layers of the road wing, bottom to top (no module imports one above it)::

    phi_functions, io        φ-functions; profile files <-> arrays
    piecewise_phi, piecewise Φ of piecewise polynomials; PiecewiseProfile
    footprint, *_event       moving averages of shapes; the profile and road engines
    road                     Road, traverse (its features: shapes and PiecewiseProfiles)
    fit                      fit_profile, ProfileFit (.road() builds a Road)
    profile                  Profile = PiecewiseProfile + fit

A profile inside a :class:`dafgen.Road` read from a road file is a ``PiecewiseProfile``
(everything of a Profile but ``fit``); ``dafgen.road.fit.fit_profile(p)`` fits it, and
``Profile.from_samples(p.x, p.z)`` makes it a Profile.
"""

from __future__ import annotations

from dafgen.road.fit import fit_profile
from dafgen.road.phi_functions import phi1_phi2
from dafgen.road.piecewise import SCALE, PiecewiseProfile

__all__ = ["Profile", "PiecewiseProfile", "phi1_phi2", "SCALE"]


class Profile(PiecewiseProfile):
    """A measured road profile: samples (x [m], z [m], up positive), piecewise linear between.

    Build it with :meth:`from_samples` or :meth:`read` (CSV or ERD text files). It is a
    feature for the event engine (:mod:`dafgen.road.piecewise`): start ``start`` = x[0],
    width ``width`` = x[N] − x[0], scale ``SCALE`` = 1 m, r̃(ξ) = z(x[0] + width·ξ) − z[0]
    [m]. The road before the profile is level at z[0] (the vehicle starts at rest there).

    Parameters
    ----------
    x : array_like
        Positions [m], strictly increasing, at least 2; real finite numbers (complex only
        with an exactly-zero imaginary part; strings and booleans are refused).
    z : array_like
        Heights [m], up positive, one per position, the same rule.
    name : str, optional
        A label for messages and plots.
    source : str, optional
        The file it was read from.
    """

    def fit(self, shapes=None, **options):
        """Best library shape (depth, width, start) by least squares.

        Parameters
        ----------
        shapes : str, module or sequence, optional
            Library names or modules to try (default: every library shape).
        **options
            ``window``, ``baseline``, ``n_widths``, ``min_width``, ``max_width``,
            ``refine``: see :func:`dafgen.road.fit.fit_profile`.

        Returns
        -------
        dafgen.road.fit.ProfileFit
            The best fit and the ranking; ``.road()`` and ``.compare_forces()``.
        """
        return fit_profile(self, shapes=shapes, **options)
