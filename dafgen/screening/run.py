"""Screening a pothole survey against a traffic fleet: ranked dynamic wheel loads (issue 12).

``dafgen.screen(survey, fleet)`` (and ``dafgen screen SURVEY --fleet FLEET.toml --out
RESULT.parquet``) computes, for every irregularity of a survey × every vehicle of a fleet ×
every speed, the whole-event tire forces of :meth:`dafgen.Vehicle.pothole` and ranks the
irregularities by the damage they do to the traffic that uses the road.

Conventions (SI units)
----------------------
F is the paper's Eq. (2) dynamic contact force, POSITIVE WHEN THE TIRE UNLOADS. Wheel loads
are positive pressing on the road: load = static_load − F. Over the whole event (t ≥ 0 from
the moment the first contact enters the pothole, through every passage and after it):

* ``event_peak`` [N]: sup |F|, max over the vehicle's contacts;
* ``max_load``, ``min_load`` [N]: extremes of static_load − F; ``load_ratio`` = max over the
  contacts of max_load / static_load (the peak load ratio); ``min_load_ratio`` = min over the
  contacts of min_load / static_load; ``lift_off`` = some contact's min_load < 0 (the tire
  leaves the road: the linear point-contact model is then outside its validity, and the
  loads of that case are an indicator only);
* ``damage`` [-] per passage = Σ over contacts (max_load / static_load)^n, n = ``exponent``
  (default 4). This is the AASHO fourth-power law (Highway Research Board, "The AASHO Road
  Test", Special Report 61E, 1962; later re-analyses give effective exponents from 3 to over
  6, e.g. TRL report LR979) applied to the peak wheel load of the passage: an INDICATOR for
  ranking, relative to the same vehicle standing still (damage = number of contacts), not
  a pavement model.

Per irregularity: the worst case (largest load ratio, with its vehicle and speed), the
largest event peak, the traffic-weighted damage per passage Σ_vehicles share ×
Σ_speeds weight × damage, and the rank by that damage (1 = most damaging).

Survey columns (CSV or Parquet; :mod:`dafgen.screening.io` says how files are read)
---------------------------------------------------------------------------------------
* ``id`` (required): any non-empty value;
* depth (required, > 0: a depression), exactly one of ``depth`` or ``depth_m`` [m], or
  ``depth_mm`` [mm]; depths above 1 m are refused as a likely unit mistake;
* width along the travel direction (required, > 0), ``width``/``width_m`` [m] or
  ``width_mm`` [mm]; widths above 50 m are refused;
* ``shape`` (optional): a library shape name (``dafgen.known_shapes()``), empty or absent
  meaning ``cosine``; or a measured profile file (``.csv``/``.erd``/``.txt``, relative to
  the survey's folder, :data:`PROFILE_SUFFIXES`), whose forces come from
  ``dafgen.road.road.traverse``;
* speed limit (optional; required when a fleet vehicle uses ``speeds = "speed limit"``):
  ``speed_limit``/``speed_limit_ms`` [m/s] or ``speed_limit_kmh`` [km/h];
* location (optional): ``chainage`` [m]; ``lon`` and ``lat`` [WGS84 degrees] (both or
  neither; with them the command also writes GeoJSON);
* any other column is carried through to the output untouched.

The numeric columns above appear in the output parsed as numbers, in the survey's own
units and under the survey's own names. A row that cannot be computed is kept in the
output with NaN results and a non-empty ``error`` ("column=value: why; …"); it is never
dropped. The output columns are ``row`` (1-based survey row) + the survey's columns +
:data:`RESULT_COLUMNS`; a survey column with one of those names is refused.

Fleet file (TOML)
-----------------
See :func:`load_fleet`.

Scale: the survey is processed in chunks of ``chunk_rows`` rows (bounded memory; the
cross product irregularity × vehicle × speed exists one chunk at a time). With
``dask=True`` the same per-chunk function (:func:`screen_chunk`) runs through
``dask.dataframe.map_partitions`` on a ``distributed`` cluster, on the same chunks, so the
results are identical. Within a chunk the rows are grouped by shape and
``vehicle.pothole`` is called once per (vehicle, shape) with arrays, at unit depth on the
distinct (width, speed) pairs only (the forces are linear in the depth:
:func:`_event_quantities`).
"""

from __future__ import annotations

import math
import re
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["screen", "screen_to_files", "screen_chunk", "load_fleet", "Fleet", "FleetVehicle",
           "FleetError", "SurveyError", "RESULT_COLUMNS", "GEOMETRIC_RULE", "DEFAULT_EXPONENT"]

DEFAULT_EXPONENT = 4.0
GEOMETRIC_RULE = (0.040, 0.200)
"""The usual geometric repair rule: repair when depth ≥ 40 mm AND width ≥ 200 mm [m, m]."""

RESULT_COLUMNS = ("worst_load_ratio", "worst_vehicle", "worst_speed", "worst_event_peak",
                  "min_load_ratio", "lift_off", "damage", "geometric_rule", "rank", "error")
"""Columns the screening adds to every survey row (besides ``row``)."""

CASE_COLUMNS = ("row", "id", "vehicle", "speed_slot", "speed", "weight", "event_peak",
                "max_load", "min_load", "load_ratio", "min_load_ratio", "lift_off",
                "worst_contact", "damage")
"""Columns of the per-case table (one line per irregularity × vehicle × speed), followed by
``event_peak_c{k}`` and ``load_ratio_c{k}`` per contact k = 1 … (NaN past a vehicle's
contacts)."""

_QTY = ("speed", "event_peak", "max_load", "min_load", "load_ratio", "min_load_ratio",
        "lift_off", "worst_contact", "damage")
_SEP = "|"
_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_-]*$")
_MAX_DEPTH = 1.0      # m
_MAX_WIDTH = 50.0     # m
_MAX_SPEED = 70.0     # m/s (252 km/h)


from dafgen.screening.io import SurveyError  # noqa: E402  (re-exported)
from dafgen.vehicle.response import MIN_WIDTH  # noqa: E402  (the runtime's narrowest width)


class FleetError(ValueError):
    """A fleet file that cannot be used; the message names the file, the vehicle and the key."""


