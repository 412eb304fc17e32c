"""Survey definitions shared by the screening modules: the survey's columns, the result
columns, the geometric repair rule and the plausibility limits.

Survey columns (CSV or Parquet; :mod:`dafgen.screening.io` says how files are read)
---------------------------------------------------------------------------------------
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
"""

from __future__ import annotations

from dataclasses import dataclass

from dafgen.screening.io import SurveyError

__all__ = ["Columns", "resolve_columns", "RESULT_COLUMNS", "CASE_COLUMNS", "GEOMETRIC_RULE",
           "DEFAULT_EXPONENT", "PROFILE_SUFFIXES"]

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

MAX_DEPTH = 1.0      # m
MAX_WIDTH = 50.0     # m
MAX_SPEED = 70.0     # m/s (252 km/h)

PROFILE_SUFFIXES = (".csv", ".erd", ".txt")
"""A shape cell ending in one of these names a measured profile file (dafgen.Profile.read:
CSV x, z or ERD), relative to the survey's folder; its forces come from
``dafgen.road.road.traverse`` (t = 0 when the first contact is at the profile's first sample),
while the row's depth and width still give its geometry (the geometric rule)."""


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


