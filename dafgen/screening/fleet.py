"""The fleet: which vehicles use the road, their static loads, shares and speeds, read from
a fleet TOML file (:func:`load_fleet`)."""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dafgen.screening.survey import MAX_SPEED as _MAX_SPEED

__all__ = ["Fleet", "FleetVehicle", "FleetError", "load_fleet"]

_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*$")


class FleetError(ValueError):
    """A fleet file that cannot be used; the message names the file, the vehicle and the key."""


@dataclass
class FleetVehicle:
    """One vehicle of a fleet: its model, static loads, share of traffic and speeds.

    Attributes
    ----------
    name : str
        Unique in the fleet.
    model : str
        A built-in vehicle name or the vehicle file as written in the fleet file.
    vehicle : dafgen.Vehicle
        The model, with static loads [N per contact].
    share : float
        Its share of the traffic (the fleet's shares sum to 1).
    speeds : tuple of float or None
        The speeds [m/s], or None when they are the survey row's speed limit times ``spread``.
    spread : tuple of float or None
        Factors on the speed limit.
    speed_weights : tuple of float
        Weights of the speeds in the traffic damage (sum 1).
    model_path : str or None
        The vehicle file read (None for a built-in model): an input no output may overwrite.
    """

    name: str
    model: str
    vehicle: object
    share: float
    speeds: tuple | None
    spread: tuple | None
    speed_weights: tuple
    model_path: str | None = None

    @property
    def static_load(self):
        return self.vehicle.static_load

    @property
    def n_speeds(self):
        return len(self.speeds if self.speeds is not None else self.spread)

    @property
    def n_contacts(self):
        return self.vehicle.n_contacts

    def speed_grid(self, limit):
        """Speeds [m/s] per row, shape (len(limit), n_speeds); ``limit`` [m/s]."""
        if self.speeds is not None:
            return np.broadcast_to(np.asarray(self.speeds, float), (len(limit), self.n_speeds))
        return np.asarray(limit, float)[:, None] * np.asarray(self.spread, float)[None, :]


@dataclass
class Fleet:
    """The traffic: :class:`FleetVehicle` s whose shares sum to 1.

    Attributes
    ----------
    vehicles : list of FleetVehicle
    source : str
        The fleet file, or ``'<fleet>'`` for one built in Python.
    description : str
    """

    vehicles: list
    source: str = "<fleet>"
    description: str = ""

    @property
    def needs_speed_limit(self):
        return any(v.speeds is None for v in self.vehicles)

    @property
    def max_contacts(self):
        return max(v.n_contacts for v in self.vehicles)

    def input_files(self):
        """The files this fleet was read from: [(label, path)], the fleet file and every
        vehicle file (none for a fleet built in Python from built-in models)."""
        files = [] if self.source == "<fleet>" else [("the fleet file", self.source)]
        files += [(f"the vehicle file of {v.name!r}", v.model_path) for v in self.vehicles
                  if v.model_path is not None]
        return files


_FLEET_TOP = {"vehicle", "description"}
_FLEET_VEHICLE = {"name", "model", "share", "speeds", "spread", "speed_weights",
                  "description"}


def load_fleet(path):
    """Read a fleet TOML file.

    Format (SI units)::

        description = "..."            # optional
        [[vehicle]]
        name = "car"                   # unique; letters, digits, _ and -
        model = "car.toml"             # built-in (quarter-car, half-car, golden-car, sdof)
                                       # or a vehicle TOML file, relative to the fleet file;
                                       # it must give a static load (static_load = [...])
        share = 0.8                    # share of the traffic, > 0; all shares sum to 1
        speeds = [13.9, 16.7]          # m/s, each in (0, 70] ...
        # ... or speeds = "speed limit" with spread = [0.8, 1.0, 1.1]: the survey row's
        # speed limit times each factor
        speed_weights = [0.5, 0.5]     # optional, one per speed, sum 1 (default equal)

    Parameters
    ----------
    path : str or os.PathLike
        The fleet TOML file.

    Returns
    -------
    Fleet

    Raises
    ------
    FleetError
        Naming the file, the vehicle and the key, for every rule above.
    """
    path = Path(path)
    where = str(path)
    try:
        with path.open("rb") as f:
            data = tomllib.load(f)
    except FileNotFoundError:
        raise FleetError(f"{where}: no such fleet file") from None
    except tomllib.TOMLDecodeError as exc:
        raise FleetError(f"{where}: not valid TOML: {exc}") from None
    except OSError as exc:
        raise FleetError(f"{where}: cannot be read: {exc.strerror}") from None
    unknown = sorted(set(data) - _FLEET_TOP)
    if unknown:
        raise FleetError(f"{where}: unknown key {unknown[0]!r}; a fleet file has "
                         "[[vehicle]] tables (and an optional description)")
    entries = data.get("vehicle")
    if not isinstance(entries, list) or not entries or not all(isinstance(e, dict)
                                                               for e in entries):
        raise FleetError(f"{where}: needs at least one [[vehicle]] table")
    vehicles, names = [], set()
    for i, e in enumerate(entries, start=1):
        vehicles.append(_fleet_vehicle(where, path.parent, i, e, names))
    total = sum(v.share for v in vehicles)
    if abs(total - 1.0) > 1e-6:
        raise FleetError(f"{where}: the shares must sum to 1 (fractions of the traffic); they "
                         f"sum to {total:.6g}")
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise FleetError(f"{where}: key 'description': must be a string")
    return Fleet(vehicles, where, desc)