# ============================================================================ fleet
@dataclass
class FleetVehicle:
    """One vehicle of a fleet: its model, static loads, share of traffic and speeds.

    ``speeds`` [m/s] is a tuple, or None when the speeds are the survey row's speed limit
    times ``spread``; ``speed_weights`` (sum 1) weight the speeds in the traffic damage.
    """

    name: str
    model: str
    vehicle: object
    share: float
    speeds: tuple | None
    spread: tuple | None
    speed_weights: tuple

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
    """The traffic: :class:`FleetVehicle` s whose shares sum to 1."""

    vehicles: list
    source: str = "<fleet>"
    description: str = ""

    @property
    def needs_speed_limit(self):
        return any(v.speeds is None for v in self.vehicles)

    @property
    def max_contacts(self):
        return max(v.n_contacts for v in self.vehicles)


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

    Raises :class:`FleetError` naming the file, the vehicle and the key for every rule.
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
    return FleetVehicle(name, model, vehicle, float(share), speeds_t, spread_t, weights)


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


# ============================================================================ columns
@dataclass(frozen=True)
class Columns:
    """Which survey column holds what, and its unit factor to SI."""

    id: str
    depth: str
    depth_scale: float
    width: str
    width_scale: float
    shape: str | None = None
    speed_limit: str | None = None
    speed_limit_scale: float = 1.0
    chainage: str | None = None
    lon: str | None = None
    lat: str | None = None
    numeric: tuple = ()


def resolve_columns(name, columns, fleet):
    """The :class:`Columns` of a survey with these column names; SurveyError if unusable."""
    cols = set(columns)

    def one_of(what, options, required=True):
        found = [c for c in options if c in cols]
        if len(found) > 1:
            raise SurveyError(f"{name}: columns {found[0]!r} and {found[1]!r} both give the "
                              f"{what}; keep one")
        if not found:
            if required:
                raise SurveyError(f"{name}: missing column for the {what}: one of "
                                  f"{', '.join(repr(o) for o in options)}")
            return None, 1.0
        return found[0], options[found[0]]

    clash = sorted(cols & (set(RESULT_COLUMNS) | {"row"}))
    if clash:
        raise SurveyError(f"{name}: column {clash[0]!r} has the name of an output column; "
                          "rename it")
    if "id" not in cols:
        raise SurveyError(f"{name}: missing column 'id' (one identifier per irregularity)")
    depth, ds = one_of("depth", {"depth": 1.0, "depth_m": 1.0, "depth_mm": 1e-3})
    width, ws = one_of("width", {"width": 1.0, "width_m": 1.0, "width_mm": 1e-3})
    if ("lon" in cols) != ("lat" in cols):
        raise SurveyError(f"{name}: columns 'lon' and 'lat' go together; only "
                          f"{'lon' if 'lon' in cols else 'lat'!r} is present")
    limit, ls = one_of("speed limit", {"speed_limit": 1.0, "speed_limit_ms": 1.0,
                                       "speed_limit_kmh": 1 / 3.6}, required=False)
    if limit is None and fleet.needs_speed_limit:
        who = next(v.name for v in fleet.vehicles if v.speeds is None)
        raise SurveyError(f"{name}: missing column for the speed limit ('speed_limit' [m/s] or "
                          f"'speed_limit_kmh' [km/h]): fleet vehicle {who!r} has speeds = "
                          '"speed limit"')
    numeric = tuple(c for c in (depth, width, limit, "chainage", "lon", "lat")
                    if c is not None and c in cols)
    return Columns(id="id", depth=depth, depth_scale=ds, width=width, width_scale=ws,
                   shape="shape" if "shape" in cols else None, speed_limit=limit,
                   speed_limit_scale=ls,
                   chainage="chainage" if "chainage" in cols else None,
                   lon="lon" if "lon" in cols else None,
                   lat="lat" if "lat" in cols else None, numeric=numeric)


@dataclass
class ScreenSpec:
    """Everything :func:`screen_chunk` needs (picklable: it travels to Dask workers)."""

    columns: Columns
    fleet: Fleet
    exponent: float = DEFAULT_EXPONENT
    package: str = "generated"
    survey_columns: tuple = ()
    known_shapes: tuple = field(default_factory=tuple)
    base_dir: str = "."      # profile files in the shape column are relative to it


# ============================================================================ one chunk
def _text(series):
    """Cells as stripped strings ('' for missing)."""
    import pandas as pd

    def one(v):
        if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)):
            return ""
        return str(v).strip()

    return np.asarray([one(v) for v in series.to_numpy(dtype=object)], dtype=object)


def _numbers(series):
    """(values float64 NaN where unusable, text, missing mask, bad mask)."""
    import pandas as pd

    n = len(series)
    if pd.api.types.is_numeric_dtype(series.dtype) and not pd.api.types.is_bool_dtype(
            series.dtype):
        vals = series.to_numpy(dtype=float, na_value=np.nan)
        missing = np.isnan(vals)
        bad = ~missing & ~np.isfinite(vals)
        text = np.asarray([repr(x) for x in vals], dtype=object)
        return np.where(bad, np.nan, vals), text, missing, bad
    text = _text(series)
    missing = text == "" if n else np.zeros(0, bool)
    vals = pd.to_numeric(pd.Series(text, dtype=object), errors="coerce").to_numpy(
        dtype=float, na_value=np.nan) if n else np.zeros(0)
    bad = ~missing & ~np.isfinite(vals)
    return np.where(bad | missing, np.nan, vals), text, missing, bad


