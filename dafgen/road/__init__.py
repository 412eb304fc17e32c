"""The road wing: measured profiles, their files and fits, roads of features, footprints,
and the exact engines for profiles and roads.

Modules: :mod:`~dafgen.road.profile` (``Profile``), :mod:`~dafgen.road.io` (profile files:
CSV, ERD), :mod:`~dafgen.road.fit` (least-squares library shapes), :mod:`~dafgen.road.road`
(``Road``, ``traverse``), :mod:`~dafgen.road.footprint` (moving averages),
:mod:`~dafgen.road.profile_event` and :mod:`~dafgen.road.road_event` (the engines).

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