def _is_num(x):
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _fleet_vehicle(where, base, i, e, names):
    label = f"vehicle {i}" + (f" ({e['name']!r})" if isinstance(e.get("name"), str) else "")

    def fail(key, rule, value=None):
        got = "" if value is None else f"; got {value!r}"
        raise FleetError(f"{where}: {label}: key {key!r}: {rule}{got}")

    unknown = sorted(set(e) - _FLEET_VEHICLE)
    if unknown:
        raise FleetError(f"{where}: {label}: unknown key {unknown[0]!r}; a vehicle has "
                         f"{', '.join(sorted(_FLEET_VEHICLE))}")
    for key in ("name", "model", "share", "speeds"):
        if key not in e:
            raise FleetError(f"{where}: {label}: missing key {key!r}")
    name = e["name"]
    if not isinstance(name, str) or not _NAME_RE.match(name):
        fail("name", "must be a name of letters, digits, _ and - starting with a letter", name)
    if name in names:
        fail("name", "must be unique in the fleet", name)
    names.add(name)
    share = e["share"]
    if not _is_num(share) or share <= 0:
        fail("share", "must be a number > 0 (a fraction of the traffic)", share)
    speeds, spread = e["speeds"], e.get("spread")
    if isinstance(speeds, str):
        if speeds != "speed limit":
            fail("speeds", 'must be a list of speeds [m/s] or "speed limit"', speeds)
        if spread is None:
            fail("spread", 'is required with speeds = "speed limit": multiples of the '
                 "survey's speed limit, e.g. [0.8, 1.0, 1.1]")
        if (not isinstance(spread, list) or not spread
                or not all(_is_num(x) and 0 < x <= 2 for x in spread)):
            fail("spread", "must be a list of factors in (0, 2]", spread)
        speeds_t, spread_t = None, tuple(float(x) for x in spread)
        n = len(spread_t)
    else:
        if (not isinstance(speeds, list) or not speeds
                or not all(_is_num(x) and 0 < x <= _MAX_SPEED for x in speeds)):
            fail("speeds", f'must be a list of speeds in (0, {_MAX_SPEED:g}] m/s or '
                 '"speed limit"', speeds)
        if spread is not None:
            fail("spread", 'is used only with speeds = "speed limit"', spread)
        speeds_t, spread_t = tuple(float(x) for x in speeds), None
        n = len(speeds_t)
    w = e.get("speed_weights")
    if w is None:
        weights = tuple(1.0 / n for _ in range(n))
    else:
        if (not isinstance(w, list) or len(w) != n
                or not all(_is_num(x) and x >= 0 for x in w)):
            fail("speed_weights", f"must be a list of {n} numbers ≥ 0, one per speed", w)
        if abs(sum(w) - 1.0) > 1e-6:
            fail("speed_weights", "must sum to 1", w)
        weights = tuple(float(x) for x in w)
    model = e["model"]
    if not isinstance(model, str) or not model:
        fail("model", "must be a built-in vehicle name or a vehicle TOML file", model)
    vehicle = _load_model(where, label, base, model)
    from dafgen.vehicle.files import BUILTINS

    model_path = None if model in BUILTINS else str(base / model)
    return FleetVehicle(name, model, vehicle, float(share), speeds_t, spread_t, weights,
                        model_path)


def _load_model(where, label, base, model):
    from dafgen.vehicle.files import BUILTINS, VehicleFileError, load_vehicle

    spec = model if model in BUILTINS else str(base / model)
    try:
        vehicle, _ = load_vehicle(spec)
    except VehicleFileError as exc:
        raise FleetError(f"{where}: {label}: key 'model': {exc}") from None
    sl = vehicle.static_load
    if sl is None:
        raise FleetError(f"{where}: {label}: key 'model': vehicle {model!r} has no static load; "
                         "give its file static_load = [N per contact]")
    sl = np.asarray(sl, float)
    if not np.all(np.isfinite(sl) & (sl > 0)):
        raise FleetError(f"{where}: {label}: vehicle {model!r}: every static load must be > 0 "
                         f"N (the load ratio divides by it); got {sl.tolist()}")
    return vehicle

