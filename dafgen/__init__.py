"""dafgen: the pothole dynamic amplification factor (DAF) method.

Data flows shape → Φ → vehicle → forces:

* ``from dafgen import xi``: the symbol a shape file writes r̃(ξ) in;
* ``dafgen.daf("cosine")``: the generated module with ``phi``, ``shape`` and ``slope``;
* ``dafgen.Vehicle``: modal data of a linear MDOF vehicle, and ``vehicle.pothole(...)``;
* ``dafgen.simulate``: the independent time-domain cross-check of Eq. (1).
"""

from dafgen.symbols import xi

__all__ = ["xi", "daf", "known_shapes", "Vehicle", "simulate", "models"]


def __getattr__(name):
    # Lazy imports keep ``from dafgen import xi`` (used by every shape file) light.
    if name in ("daf", "known_shapes"):
        from dafgen import library

        return getattr(library, name)
    if name == "Vehicle":
        from dafgen.vehicle import Vehicle

        return Vehicle
    if name == "simulate":
        from dafgen.simulate import simulate

        return simulate
    if name == "models":
        import importlib

        return importlib.import_module("dafgen.models")
    raise AttributeError(f"module 'dafgen' has no attribute {name!r}")