def screen_chunk(df, spec):
    """Screen one chunk of survey rows (a DataFrame with ``row`` and the survey's columns).

    Returns one row per survey row: ``row``, the survey's columns (numbers parsed), the
    :data:`RESULT_COLUMNS` except ``rank``, and one column per (vehicle, speed slot,
    quantity) named ``vehicle|slot|quantity`` (split into the per-case table by
    :func:`cases_from_wide`). The same function runs in-process and on Dask workers.
    """
    import pandas as pd

    from dafgen.screening.io import FIELD_COUNT

    cs, fleet = spec.columns, spec.fleet
    n = len(df)
    errs = [[] for _ in range(n)]

    def flag(mask, col, text, why):
        for i in np.flatnonzero(mask):
            errs[i].append((col, text[i] if text is not None else "", why))

    if FIELD_COUNT in df.columns:
        fc = _text(df[FIELD_COUNT])
        flag(fc != "", "(line)", None, None)
        for i in np.flatnonzero(fc != ""):
            errs[i][-1] = ("(line)", "", fc[i])
    ids = _text(df[cs.id])
    flag(ids == "", cs.id, ids, "empty: every row needs an id")

    def number(col, scale, what, lo_rule, hi, required=True):
        vals, text, missing, bad = _numbers(df[col])
        if required:
            flag(missing, col, text, f"empty: the {what} is required")
        flag(bad, col, text, "not a finite number")
        si = vals * scale
        ok = np.isfinite(si)
        if lo_rule == "positive":
            flag(ok & (si <= 0), col, text, f"the {what} must be > 0")
        elif lo_rule == "width":     # the runtime's rule (dafgen.vehicle.response.MIN_WIDTH)
            flag(ok & (si < MIN_WIDTH), col, text, f"the {what} must be ≥ {MIN_WIDTH:g} m")
        if hi is not None:
            unit = "m" if what != "speed limit" else "m/s"
            flag(ok & (si > hi), col, text,
                 f"the {what} is implausible (> {hi:g} {unit} after unit conversion): check "
                 "the column's unit (its name gives it)")
        return si, vals

    depth, depth_raw = number(cs.depth, cs.depth_scale, "depth", "positive", _MAX_DEPTH)
    width, width_raw = number(cs.width, cs.width_scale, "width", "width", _MAX_WIDTH)
    profiles = {}
    if cs.shape is not None:
        shape = _text(df[cs.shape])
        shape = np.where(shape == "", "cosine", shape).astype(object)
        is_prof = np.asarray([str(x).lower().endswith(PROFILE_SUFFIXES) for x in shape],
                             dtype=bool)
        unknown = ~is_prof & np.asarray([x not in spec.known_shapes for x in shape], dtype=bool)
        flag(unknown, cs.shape, shape,
             f"unknown shape (library shapes: {', '.join(spec.known_shapes)}; or a profile "
             f"file ending in {', '.join(PROFILE_SUFFIXES)})")
        for i in np.flatnonzero(is_prof):
            key = shape[i]
            if key not in profiles:
                profiles[key] = _read_profile(spec.base_dir, key)
            if isinstance(profiles[key], str):
                errs[i].append((cs.shape, key, profiles[key]))
    else:
        shape = np.full(n, "cosine", dtype=object)
        is_prof = np.zeros(n, bool)
    parsed = {cs.depth: depth_raw, cs.width: width_raw}
    if cs.speed_limit is not None:
        limit, parsed[cs.speed_limit] = number(cs.speed_limit, cs.speed_limit_scale,
                                               "speed limit", "positive", _MAX_SPEED,
                                               required=fleet.needs_speed_limit)
    else:
        limit = np.full(n, np.nan)
    for col, lo, hi in ((cs.chainage, None, None), (cs.lon, -180.0, 180.0),
                        (cs.lat, -90.0, 90.0)):
        if col is None:
            continue
        vals, text, missing, bad = _numbers(df[col])
        flag(bad, col, text, "not a finite number")
        if lo is not None:
            flag(np.isfinite(vals) & ((vals < lo) | (vals > hi)), col, text,
                 f"must be within [{lo:g}, {hi:g}] degrees (WGS84)")
        parsed[col] = vals
    ok = np.asarray([not e for e in errs], dtype=bool)

    # ------------------------------------------------------------------ the cases
    out = {}
    for fv in fleet.vehicles:
        S, m = fv.n_speeds, fv.n_contacts
        blk = {q: np.full((n, S), np.nan) for q in _QTY}
        blk["per_peak"] = np.full((n, S, m), np.nan)
        blk["per_ratio"] = np.full((n, S, m), np.nan)
        out[fv.name] = blk
    groups = [(sh, np.flatnonzero(ok & ~is_prof & (shape == sh)))
              for sh in sorted(set(shape[ok & ~is_prof]))]
    groups += [(shape[i], np.array([i])) for i in np.flatnonzero(ok & is_prof)]
    for sh, idx in groups:
        for fv in fleet.vehicles:
            blk = out[fv.name]
            sp = fv.speed_grid(limit[idx])
            try:
                if sh in profiles:
                    q = _profile_quantities(fv, profiles[sh], sp)
                else:
                    q = _event_quantities(fv, sh, depth[idx, None], width[idx, None], sp,
                                          spec.package)
            except ValueError as exc:
                for i in idx:
                    errs[i].append(("(vehicle)", fv.name, f"the runtime refused: {exc}"))
                continue
            static = np.asarray(fv.static_load, float)
            ratio = q["max_load"] / static
            minr = q["min_load"] / static
            finite = (np.all(np.isfinite(q["event_peak"]), axis=(1, 2))
                      & np.all(np.isfinite(ratio), axis=(1, 2))
                      & np.all(np.isfinite(minr), axis=(1, 2)))
            for i in idx[~finite]:
                errs[i].append(("(vehicle)", fv.name,
                                "the runtime returned a non-finite force; not reported"))
            wc = np.argmax(ratio, axis=-1)
            blk["speed"][idx] = sp
            blk["event_peak"][idx] = np.max(q["event_peak"], axis=-1)
            blk["max_load"][idx] = np.take_along_axis(q["max_load"], wc[..., None], -1)[..., 0]
            blk["min_load"][idx] = np.min(q["min_load"], axis=-1)
            blk["load_ratio"][idx] = np.max(ratio, axis=-1)
            blk["min_load_ratio"][idx] = np.min(minr, axis=-1)
            blk["lift_off"][idx] = np.any(q["lift_off"], axis=-1)
            blk["worst_contact"][idx] = wc + 1
            blk["damage"][idx] = np.sum(ratio ** spec.exponent, axis=-1)
            blk["per_peak"][idx] = q["event_peak"]
            blk["per_ratio"][idx] = ratio
    ok = np.asarray([not e for e in errs], dtype=bool)

    # ------------------------------------------------------------------ per irregularity
    worst_ratio = np.full(n, np.nan)
    worst_vehicle = np.full(n, None, dtype=object)
    worst_speed = np.full(n, np.nan)
    worst_peak = np.full(n, np.nan)
    min_ratio = np.full(n, np.nan)
    lift = np.zeros(n, bool)
    damage = np.zeros(n)
    for fv in fleet.vehicles:
        blk = out[fv.name]
        with np.errstate(invalid="ignore"):
            r = np.where(ok[:, None], blk["load_ratio"], -np.inf)
            j = np.argmax(r, axis=1)
            rj = r[np.arange(n), j]
            better = rj > np.where(np.isnan(worst_ratio), -np.inf, worst_ratio)
        worst_ratio = np.where(better, rj, worst_ratio)
        worst_vehicle = np.where(better, fv.name, worst_vehicle)
        worst_speed = np.where(better, blk["speed"][np.arange(n), j], worst_speed)
        worst_peak = np.fmax(worst_peak, np.max(np.where(ok[:, None], blk["event_peak"],
                                                         -np.inf), axis=1))
        min_ratio = np.fmin(min_ratio, np.min(np.where(ok[:, None], blk["min_load_ratio"],
                                                       np.inf), axis=1))
        lift |= np.any(blk["lift_off"] == 1, axis=1)
        damage = damage + fv.share * (np.nan_to_num(blk["damage"]) @ np.asarray(
            fv.speed_weights))
    bad = ~ok
    for arr in (worst_ratio, worst_speed, worst_peak, min_ratio, damage):
        arr[bad] = np.nan
    worst_vehicle[bad] = None
    geo = (depth >= GEOMETRIC_RULE[0]) & (width >= GEOMETRIC_RULE[1])

    res = pd.DataFrame({"row": df["row"].to_numpy(dtype=np.int64)})
    for col in spec.survey_columns:
        if col in parsed:
            res[col] = np.asarray(parsed[col], dtype=float)
        else:
            res[col] = df[col].to_numpy() if n else df[col].iloc[:0].to_numpy()
            res[col] = res[col].astype(df[col].dtype)
    res["worst_load_ratio"] = worst_ratio
    res["worst_vehicle"] = pd.Series(worst_vehicle, dtype="str").where(ok, None) \
        if n else pd.Series([], dtype="str")
    res["worst_speed"] = worst_speed
    res["worst_event_peak"] = worst_peak
    res["min_load_ratio"] = min_ratio
    res["lift_off"] = pd.array(np.where(ok, lift, False), dtype="boolean")
    res.loc[bad, "lift_off"] = pd.NA
    res["damage"] = damage
    res["geometric_rule"] = pd.array(np.where(ok, geo, False), dtype="boolean")
    res.loc[bad, "geometric_rule"] = pd.NA
    res["error"] = pd.Series(["; ".join(_fmt_err(e) for e in er) for er in errs], dtype="str") \
        if n else pd.Series([], dtype="str")
    if "line" in df.columns:
        res["line"] = df["line"].to_numpy(dtype=np.int64)
    wide = {}
    K = fleet.max_contacts
    for fv in fleet.vehicles:
        blk = out[fv.name]
        for s in range(fv.n_speeds):
            pre = f"{fv.name}{_SEP}{s + 1}{_SEP}"
            for q in _QTY:
                wide[pre + q] = blk[q][:, s]
            for k in range(K):
                wide[pre + f"event_peak_c{k + 1}"] = (blk["per_peak"][:, s, k]
                                                      if k < fv.n_contacts else np.full(n, np.nan))
                wide[pre + f"load_ratio_c{k + 1}"] = (blk["per_ratio"][:, s, k]
                                                      if k < fv.n_contacts else np.full(n, np.nan))
    res = pd.concat([res, pd.DataFrame(wide, index=res.index)], axis=1)
    return res


