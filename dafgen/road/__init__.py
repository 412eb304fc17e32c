"""The road wing: measured profiles, their files and fits, roads of features, footprints,
and the exact engines for profiles and roads.

Layers, bottom to top (a module imports only modules below it; no import circle, imports
inside functions counted):

* :mod:`~dafgen.road.phi_functions` (φ₁, φ₂, φ₃), :mod:`~dafgen.road.io` (profile files
  <-> arrays: :mod:`~dafgen.road.csv_profile`, :mod:`~dafgen.road.erd_profile`,
  :mod:`~dafgen.road.io_common`);
* :mod:`~dafgen.road.piecewise_phi` (Φ of piecewise polynomials, exactly) and
  :mod:`~dafgen.road.piecewise` (``PiecewiseProfile``: samples, feature interface, files,
  windows, moving averages);
* :mod:`~dafgen.road.footprint` (moving averages of library shapes) and the engines:
  :mod:`~dafgen.road.profile_event` (+ :mod:`~dafgen.road.profile_search`),
  :mod:`~dafgen.road.road_event` (+ :mod:`~dafgen.road.road_search`,
  :mod:`~dafgen.road.road_march_checks`);
* :mod:`~dafgen.road.road` (``Road``, ``traverse``);
* :mod:`~dafgen.road.fit` (least-squares library shapes; its result builds a Road);
* :mod:`~dafgen.road.profile` (``Profile`` = ``PiecewiseProfile`` + ``fit``).

The road wing uses the vehicle wing's engines; the vehicle wing never imports it at module
level. Public names load lazily: ``from dafgen.road import Profile, Road, traverse``.
"""

_PUBLIC = {"Profile": "dafgen.road.profile", "Road": "dafgen.road.road",
           "traverse": "dafgen.road.road"}
__all__ = sorted(_PUBLIC)


def __getattr__(name):
    if name in _PUBLIC:
        import importlib

        return getattr(importlib.import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'dafgen.road' has no attribute {name!r}")
