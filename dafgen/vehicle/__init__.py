"""The vehicle wing: a linear MDOF vehicle, its modal data and every engine that turns a
road feature into forces.

Modules (lower ones never import higher ones):

* :mod:`~dafgen.vehicle.modal` (mode ordering), :mod:`~dafgen.vehicle.harmonics` (sums of
  decaying harmonics, their exact extremes), :mod:`~dafgen.vehicle.peaks` (peaks of one
  harmonic in closed form, of the summed force, undamped modes);
* :mod:`~dafgen.vehicle.event_phi` (Φ along a feature: evaluated, marched, carried; the
  non-finite guard), :mod:`~dafgen.vehicle.event_search` (the extremes search),
  :mod:`~dafgen.vehicle.event` (the whole-event engine ``WholeEvent``: the pair terms),
  :mod:`~dafgen.vehicle.event_combine` (window + after-passage extremes, the parallel search);
* :mod:`~dafgen.vehicle.response` (``PotholeResponse``: amplitudes, phases, peaks, loads,
  force histories);
* :mod:`~dafgen.vehicle.inputs` (matrix and static-load rules), :mod:`~dafgen.vehicle.saved`
  (.json/.npz), :mod:`~dafgen.vehicle.vehicle` (``Vehicle``), :mod:`~dafgen.vehicle.models`
  (built-ins), :mod:`~dafgen.vehicle.files` (vehicle TOML files);
* :mod:`~dafgen.vehicle.simulation` (``simulate``: the independent time integration).

The public names load lazily (``from dafgen.vehicle import Vehicle``), so importing one
engine module does not import the rest.
"""

_PUBLIC = {"Vehicle": "dafgen.vehicle.vehicle", "simulate": "dafgen.vehicle.simulation",
           "PotholeResponse": "dafgen.vehicle.response", "load_vehicle": "dafgen.vehicle.files",
           "VehicleFileError": "dafgen.vehicle.files"}
__all__ = sorted(_PUBLIC)


def __getattr__(name):
    if name in _PUBLIC:
        import importlib

        return getattr(importlib.import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'dafgen.vehicle' has no attribute {name!r}")