def _fmt_err(e):
    col, val, why = e
    if col == "(line)":
        return why
    if col == "(vehicle)":
        return f"vehicle {val}: {why}"
    return f"{col}={val!r}: {why}"


_MIN_CASES = 9
"""A runtime call with fewer (width, speed) pairs is padded to this many with the distinct
pairs of :data:`_PAD` (their results are dropped), so that the generated functions always
take their array paths: their small-call paths (up to 8 values) round differently in the last
bits (see :data:`CROSS_CHUNK`)."""

_PAD = np.column_stack([np.linspace(0.11, 0.99, 9), np.full(9, 13.7)])
"""Padding pairs (width [m], speed [m/s]): distinct, so that no two share a γ."""


CONNECT_TIMEOUT = 30.0
"""Seconds to wait for the scheduler given with ``scheduler=`` / ``--scheduler`` before the
clear "cannot connect" error."""


PROFILE_SUFFIXES = (".csv", ".erd", ".txt")
"""A shape cell ending in one of these names a measured profile file (dafgen.Profile.read:
CSV x, z or ERD), relative to the survey's folder; its forces come from
``dafgen.road.road.traverse`` (t = 0 when the first contact is at the profile's first sample),
while the row's depth and width still give its geometry (the geometric rule)."""


def _read_profile(base, name):
    """A dafgen.Profile, or the reason (a string) why the file cannot be used."""
    from dafgen.road.profile import Profile

    path = Path(name) if Path(name).is_absolute() else Path(base) / name
    if not path.is_file():
        return f"no such profile file ({path})"
    try:
        return Profile.read(path)
    except (ValueError, OSError) as exc:
        return f"profile file cannot be used: {str(exc).splitlines()[0]}"


def _profile_quantities(fv, profile, speed):
    """Whole-event quantities of one profile row, shaped (1, S, m)."""
    from dafgen.road.road import traverse

    r = traverse(fv.vehicle, profile, speed[0])
    return {k: np.asarray(getattr(r, k))[None] for k in ("event_peak", "max_load",
                                                         "min_load", "lift_off")}


def _event_quantities(fv, shape, depth, width, speed, package):
    """Whole-event quantities of one (vehicle, shape) group, each shaped (k, S, m).

    The forces are linear in the depth (Eq. 1 is linear and the road is −depth·r̃), so the
    runtime is called at unit depth, once per DISTINCT (width, speed) pair, and each row's
    signed extremes are its depth times those: F = depth·F₁, so max F = depth·max F₁,
    min F = depth·min F₁ (depth > 0), event_peak = max(max F, −min F), max_load =
    static_load − min F, min_load = static_load − max F, lift-off where min_load < 0.
    Surveys record widths to a mm and speeds come from a few limits, so pairs repeat a lot.
    With ``CROSS_CHUNK`` the unit-depth extremes are kept between chunks in this process
    (:data:`_UNIT_CACHE`, bounded by ``CACHE_PAIRS``) and only new pairs are computed."""
    from dafgen.library import daf

    k, S = speed.shape
    pairs = np.stack([np.broadcast_to(np.asarray(width, float).reshape(k, 1), (k, S)),
                      speed], axis=-1).reshape(-1, 2)
    uniq, inv = np.unique(pairs, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    u = uniq.shape[0]
    m = fv.n_contacts
    hi, lo = np.empty((u, m)), np.empty((u, m))
    cache = _unit_cache(fv, shape, package) if CROSS_CHUNK else None
    if cache is not None:
        known = [cache.get((w, v)) for w, v in uniq.tolist()]
        todo = np.array([i for i, e in enumerate(known) if e is None], dtype=int)
        for i, e in enumerate(known):
            if e is not None:
                hi[i], lo[i] = e[0], e[1]
    else:
        todo = np.arange(u)
    if todo.size:
        q = uniq[todo]
        if todo.size < _MIN_CASES:
            q = np.concatenate([q, _PAD[:_MIN_CASES - todo.size]])
        r = fv.vehicle.pothole(daf(shape, package), 1.0, q[:, 0], q[:, 1])
        hi[todo] = np.asarray(r.max_force).reshape(-1, m)[:todo.size]
        lo[todo] = np.asarray(r.min_force).reshape(-1, m)[:todo.size]
        if cache is not None:
            if sum(len(c) for c in _UNIT_CACHE.values()) + todo.size > CACHE_PAIRS:
                for c in _UNIT_CACHE.values():
                    c.clear()
            both = np.stack([hi[todo], lo[todo]], axis=1)  # (n, 2, m)
            for j, i in enumerate(todo.tolist()):
                cache[tuple(uniq[i].tolist())] = both[j]
    d = np.asarray(depth, float).reshape(k, 1, 1)
    hi = d * hi[inv].reshape(k, S, m)
    lo = d * lo[inv].reshape(k, S, m)
    static = np.asarray(fv.static_load, float)
    min_load = static - hi
    return {"event_peak": np.maximum(hi, -lo), "max_load": static - lo,
            "min_load": min_load, "lift_off": min_load < 0}


CROSS_CHUNK = False
"""Keep unit-depth extremes between chunks (see :func:`_event_quantities`). Off: a case's
result is independent of its batch in the engine, but the generated phi/phi_partial take
different (equally accurate) routes for small calls (≤ 8 / ≤ 64 values) and for tables
sized by the call, which differ in the last bit; pairs cached from a small call then
differ by 1 ulp from the Dask path's (found by tests/test_screen_dask.py on 5 of 36 000
values). Per-chunk deduplication keeps both paths bit-identical."""

CACHE_PAIRS = 400_000
"""At most this many (width, speed) pairs kept in all (then the cache restarts): about
250 + 16·m bytes each, so ≤ about 130 MB."""

_UNIT_CACHE: dict = {}


def _unit_cache(fv, shape, package):
    """The per-process cache of one (vehicle, shape, package): keyed by the vehicle's modal
    data (content, not identity: Dask workers get copies)."""
    import hashlib

    h = hashlib.sha1()
    for a in fv.vehicle.modal_terms():
        a = np.ascontiguousarray(a)
        h.update(str(a.dtype).encode() + str(a.shape).encode() + a.tobytes())
    key = (h.hexdigest(), str(shape), str(package))
    return _UNIT_CACHE.setdefault(key, {})


# ============================================================================ splitting
def summary_from_wide(wide):
    """The per-irregularity part of :func:`screen_chunk`'s output (no case columns)."""
    keep = [c for c in wide.columns if _SEP not in c and c != "line"]
    return wide[keep]


def cases_from_wide(wide, fleet):
    """The per-case table: one line per computed irregularity × vehicle × speed."""
    import pandas as pd

    ok = (wide["error"] == "").to_numpy()
    sub = wide[ok]
    K = fleet.max_contacts
    frames = []
    for vi, fv in enumerate(fleet.vehicles):
        for s in range(fv.n_speeds):
            pre = f"{fv.name}{_SEP}{s + 1}{_SEP}"
            w = np.full(len(sub), fv.share * fv.speed_weights[s])
            d = {"row": sub["row"].to_numpy(), "id": sub["id"].to_numpy(),
                 "vehicle": np.full(len(sub), fv.name, dtype=object),
                 "speed_slot": np.full(len(sub), s + 1, dtype=np.int64),
                 "speed": sub[pre + "speed"].to_numpy(), "weight": w}
            for q in _QTY[1:]:
                d[q] = sub[pre + q].to_numpy()
            for k in range(K):
                d[f"event_peak_c{k + 1}"] = sub[pre + f"event_peak_c{k + 1}"].to_numpy()
                d[f"load_ratio_c{k + 1}"] = sub[pre + f"load_ratio_c{k + 1}"].to_numpy()
            f = pd.DataFrame(d)
            f["_order"] = vi * 1000 + s
            frames.append(f)
    if frames:
        cases = pd.concat(frames, ignore_index=True)
    else:  # pragma: no cover - a fleet has at least one vehicle
        cases = pd.DataFrame(columns=CASE_COLUMNS)
    cases = cases.sort_values(["row", "_order"], kind="mergesort").drop(columns="_order")
    cases["lift_off"] = cases["lift_off"].astype(bool)
    cases["worst_contact"] = cases["worst_contact"].astype(np.int64)
    cases["vehicle"] = cases["vehicle"].astype("str")
    cases.index = pd.RangeIndex(len(cases))
    return cases


def rank_by_damage(damage):
    """Rank 1 = largest damage; ties keep survey order; NaN (failed rows) get no rank."""
    import pandas as pd

    d = np.asarray(damage, float)
    rank = np.zeros(d.size, dtype=np.int64)
    good = np.flatnonzero(np.isfinite(d))
    order = good[np.argsort(-d[good], kind="stable")]
    rank[order] = np.arange(1, order.size + 1)
    return pd.arrays.IntegerArray(rank, ~np.isfinite(d))


# ============================================================================ driving
def _prepare(survey, fleet, exponent, chunk_rows, package):
    from dafgen.library import known_shapes
    from dafgen.screening.io import open_survey, plan_parts

    if not isinstance(fleet, Fleet):
        fleet = load_fleet(fleet)
    if not (isinstance(exponent, int | float) and math.isfinite(exponent) and exponent > 0):
        raise ValueError(f"exponent must be a finite number > 0; got {exponent!r}")
    src = open_survey(survey)
    cols = resolve_columns(src.name, src.columns, fleet)
    base = Path(src.name).resolve().parent if src.kind != "frame" else Path.cwd()
    spec = ScreenSpec(cols, fleet, float(exponent), package, src.columns,
                      tuple(known_shapes(package)), str(base))
    parts = plan_parts(src, chunk_rows)
    return src, parts, spec


def iter_wide(src, parts, spec, *, dask=False, scheduler=None, n_workers=2, progress=False):
    """Yield :func:`screen_chunk`'s output part by part, in survey order."""
    from dafgen.screening.io import read_part

    bar = _progress(src.n_rows, progress)
    try:
        if not dask:
            # one BLAS thread, as on Dask workers (distributed starts them with
            # OPENBLAS/OMP/MKL_NUM_THREADS=1): a threaded matrix product may round the last
            # bit differently, and the two paths must agree exactly
            from threadpoolctl import threadpool_limits

            for part in parts:
                with threadpool_limits(limits=1, user_api="blas"):
                    wide = screen_chunk(read_part(src, part), spec)
                bar.update(part.n_rows)
                yield wide
        else:
            for part, wide in _iter_dask(src, parts, spec, scheduler, n_workers):
                bar.update(part.n_rows)
                yield wide
    finally:
        bar.close()


def _progress(total, enabled):
    from tqdm import tqdm

    return tqdm(total=total, unit="row", file=sys.stderr, disable=not enabled,
                desc="screening", dynamic_ncols=True)


class _ReadPart:
    """Picklable partition reader for dask.dataframe.from_map."""

    def __init__(self, src):
        self.src = src

    def __call__(self, part):
        from dafgen.screening.io import read_part

        return read_part(self.src, part)


def _identity(frame):
    return frame


def _iter_dask(src, parts, spec, scheduler, n_workers):
    import dask
    import dask.dataframe as dd
    from distributed import Client, LocalCluster

    from dafgen.screening.io import Part, read_part

    # Dask would turn text columns into its own string type; keep pandas' own so that the
    # frames are the in-process ones exactly.
    with dask.config.set({"dataframe.convert-string": False}):
        yield from _iter_dask_inner(src, parts, spec, scheduler, n_workers, dd, Client,
                                    LocalCluster, Part, read_part)


def _iter_dask_inner(src, parts, spec, scheduler, n_workers, dd, Client, LocalCluster, Part,
                     read_part):
    import logging
    from collections import deque

    empty = read_part(src, Part(0, 0, 0)) if src.kind != "csv" else read_part(
        src, Part(0, 0, 0, first_line=src.header_line + 1))
    if src.kind == "frame":
        ddf = dd.from_map(_identity, [read_part(src, p) for p in parts], meta=empty,
                          enforce_metadata=False)
    else:
        ddf = dd.from_map(_ReadPart(src), parts, meta=empty, enforce_metadata=False)
    meta = screen_chunk(empty, spec)
    wide = ddf.map_partitions(screen_chunk, spec, meta=meta, enforce_metadata=False)
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None,
                               silence_logs=logging.ERROR)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            raise ValueError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    try:
        nworkers = max(1, len(client.scheduler_info().get("workers", {})))
        window = 2 * nworkers + 1
        pending = deque()
        nxt = 0
        for i in range(len(parts)):
            while nxt < len(parts) and nxt < i + window:
                pending.append(client.compute(wide.partitions[nxt]))
                nxt += 1
            fut = pending.popleft()
            result = fut.result()
            fut.release()
            yield parts[i], result
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def screen(survey, fleet, *, exponent=DEFAULT_EXPONENT, chunk_rows=20_000, dask=False,
           scheduler=None, n_workers=2, progress=False, cases=False, package="generated"):
    """Screen a pothole survey against a fleet; returns a pandas DataFrame per irregularity.

    Parameters
    ----------
    survey : path (.csv, .parquet) or pandas.DataFrame
        One row per irregularity; columns in the module docstring (depth, width in m or mm,
        speed limit in m/s or km/h, lon/lat in degrees).
    fleet : path of a fleet TOML file, or a :class:`Fleet`
    exponent : float
        n of the damage indicator Σ (max_load/static_load)^n (default 4, AASHO).
    chunk_rows : int
        Rows per chunk (bounded memory: about chunk_rows × vehicles × speeds cases at once).
    dask, scheduler, n_workers
        Run the chunks through dask.dataframe.map_partitions on a distributed cluster: a
        new LocalCluster of ``n_workers`` processes on 127.0.0.1, or the scheduler at
        ``scheduler`` (e.g. "tcp://127.0.0.1:8786"). Same chunks, identical results.
    cases : bool
        Also return the per-case table (irregularity × vehicle × speed): (summary, cases).
    package : str
        The generated DAF package to take shapes from (default the library).

    The summary has ``row`` (1-based survey row), the survey's columns, and
    :data:`RESULT_COLUMNS`; loads are positive pressing on the road, F positive when the
    tire unloads; speeds m/s; forces N. Rows that failed have NaN results, ``rank`` <NA>
    and the reason in ``error``. Raises SurveyError / FleetError / ValueError for input
    that cannot be screened at all.
    """
    import pandas as pd

    src, parts, spec = _prepare(survey, fleet, exponent, chunk_rows, package)
    summaries, case_frames = [], []
    for wide in iter_wide(src, parts, spec, dask=dask, scheduler=scheduler,
                          n_workers=n_workers, progress=progress):
        summaries.append(summary_from_wide(wide))
        if cases:
            case_frames.append(cases_from_wide(wide, spec.fleet))
    if summaries:
        summary = pd.concat(summaries, ignore_index=True)
    else:
        from dafgen.screening.io import Part, read_part
        summary = summary_from_wide(screen_chunk(read_part(src, Part(0, 0, 0)), spec))
    summary = _insert_rank(summary)
    if not cases:
        return summary
    if case_frames:
        allcases = pd.concat(case_frames, ignore_index=True)
    else:
        from dafgen.screening.io import Part, read_part
        allcases = cases_from_wide(screen_chunk(read_part(src, Part(0, 0, 0)), spec),
                                   spec.fleet)
    return summary, allcases


def _insert_rank(summary, rank=None):
    rank = rank_by_damage(summary["damage"].to_numpy()) if rank is None else rank
    pos = list(summary.columns).index("error")
    summary = summary.copy()
    summary.insert(pos, "rank", rank)
    return summary


# ============================================================================ files
@dataclass
class ScreenReport:
    """What :func:`screen_to_files` did: counts, the failed rows, the written files."""

    n_rows: int = 0
    n_failed: int = 0
    n_lift_off: int = 0
    errors: list = field(default_factory=list)     # (row, line, message), first 1000
    files: list = field(default_factory=list)
    top: object = None                              # the 10 highest-ranked rows
    geometric: dict = field(default_factory=dict)   # comparison with the geometric rule


MAX_LISTED_ERRORS = 1000


def screen_to_files(survey, fleet, out, *, cases_out=None, csv=False, geojson=None,
                    figure=None, exponent=DEFAULT_EXPONENT, chunk_rows=20_000, dask=False,
                    scheduler=None, n_workers=2, progress=False, package="generated"):
    """Screen and write the results; returns a :class:`ScreenReport`.

    * ``out`` (.parquet): one row per irregularity (as :func:`screen` returns);
    * ``cases_out`` (default ``<out stem>.cases.parquet``): one row per irregularity ×
      vehicle × speed (:data:`CASE_COLUMNS`);
    * ``csv=True``: CSV copies of both (``.csv`` next to them);
    * ``geojson`` (default ``<out stem>.geojson`` when the survey has lon/lat, False for
      none): a FeatureCollection of points with the per-irregularity columns;
    * ``figure`` (a .png path, or None): load ratio against depth and width with the
      geometric repair rule drawn.

    The survey streams through in chunks: the per-case table is written chunk by chunk and
    the per-irregularity table is ranked in a second pass over a temporary file, so memory
    stays bounded by the chunk size (plus a few numbers per row for the ranking and the
    figure). Every file is written under a temporary name in its folder and renamed only
    when all of them are complete: they appear whole or not at all.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    from dafgen.screening.io import AtomicFile

    out = Path(out)
    src, parts, spec = _prepare(survey, fleet, exponent, chunk_rows, package)
    stem = out.with_suffix("")
    cases_out = Path(cases_out) if cases_out else Path(str(stem) + ".cases.parquet")
    has_geo = spec.columns.lon is not None
    if geojson is None:
        geojson = Path(str(stem) + ".geojson") if has_geo else None
    elif geojson is False:
        geojson = None
    else:
        geojson = Path(geojson)
        if not has_geo:
            raise SurveyError(f"{src.name}: GeoJSON needs 'lon' and 'lat' columns")
    targets = {"summary": out, "cases": cases_out}
    if csv:
        targets["summary_csv"] = out.with_suffix(".csv")
        targets["cases_csv"] = cases_out.with_suffix(".csv")
    if geojson is not None:
        targets["geojson"] = geojson
    if figure:
        targets["figure"] = Path(figure)
    names = [str(p.resolve()) for p in targets.values()]
    if len(set(names)) != len(names):
        raise ValueError("output files must all be different paths")
    atomics = {k: AtomicFile(p) for k, p in targets.items()}
    scratch = AtomicFile(out.with_name(f".{out.name}.unranked"))
    tmp = {}
    report = ScreenReport(n_rows=src.n_rows)
    try:
        for k, a in atomics.items():
            tmp[k] = a.__enter__()
        unranked = scratch.__enter__()
        writers = {}
        damage, depth, width, ratio, lift = [], [], [], [], []
        for wide in iter_wide(src, parts, spec, dask=dask, scheduler=scheduler,
                              n_workers=n_workers, progress=progress):
            summ = summary_from_wide(wide)
            cases = cases_from_wide(wide, spec.fleet)
            _write_parquet(writers, "unranked", unranked, summ)
            _write_parquet(writers, "cases", tmp["cases"], cases)
            if csv:
                _write_csv(writers, "cases_csv", tmp["cases_csv"], cases)
            damage.append(summ["damage"].to_numpy(dtype=float))
            d_si, w_si = _si_depth_width(summ, spec.columns)
            depth.append(d_si)
            width.append(w_si)
            ratio.append(summ["worst_load_ratio"].to_numpy(dtype=float))
            lift.append(summ["lift_off"].fillna(False).to_numpy(dtype=bool))
            bad = wide["error"] != ""
            report.n_failed += int(bad.sum())
            lines = wide["line"].to_numpy() if "line" in wide.columns else None
            for i in np.flatnonzero(bad.to_numpy()):
                if len(report.errors) < MAX_LISTED_ERRORS:
                    report.errors.append((int(wide["row"].iat[i]),
                                          None if lines is None else int(lines[i]),
                                          wide["error"].iat[i]))
        if "unranked" not in writers:  # an empty survey: write the empty tables
            from dafgen.screening.io import Part, read_part
            wide = screen_chunk(read_part(src, Part(0, 0, 0)), spec)
            _write_parquet(writers, "unranked", unranked, summary_from_wide(wide))
            _write_parquet(writers, "cases", tmp["cases"], cases_from_wide(wide, spec.fleet))
        for w in writers.values():
            w.close()
        writers.clear()
        damage = np.concatenate(damage) if damage else np.zeros(0)
        rank = rank_by_damage(damage)
        lift = np.concatenate(lift) if lift else np.zeros(0, bool)
        report.n_lift_off = int(lift.sum())
        # second pass: rank, final Parquet / CSV / GeoJSON
        geo_f = open(tmp["geojson"], "w") if "geojson" in tmp else None
        try:
            if geo_f:
                geo_f.write('{"type": "FeatureCollection", "features": [\n')
            first_feature = True
            start = 0
            top = []
            f = pq.ParquetFile(unranked)
            for batch in f.iter_batches(batch_size=chunk_rows):
                summ = pa.Table.from_batches([batch]).to_pandas()
                summ = _insert_rank(summ, rank[start:start + len(summ)])
                start += len(summ)
                _write_parquet(writers, "summary", tmp["summary"], summ)
                if csv:
                    _write_csv(writers, "summary_csv", tmp["summary_csv"], summ)
                if geo_f:
                    first_feature = _write_features(geo_f, summ, spec.columns, first_feature)
                top.append(summ[summ["rank"].fillna(10 ** 12) <= 10])
            if geo_f:
                geo_f.write("]}\n")
        finally:
            if geo_f:
                geo_f.close()
        if "summary" not in writers:
            _write_parquet(writers, "summary", tmp["summary"],
                           _insert_rank(pq.read_table(unranked).to_pandas(), rank))
        for w in writers.values():
            w.close()
        writers.clear()
        import pandas as pd

        report.top = (pd.concat(top).sort_values("rank") if top else None)
        depth = np.concatenate(depth) if depth else np.zeros(0)
        width = np.concatenate(width) if width else np.zeros(0)
        ratio = np.concatenate(ratio) if ratio else np.zeros(0)
        report.geometric = geometric_comparison(depth, width, damage, rank)
        if "figure" in tmp:
            from dafgen.screening.plot import screening_figure

            fig = screening_figure(depth, width, ratio, lift, title=Path(src.name).name)
            fig.savefig(tmp["figure"], dpi=120, format="png")
            import matplotlib.pyplot as plt

            plt.close(fig)
    except BaseException as exc:
        for w in writers.values():
            try:
                w.close()
            except Exception:
                pass
        for a in atomics.values():
            if a.tmp is not None:
                a.__exit__(type(exc), exc, None)
        if scratch.tmp is not None:
            scratch.__exit__(type(exc), exc, None)
        raise
    for a in atomics.values():
        a.__exit__(None, None, None)
    scratch.__exit__(RuntimeError, None, None)  # the scratch file is removed, never kept
    report.files = [str(p) for p in targets.values()]
    return report


def _si_depth_width(summ, cs):
    return (summ[cs.depth].to_numpy(dtype=float) * cs.depth_scale,
            summ[cs.width].to_numpy(dtype=float) * cs.width_scale)


def geometric_comparison(depth, width, damage, rank):
    """How the ranking by load differs from the geometric rule (depth ≥ 40 mm, width ≥ 200 mm).

    With N_g = rows the rule selects: the share of the top N_g rows by damage that the rule
    also selects, and how many rule-selected rows rank below N_g.
    """
    ok = np.isfinite(damage)
    rule = ok & (depth >= GEOMETRIC_RULE[0]) & (width >= GEOMETRIC_RULE[1])
    n_rule = int(rule.sum())
    r = np.asarray(rank.to_numpy(dtype="float64", na_value=np.nan)) if hasattr(
        rank, "to_numpy") else np.asarray(rank, float)
    top = ok & (r <= n_rule)
    both = int((top & rule).sum())
    return {"computed": int(ok.sum()), "rule_selected": n_rule, "top_by_damage": int(top.sum()),
            "both": both, "overlap": both / n_rule if n_rule else float("nan")}


def _write_parquet(writers, key, path, frame):
    import pyarrow as pa
    import pyarrow.parquet as pq

    if key not in writers:
        table = pa.Table.from_pandas(frame, preserve_index=False)
        writers[key] = pq.ParquetWriter(path, table.schema)
        writers[key].write_table(table)
        return
    w = writers[key]
    table = pa.Table.from_pandas(frame, schema=w.schema, preserve_index=False)
    w.write_table(table)


class _CsvWriter:
    def __init__(self, path):
        self.f = open(path, "w", newline="")
        self.header = True

    def write(self, frame):
        frame.to_csv(self.f, index=False, header=self.header, lineterminator="\n")
        self.header = False

    def close(self):
        self.f.close()


def _write_csv(writers, key, path, frame):
    if key not in writers:
        writers[key] = _CsvWriter(path)
    writers[key].write(frame)


def _json_value(v):
    import pandas as pd

    if v is None or v is pd.NA:
        return None
    if isinstance(v, float | np.floating):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_ | bool):
        return bool(v)
    if isinstance(v, str | int):
        return v
    try:
        if pd.isna(v):
            return None
    except (TypeError, ValueError):
        pass
    return str(v)


def _json_column(series):
    """A column as a list of JSON-ready Python values (the rule of :func:`_json_value`),
    vectorised for numeric and boolean columns."""
    x = series.to_numpy()
    if x.dtype.kind == "f":
        return np.where(np.isfinite(x), x, None).tolist()
    if x.dtype.kind in "iub":
        return x.tolist()
    return [_json_value(v) for v in x]


def _write_features(f, summ, cs, first):
    import json

    cols = list(summ.columns)
    lon = summ[cs.lon].to_numpy(dtype=float)
    lat = summ[cs.lat].to_numpy(dtype=float)
    values = [_json_column(summ[c]) for c in cols]
    ok = (np.isfinite(lon) & np.isfinite(lat) & (np.abs(lon) <= 180) & (np.abs(lat) <= 90))
    lon_l, lat_l, ok_l = lon.tolist(), lat.tolist(), ok.tolist()
    dumps = json.JSONEncoder(ensure_ascii=False, allow_nan=False).encode
    for i, rec in enumerate(zip(*values)):
        geom = {"type": "Point", "coordinates": [lon_l[i], lat_l[i]]} if ok_l[i] else None
        feat = {"type": "Feature", "geometry": geom, "properties": dict(zip(cols, rec))}
        f.write(("" if first else ",\n") + dumps(feat))
        first = False
    return first
