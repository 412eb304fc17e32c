"""``dafgen forces``, ``dafgen map`` and ``dafgen verify``: the vehicle runtime on the command line.

* ``forces``: per contact the whole event (event peak and where it is, passage peak, after
  peak, max/min wheel load against the static load, a lift-off warning), then amplitude,
  phase and peak of every harmonic (contact point × mode) after the pothole; ``--json``;
* ``map``: maps over a grid of widths × speeds (``--quantity``: event-peak, passage-peak,
  after-peak, load-ratio, or the per-harmonic amplitude/peak panels), drawn with matplotlib;
* ``verify``: the analytic force history over the whole event against direct time
  integration for one case.

Sign convention: F is the paper's Eq. (2) dynamic contact force, positive when the tire
unloads; the wheel load is static_load − F (positive pressing on the road). Two time
origins: "t" from the first contact's entry (whole event) and "after T_p" from the last exit.

Vehicles: a built-in name or a TOML file (:mod:`dafgen.vehicle.files`). Shapes: a library name,
or a shape in a package made by ``dafgen generate --out DIR`` (``--package DIR``).
Units: SI (depth, width m; speed m/s; time s; frequency Hz; force N; phase rad).
Exit status: 0 success, 1 ``verify`` disagreement above the tolerance, 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

__all__ = ["register"]

VERIFY_TOLERANCE = 1e-7
"""Largest accepted max|F_analytic − F_simulated| over the event, relative to max|F_simulated|."""

QUANTITIES = ("harmonics", "event-peak", "passage-peak", "after-peak", "load-ratio")


# ---------------------------------------------------------------------- argument types
def _number(rule, test):
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not math.isfinite(value) or not test(value):
            raise argparse.ArgumentTypeError(f"must be {rule}; got {text}")
        return value

    return parse


_depth = _number("a finite depth != 0 m (> 0 a depression, < 0 a bump)", lambda x: x != 0)
_positive = _number("a finite number > 0", lambda x: x > 0)


def _grid(text):
    """'a:b:n' → n evenly spaced values from a to b (0 < a < b, n ≥ 2 an integer)."""
    parts = text.split(":")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"must be start:stop:count, e.g. 0.1:2:50; got {text!r}")
    try:
        a, b = float(parts[0]), float(parts[1])
        n = int(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be start:stop:count with numbers start, stop and an integer count; "
            f"got {text!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and 0 < a < b):
        raise argparse.ArgumentTypeError(f"start and stop must be finite with 0 < start < stop; "
                                         f"got {text!r}")
    if n < 2:
        raise argparse.ArgumentTypeError(f"count must be an integer ≥ 2; got {text!r}")
    return np.linspace(a, b, n)


def _common(p, one_case=True, pothole_required=True):
    p.add_argument("--vehicle", default="quarter-car",
                   help="built-in (quarter-car, half-car, sdof, golden-car) or a TOML vehicle "
                        "file (see examples/); default quarter-car")
    p.add_argument("--shape", default="cosine", help="library shape name (default cosine)")
    p.add_argument("--package", metavar="DIR", default=None,
                   help="take the shape from a package made by `dafgen generate --out DIR`")
    if one_case:
        extra = "" if pothole_required else " (not with --profile/--road)"
        p.add_argument("--depth", type=_depth, required=pothole_required,
                       help="peak-to-peak depth a [m]; > 0 a depression, < 0 a bump" + extra)
        p.add_argument("--width", type=_positive, required=pothole_required,
                       help="pothole width b [m]" + extra)
        p.add_argument("--speed", type=_positive, required=True, help="vehicle speed v [m/s]")


def register(subparsers):
    """Add the ``forces``, ``map`` and ``verify`` subcommands to ``dafgen``'s subparsers."""
    f = subparsers.add_parser(
        "forces", help="tire forces over the whole event of one pothole (table or --json)",
        description="Per contact: event peak of |F| [N] and when/where, passage peak, "
                    "after-T_p peak, max/min wheel load [N] against the static load and a "
                    "lift-off warning; then amplitude [N], phase [rad] and peak [N] of every "
                    "harmonic (contact point × mode) after the pothole. F is Eq. (2), positive "
                    "when the tire unloads; wheel load = static load − F. Instead of one "
                    "library pothole (--shape, --depth, --width): a measured profile "
                    "(--profile FILE, CSV or ERD) or a road of features (--road FILE.toml); "
                    "each optionally with a tire footprint (--footprint L).")
    _common(f, pothole_required=False)
    f.add_argument("--json", action="store_true", help="print JSON instead of a table")
    src = f.add_mutually_exclusive_group()
    src.add_argument("--profile", metavar="FILE", default=None,
                     help="a road profile file (CSV x,z or ERD; heights up positive, a "
                          "pothole is negative z); t = 0 when the first contact is at its "
                          "first sample")
    src.add_argument("--road", metavar="FILE.toml", default=None,
                     help="a road of features at positions (TOML, [[feature]] tables; see "
                          "dafgen.Road.read); t = 0 when the first contact is at position 0")
    f.add_argument("--units", metavar="U", default=None,
                   help="with --profile: units of x and z (m, mm, cm, km, in, ft; or X,Z e.g. "
                        "m,mm) when the file does not state them (default m)")
    f.add_argument("--footprint", metavar="L", type=_positive, default=None,
                   help="tire contact length L [m] > 0 (the road is averaged over L, exactly "
                        "for library shapes and profiles; t = 0 when the front edge of the "
                        "first patch is at the road's position 0 / the pothole's start)")
    f.add_argument("--history", metavar="FILE.csv", default=None,
                   help="also write the force history F(t) [N] per contact (and the wheel "
                        "loads if the vehicle has a static load) to a CSV file; time origin "
                        "in its header")
    f.add_argument("--history-points", metavar="N", type=int, default=2001,
                   help="samples in --history (default 2001, evenly spaced from t = 0 to the "
                        "end of the passage plus the decay of the slowest mode, e^-4)")
    f.set_defaults(func=_forces)

    m = subparsers.add_parser(
        "map", help="force maps over widths × speeds (PNG)",
        description="Over a grid of pothole widths [m] × speeds [m/s], per contact point: "
                    "--quantity harmonics (default) draws the amplitude [N] and peak after T_p "
                    "[N] of every mode and the peak of the summed force; event-peak, "
                    "passage-peak and after-peak draw that peak of |F| [N]; load-ratio draws "
                    "max_load/static_load. Cells where the tire lifts off (min load < 0) are "
                    "hatched.")
    _common(m, one_case=False)
    m.add_argument("--depth", type=_depth, default=0.01,
                   help="peak-to-peak depth a [m] (default 0.01; forces scale with it)")
    m.add_argument("--widths", type=_grid, required=True, metavar="A:B:N",
                   help="N widths from A to B [m]")
    m.add_argument("--speeds", type=_grid, required=True, metavar="A:B:N",
                   help="N speeds from A to B [m/s]")
    m.add_argument("--out", default="map.png",
                   help="output figure (default map.png); the extension picks the format "
                        "(png, pdf, svg, jpg, … whatever matplotlib can write); checked "
                        "before computing")
    m.add_argument("--csv", metavar="FILE", default=None,
                   help="also write the grid in long form (one row per speed × width × "
                        "contact [× mode]) to a CSV file")
    m.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes for the whole-event quantities (default: this process)")
    m.add_argument("--no-total", action="store_true",
                   help="skip the summed-force peak (the slow, numerical part)")
    m.add_argument("--quantity", default="harmonics", choices=QUANTITIES,
                   help="what to map (default harmonics: amplitude and peak per mode)")
    m.set_defaults(func=_map)

    v = subparsers.add_parser(
        "verify", help="analytic forces vs direct time integration for one case",
        description="Integrates Eq. (1) with scipy (dafgen.simulate) and compares the force "
                    "history over the whole event (from the first entry, through every passage "
                    "and after T_p) with the analytic one, and the event peak with the "
                    "simulation's largest sample. Exit 1 if the disagreement, relative to "
                    "max|F|, exceeds the tolerance.")
    _common(v)
    v.add_argument("--t-after", type=_positive, default=None, metavar="S",
                   help="seconds simulated after T_p (default: until the slowest mode has "
                        "decayed by e^-4, at most 30 s)")
    v.add_argument("--tolerance", type=_positive, default=VERIFY_TOLERANCE,
                   help=f"largest accepted relative disagreement (default {VERIFY_TOLERANCE:g})")
    v.set_defaults(func=_verify)


# ---------------------------------------------------------------------- shared set-up
class _BadInput(Exception):
    pass


def _setup(args):
    """(vehicle, vehicle label, shape module); _BadInput with a clear message otherwise."""
    from dafgen.library import daf
    from dafgen.vehicle.files import load_vehicle

    try:
        vehicle, label = load_vehicle(args.vehicle)
    except ValueError as exc:
        raise _BadInput(str(exc)) from None
    package = "generated"
    if args.package is not None:
        package = _import_package(args.package)
    try:
        shape = daf(args.shape, package)
    except ValueError as exc:
        raise _BadInput(f"--shape: {exc}{_local_hint(args)}") from None
    return vehicle, label, shape


def _local_hint(args):
    """A hint when an unknown shape exists in ./generated or ./*/ (made by dafgen generate)."""
    from pathlib import Path

    if args.package is not None:
        return ""
    found = [p.parent for p in Path.cwd().glob(f"*/{args.shape}.py")
             if (p.parent / "__init__.py").is_file()]
    if found:
        return (f"; the package {found[0].name}/ in this folder has it: pass --package "
                f"{found[0].name}")
    return ("; for a shape made by `dafgen generate --out DIR`, pass --package DIR (without "
            "--package only the installed library is searched)")


def _import_package(folder):
    """Make the generated package ``folder`` importable; return its package name."""
    import importlib
    from pathlib import Path

    path = Path(folder).resolve()
    if not (path / "__init__.py").is_file():
        raise _BadInput(f"--package {folder}: not a generated package (no __init__.py); make "
                        "it with `dafgen generate --shapes DIR --out DIR`")
    if str(path.parent) not in sys.path:
        sys.path.insert(0, str(path.parent))
    importlib.invalidate_caches()
    return path.name


def _run(body, args):
    """Set up and run one subcommand; bad input → message on stderr and exit status 2."""
    try:
        return body(args, *_setup(args))
    except (_BadInput, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


# ---------------------------------------------------------------------- forces
def _forces(args):
    if args.history is not None:
        import os

        folder = os.path.dirname(os.path.abspath(args.history))
        if not os.path.isdir(folder):  # checked before computing anything
            print(f"error: --history {args.history}: the folder {folder} does not exist",
                  file=sys.stderr)
            return 2
    if args.profile is not None or args.road is not None:
        try:
            return _forces_road(args)
        except (_BadInput, ValueError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    if args.units is not None:
        print("error: --units applies only with --profile or --road", file=sys.stderr)
        return 2
    if args.depth is None or args.width is None:
        print("error: a library pothole needs --depth and --width (or give --profile FILE "
              "or --road FILE.toml)", file=sys.stderr)
        return 2
    if args.footprint is not None:  # the one-feature road of that pothole, averaged
        try:
            return _forces_road(args)
        except (_BadInput, ValueError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    return _run(_forces_body, args)


def _forces_road(args):
    """``forces --profile FILE`` / ``--road FILE.toml``: the traverse of a real road."""
    from dafgen.road.profile import Profile
    from dafgen.road.road import Road
    from dafgen.vehicle.files import load_vehicle

    vehicle, label = load_vehicle(args.vehicle)
    if args.profile is None and args.road is None:  # a library pothole with --footprint
        from dafgen.library import daf

        shape = args.shape if args.package is None else daf(args.shape, args.package)
        road = Road([(0.0, shape, args.depth, args.width)])
        source = {"kind": "road", "file": None,
                  "description": f"{args.shape} pothole, depth {args.depth:g} m, width "
                                 f"{args.width:g} m, footprint {args.footprint:g} m"}
        return _road_output(args, vehicle, label, road, source)
    for opt in ("depth", "width"):
        if getattr(args, opt) is not None:
            raise _BadInput(f"--{opt} describes a library pothole; it does not apply with "
                            "--profile or --road (the file gives the road)")
    if args.shape != "cosine" or args.package is not None:
        raise _BadInput("--shape/--package do not apply with --profile or --road (a road "
                        "file names its shapes in its [[feature]] tables)")
    if args.units is not None and args.road is not None:
        raise _BadInput("--units applies to --profile only (a road file gives units per "
                        "feature: units = \"mm\")")
    if args.profile is not None:
        road = Profile.read(args.profile, units=args.units)
        source = {"kind": "profile", "file": str(args.profile),
                  "description": f"profile {args.profile} ({road.x.size} samples, "
                                 f"{road.width:g} m)"}
    else:
        road = Road.read(args.road)
        source = {"kind": "road", "file": str(args.road),
                  "description": f"road {args.road}: {len(road.features)} feature(s), "
                                 f"{road.length:g} m"}
    if args.footprint is not None:
        source["description"] += f", footprint {args.footprint:g} m"
    return _road_output(args, vehicle, label, road, source)


def _road_output(args, vehicle, label, road, source):
    """Whole-event table / JSON / history of the traverse of ``road``."""
    res = vehicle.traverse(road, args.speed, footprint=args.footprint)
    data = _forces_data(args, vehicle, label, res, source=source)
    _write_history(args, vehicle, res, source)
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        print(_forces_table(data))
    _lift_warning(data)
    return 0


def _lift_warning(data):
    lifted = [c["contact"] for c in data["contacts"] if c["lift_off"]]
    if lifted:
        print(f"warning: lift-off at contact(s) {', '.join(map(str, lifted))}: the min wheel "
              "load is < 0, outside the linear point-contact model", file=sys.stderr)


def _history_times(vehicle, res, n):
    if n < 2:
        raise _BadInput(f"--history-points must be an integer ≥ 2; got {n}")
    slowest = float(np.min(-vehicle.eigenvalues.real))
    if not slowest > 0:
        raise _BadInput("--history: the vehicle has an undamped mode, so the force never "
                        "decays; no end time for the history")
    T = float(np.asarray(res.passage_time).reshape(-1)[0])
    return np.linspace(0.0, T + min(30.0, 4.0 / slowest), n)


def _write_history(args, vehicle, res, source):
    """``--history FILE.csv``: F(t) (and loads) over the whole event, written whole."""
    if args.history is None:
        return
    import os

    from dafgen.outputs import atomic_write_text

    folder = os.path.dirname(os.path.abspath(args.history))
    if not os.path.isdir(folder):
        raise _BadInput(f"--history {args.history}: the folder {folder} does not exist")
    t = _history_times(vehicle, res, args.history_points)
    F = np.asarray(res.force(t)).reshape(t.size, -1)  # (n, m)
    m = F.shape[1]
    static = vehicle.static_load
    origin = ("t = 0 when the first contact is at road position 0"
              + (" (with the footprint: the front edge of its contact patch)"
                 if getattr(args, "footprint", None) else "")
              if source is not None else "t = 0 when the first contact enters the pothole")
    head = [f"# dafgen forces --history: {source['description'] if source else 'pothole'}, "
            f"speed {args.speed:g} m/s, vehicle {args.vehicle}",
            f"# time origin: {origin}; T_p = {float(np.ravel(res.passage_time)[0]):.9g} s "
            "(last contact leaves the last feature)",
            "# F = Eq. (2) dynamic contact force [N], positive when the tire UNLOADS; "
            "load = static_load - F [N], positive pressing on the road",
            "# SI units: t [s], forces [N]"]
    cols = ["t_s"] + [f"F{i + 1}_N" for i in range(m)]
    if static is not None:
        cols += [f"load{i + 1}_N" for i in range(m)]
    rows = [",".join(cols)]
    for k in range(t.size):
        vals = [f"{t[k]:.17g}"] + [f"{F[k, i]:.17g}" for i in range(m)]
        if static is not None:
            vals += [f"{static[i] - F[k, i]:.17g}" for i in range(m)]
        rows.append(",".join(vals))
    atomic_write_text(args.history, "\n".join(head + rows) + "\n")
    print(f"wrote {args.history}: {t.size} samples × {m} contact(s), t = 0 … {t[-1]:.6g} s",
          file=sys.stderr)


def _forces_body(args, vehicle, label, shape):
    res = vehicle.pothole(shape, args.depth, args.width, args.speed)
    data = _forces_data(args, vehicle, label, res)
    if args.history is not None:
        if data["event_error"] is not None:
            raise _BadInput(f"--history needs the whole event: {data['event_error']}")
        _write_history(args, vehicle, res, None)
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        print(_forces_table(data))
    lifted = [c["contact"] for c in data["contacts"] if c["lift_off"]]
    if lifted:
        print(f"warning: lift-off at contact(s) {', '.join(map(str, lifted))}: the min wheel "
              "load is < 0, outside the linear point-contact model", file=sys.stderr)
    return 0


def _event_error(shape):
    """None if the shape module supports whole-event forces, else the reason (one line)."""
    from dafgen.vehicle.event import check_event_shape

    try:
        check_event_shape(shape)
    except ValueError as exc:
        return str(exc)
    return None


def _time(x):
    """A time [s] for the JSON/table: None when it is inf (an undamped sum's bound, approached
    as t → ∞, never attained)."""
    x = float(x)
    return x if math.isfinite(x) else None


def _ts(x, what="t = "):
    return "as t → ∞ (sum bound of undamped harmonics)" if x is None else f"{what}{x:.4f} s"


def _forces_data(args, vehicle, label, res, source=None):
    event_error = None if source is not None else _event_error(res.shape)
    lam = vehicle.eigenvalues
    modes = [{"mode": j + 1, "frequency_hz": float(vehicle.frequency_hz[j]),
              "damping_ratio": float(vehicle.damping_ratio[j]),
              "eigenvalue_rad_s": [float(lam[j].real), float(lam[j].imag)],
              "multiplicity": int(vehicle.multiplicity[j])} for j in range(vehicle.n_modes)]
    contacts = []
    for i in range(vehicle.n_contacts):
        harmonics = [{"mode": j + 1, "frequency_hz": modes[j]["frequency_hz"],
                      "damping_ratio": modes[j]["damping_ratio"],
                      "amplitude_n": float(res.amplitude[i, j]),
                      "phase_rad": float(res.phase[i, j]),
                      "peak_n": float(res.peak[i, j]),
                      "peak_time_s": float(res.peak_time[i, j])}
                     for j in range(vehicle.n_modes)]
        static = res.static_load
        if event_error is not None:
            contacts.append({"contact": i + 1,
                             "axle_position_m": float(vehicle.axle_positions[i]),
                             "total_peak_n": float(res.total_peak[i]),
                             "total_peak_time_s": _time(res.total_peak_time[i]),
                             "lift_off": None, "harmonics": harmonics})
            continue
        entry = {"contact": i + 1, "axle_position_m": float(vehicle.axle_positions[i]),
                 "event_peak_n": float(res.event_peak[i]),
                 "event_peak_time_s": _time(res.event_peak_time[i]),
                 "event_peak_where": str(res.event_peak_where[i]),
                 "passage_peak_n": float(res.passage_peak[i]),
                 "passage_peak_time_s": _time(res.passage_peak_time[i]),
                 "after_peak_n": float(res.total_peak[i]),
                 "after_peak_time_after_t_p_s": _time(res.total_peak_time[i]),
                 "max_force_n": float(res.max_force[i]),
                 "min_force_n": float(res.min_force[i]),
                 "static_load_n": None, "max_load_n": None, "min_load_n": None,
                 "load_ratio": None, "lift_off": None,
                 "total_peak_n": float(res.total_peak[i]),
                 "total_peak_time_s": _time(res.total_peak_time[i]),
                 "harmonics": harmonics}
        if static is not None:
            entry.update(static_load_n=float(static[i]), max_load_n=float(res.max_load[i]),
                         max_load_time_s=_time(res.max_load_time[i]),
                         min_load_n=float(res.min_load[i]),
                         min_load_time_s=_time(res.min_load_time[i]),
                         load_ratio=float(res.load_ratio[i]), lift_off=bool(res.lift_off[i]))
        contacts.append(entry)
    where = ({"shape": args.shape, "depth_m": args.depth, "width_m": args.width}
             if source is None else {"road": source, "footprint_m": args.footprint})
    if source is None:   # road height after the feature minus before it [m], up positive
        end_level = -float(args.depth) * float(getattr(res.shape, "END_LEVEL", 0.0))
    else:
        end_level = float(getattr(getattr(res, "road", None), "end_level", 0.0))
    return {"vehicle": label, **where, "speed_m_s": args.speed,
            "end_level_m": end_level,
            "passage_time_s": float(np.ravel(res.passage_time)[0]),
            "event_error": event_error,
            "conventions": {"force": "F = Eq. (2) dynamic contact force, positive when the "
                                     "tire unloads",
                            "end_level": "end_level_m = road height after the last feature "
                                         "minus before the first [m], up positive",
                            "load": "wheel load = static_load - F, positive pressing on the "
                                    "road",
                            "time": ("*_time_s from the first contact's entry (t = 0); "
                                     if source is None else
                                     "*_time_s from t = 0 when the first contact (with a "
                                     "footprint: the front edge of its patch) is at road "
                                     "position 0; ") +
                                    "after_peak_time_after_t_p_s, total_peak_time_s and "
                                    "harmonic peak_time_s from T_p"},
            "modes": modes, "contacts": contacts}


def _forces_table(d):
    lines = [f"vehicle  {d['vehicle']}: {len(d['contacts'])} contact point(s), "
             f"{len(d['modes'])} mode(s)"]
    if "road" in d:
        lines += [f"road     {d['road']['description']}, speed {d['speed_m_s']:g} m/s",
                  f"T_p      {d['passage_time_s']:.6g} s (last contact leaves the last "
                  "feature)"]
        origin = ("time     t = 0 when the first contact is at road position 0"
                  + (" (front edge of its patch)" if d.get("footprint_m") else "")
                  + "; harmonic times after T_p")
    else:
        kind = "depression" if d["depth_m"] > 0 else "bump"
        lines += [f"pothole  {d['shape']}, depth {d['depth_m']:g} m ({kind}), width "
                  f"{d['width_m']:g} m, speed {d['speed_m_s']:g} m/s",
                  f"T_p      {d['passage_time_s']:.6g} s (last contact leaves the pothole)"]
        origin = "time     t from the first contact's entry (t = 0); harmonic times after T_p"
    if d.get("end_level_m"):
        e = d["end_level_m"]
        lines.append(f"level    the road ends {abs(e):g} m {'higher' if e > 0 else 'lower'} than "
                     "it starts; F decays to 0 (the static load) at the new level")
    lines += ["sign     F = Eq. (2) dynamic contact force, positive when the tire UNLOADS; "
              "wheel load = static load - F (positive pressing on the road)", origin,
              "peaks    exact suprema of |F| (analytic, not sampled: `dafgen verify` compares "
              "them with time integration)"]
    head = (f"{'mode':>4}  {'freq [Hz]':>9}  {'damping':>7}  {'amplitude [N]':>13}  "
            f"{'phase [rad]':>11}  {'peak [N]':>11}  {'at [s]':>7}")
    if d["event_error"] is not None:
        lines.append(f"event    not available: {d['event_error']}")
    for c in d["contacts"]:
        if d["event_error"] is not None:
            lines += ["", f"contact {c['contact']} (l = {c['axle_position_m']:g} m)", head]
            for h in c["harmonics"]:
                lines.append(f"{h['mode']:>4}  {h['frequency_hz']:>9.4f}  "
                             f"{h['damping_ratio']:>7.4f}  {h['amplitude_n']:>13.6g}  "
                             f"{h['phase_rad']:>11.4f}  {h['peak_n']:>11.6g}  "
                             f"{h['peak_time_s']:>7.4f}")
            lines.append(f"total peak after T_p: {c['total_peak_n']:.6g} N "
                         f"{_ts(c['total_peak_time_s'], 'at ')}")
            continue
        lines += ["", f"contact {c['contact']} (l = {c['axle_position_m']:g} m)",
                  f"  event peak |F|   {c['event_peak_n']:12.6g} N "
                  f"{_ts(c['event_peak_time_s'], 'at t = ')}, {c['event_peak_where']}",
                  f"  passage peak |F| {c['passage_peak_n']:12.6g} N at t = "
                  f"{c['passage_peak_time_s']:.4f} s (some contact on "
                  f"{'a feature' if 'road' in d else 'the pothole'})",
                  f"  after peak |F|   {c['after_peak_n']:12.6g} N "
                  + ("as t → ∞ (sum bound of undamped harmonics)"
                     if c['after_peak_time_after_t_p_s'] is None else
                     f"at {c['after_peak_time_after_t_p_s']:.4f} s after T_p")]
        if c["static_load_n"] is None:
            lines.append("  loads            not available: the vehicle has no static load "
                         "(add static_load = [N per contact] to the vehicle file)")
        else:
            lines += [f"  static load      {c['static_load_n']:12.6g} N",
                      f"  max load         {c['max_load_n']:12.6g} N "
                      f"{_ts(c['max_load_time_s'], 'at t = ')} (load ratio "
                      f"{c['load_ratio']:.4f})",
                      f"  min load         {c['min_load_n']:12.6g} N "
                      f"{_ts(c['min_load_time_s'], 'at t = ')}"]
            if c["lift_off"]:
                lines.append("  WARNING: lift-off: the min load is < 0, the tire leaves the "
                             "road; the linear point-contact model is not valid from there on")
        lines += ["  harmonics after T_p:", head]
        for h in c["harmonics"]:
            lines.append(f"{h['mode']:>4}  {h['frequency_hz']:>9.4f}  {h['damping_ratio']:>7.4f}  "
                         f"{h['amplitude_n']:>13.6g}  {h['phase_rad']:>11.4f}  "
                         f"{h['peak_n']:>11.6g}  {h['peak_time_s']:>7.4f}")
        lines.append(f"total peak after T_p: {c['total_peak_n']:.6g} N "
                     f"{_ts(c['total_peak_time_s'], 'at ')}")
    lines.append("")
    lines.append("freq: damped frequency ω/2π; damping: modal ratio −Re λ/|λ|; "
                 "F = amplitude·e^(αt)·cos(ωt + phase)")
    return "\n".join(lines)


# ---------------------------------------------------------------------- map
_CHUNK_POINTS = 20000  # grid points per chunk (the summed-force peak is ~25 µs per point)


class _Progress:
    """A one-line text progress bar on stderr, shown only when there is more than one chunk."""

    WARN_SECONDS = 30.0
    """After the first chunk, a run estimated longer than this gets a one-line note."""

    def __init__(self, total, label, stream=None):
        import time

        self.total, self.label = total, label
        self.stream = sys.stderr if stream is None else stream
        self.enabled = total > 1
        self.done = 0
        self._clock = time.perf_counter
        self._t0 = self._clock()

    def step(self):
        self.done += 1
        if self.done == 1 and self.total > 1:
            est = (self._clock() - self._t0) * self.total
            if est > self.WARN_SECONDS:
                self.stream.write(f"note: {self.label} will take about {est:.0f} s "
                                  f"(measured on the first of {self.total} chunks)\n")
        if self.enabled:
            n = 30 * self.done // self.total
            self.stream.write(f"\r{self.label} [{'#' * n}{'.' * (30 - n)}] "
                              f"{self.done}/{self.total} chunks")
            if self.done == self.total:
                self.stream.write("\n")
            self.stream.flush()


def map_forces(vehicle, shape, depth, widths, speeds, total=True, progress=None):
    """Amplitude, peak (per harmonic) and summed-force peak over widths × speeds.

    Returns (amplitude, peak, total_peak) with shapes (S, W, m, p), (S, W, m, p), (S, W, m)
    [N] (or None for total_peak if ``total`` is False); S = len(speeds) [m/s],
    W = len(widths) [m]. The grid is processed in chunks of speed rows; ``progress`` (a
    callable with no argument) is called after each chunk.
    """
    W, S = len(widths), len(speeds)
    m, p = vehicle.n_contacts, vehicle.n_modes
    amp = np.empty((S, W, m, p))
    peak = np.empty((S, W, m, p))
    tot = np.empty((S, W, m)) if total else None
    rows = max(1, _CHUNK_POINTS // W)
    for s0 in range(0, S, rows):
        sl = slice(s0, min(S, s0 + rows))
        res = vehicle.pothole(shape, depth, widths[None, :], speeds[sl, None])
        amp[sl] = res.amplitude
        peak[sl] = res.peak
        if total:
            tot[sl] = res.total_peak
        if progress is not None:
            progress()
    return amp, peak, tot


def _map(args):
    try:
        _check_map_outputs(args)
        _check_map_memory(args)
    except _BadInput as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return _run(_map_body, args)


def _check_map_outputs(args):
    """--out/--csv: existing folder, a format matplotlib writes; before any computing."""
    import os

    from matplotlib.figure import Figure

    folder = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(folder):
        raise _BadInput(f"--out {args.out}: the folder {folder} does not exist")
    ext = os.path.splitext(args.out)[1].lower().lstrip(".")
    formats = Figure().canvas.get_supported_filetypes()
    if ext not in formats:
        raise _BadInput(f"--out {args.out}: "
                        + (f"unknown figure format {ext!r}" if ext else "no file extension")
                        + f"; use one of {', '.join('.' + f for f in sorted(formats))}")
    args.out_format = ext
    if args.csv is not None:
        folder = os.path.dirname(os.path.abspath(args.csv))
        if not os.path.isdir(folder):
            raise _BadInput(f"--csv {args.csv}: the folder {folder} does not exist")


MAP_MEMORY_FRACTION = 0.5
"""A map may use at most this fraction of the memory available when it starts."""


def _available_memory():
    """Bytes of memory available now (Linux: MemAvailable), else 4 GiB."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 4 * 2**30


def map_bytes(n_points, m, p, quantity, csv=False):
    """Estimated peak memory [bytes] of a map of ``n_points`` grid points: the result arrays
    (float64), the figure's meshes (about 3 copies per panel) and, with --csv, the text."""
    per = (2 * m * p + m) if quantity == "harmonics" else 2 * m
    panels = (2 * p + 1) * m if quantity == "harmonics" else m
    b = n_points * 8 * (per + 3 * panels)
    if csv:
        b += n_points * m * (p + 1 if quantity == "harmonics" else 1) * 80
    return b


def _check_map_memory(args):
    from dafgen.vehicle.files import load_vehicle

    try:
        vehicle, _ = load_vehicle(args.vehicle)
    except ValueError:
        return  # reported by _setup
    W, S = len(args.widths), len(args.speeds)
    m, p = vehicle.n_contacts, vehicle.n_modes
    need = map_bytes(W * S, m, p, args.quantity, args.csv is not None)
    have = MAP_MEMORY_FRACTION * _available_memory()
    if need > have:
        per_point = need / (W * S)
        side = int(math.sqrt(have / per_point))
        raise _BadInput(
            f"a {W} × {S} map needs about {need / 2**30:.3g} GiB, more than "
            f"{MAP_MEMORY_FRACTION:g} of the {have / MAP_MEMORY_FRACTION / 2**30:.3g} GiB "
            f"available; the largest grid that fits is about {side} × {side} "
            f"({side * side} points)")


_EVENT_CHUNK_POINTS = 2000  # grid points per chunk for the whole-event quantities


def _event_rows(W, workers):
    """Speed rows per chunk of a W-wide whole-event map: _EVENT_CHUNK_POINTS points in one
    process, workers × dafgen.vehicle.response.TASK_CASES with several (one task per process)."""
    chunk = _EVENT_CHUNK_POINTS
    if workers is not None and workers > 1:
        from dafgen.vehicle.response import TASK_CASES

        chunk = workers * TASK_CASES
    return max(1, chunk // W)


def map_event(vehicle, shape, depth, widths, speeds, quantity, progress=None, workers=None):
    """One whole-event quantity over widths × speeds (``workers``: processes for the
    search, in chunks of workers × dafgen.vehicle.response.TASK_CASES points).

    ``quantity``: "event-peak", "passage-peak", "after-peak" (|F| peaks [N]) or
    "load-ratio" (max_load / static_load). Returns (values (S, W, m), lift_off (S, W, m)
    bool, or None without a static load); S = len(speeds) [m/s], W = len(widths) [m].
    """
    if quantity not in QUANTITIES[1:]:
        raise ValueError(f"quantity must be one of {', '.join(QUANTITIES[1:])}; got "
                         f"{quantity!r}")
    if quantity == "load-ratio" and vehicle.static_load is None:
        raise ValueError("--quantity load-ratio needs the vehicle's static load: add "
                         "static_load = [N per contact] to the vehicle file")
    W, S = len(widths), len(speeds)
    m = vehicle.n_contacts
    vals = np.empty((S, W, m))
    lift = np.empty((S, W, m), dtype=bool) if vehicle.static_load is not None else None
    rows = _event_rows(W, workers)
    attr = {"event-peak": "event_peak", "passage-peak": "passage_peak",
            "after-peak": "total_peak", "load-ratio": "load_ratio"}[quantity]
    for s0 in range(0, S, rows):
        sl = slice(s0, min(S, s0 + rows))
        res = vehicle.pothole(shape, depth, widths[None, :], speeds[sl, None],
                              workers=workers)
        vals[sl] = getattr(res, attr)
        if lift is not None:
            lift[sl] = res.lift_off
        if progress is not None:
            progress()
    return vals, lift


def _map_body(args, vehicle, label, shape):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if args.quantity != "harmonics":
        return _map_event_body(args, vehicle, label, shape, plt)
    W, S = len(args.widths), len(args.speeds)
    total = not args.no_total
    chunks = math.ceil(S / max(1, _CHUNK_POINTS // W))
    bar = _Progress(chunks, f"map {W}×{S}")
    amp, peak, tot = map_forces(vehicle, shape, args.depth, args.widths, args.speeds,
                                total=total, progress=bar.step)
    m, p = vehicle.n_contacts, vehicle.n_modes
    cols = p + (1 if total else 0)
    fig, axes = plt.subplots(2 * m, cols, figsize=(3.6 * cols, 2.9 * 2 * m), squeeze=False,
                             sharex=True, sharey=True)
    freq = vehicle.frequency_hz
    for i in range(m):
        for j in range(p):
            for r, (data, what) in enumerate(((amp, "amplitude"), (peak, "peak after T_p"))):
                ax = axes[2 * i + r, j]
                _panel(fig, ax, args, data[:, :, i, j] / 1e3,
                       f"contact {i + 1}, mode {j + 1} ({freq[j]:.3g} Hz)\n{what} [kN]")
        if total:
            _panel(fig, axes[2 * i, p], args, tot[:, :, i] / 1e3,
                   f"contact {i + 1}, summed force\npeak after T_p [kN]")
            axes[2 * i + 1, p].axis("off")
            axes[2 * i, p].tick_params(labelbottom=True)
            axes[2 * i, p].set_xlabel("width b [m]")
    for ax in axes[-1]:
        ax.set_xlabel("width b [m]")
    for ax in axes[:, 0]:
        ax.set_ylabel("speed v [m/s]")
    fig.suptitle(f"{label}, {args.shape} pothole, depth {args.depth:g} m")
    fig.tight_layout()
    _save_figure(fig, args)
    plt.close(fig)
    if args.csv is not None:
        _map_csv_harmonics(args, amp, peak, tot)
    print(f"wrote {args.out}{_csv_note(args)}: {W} widths × {S} speeds, {m} contact(s) × "
          f"{p} mode(s); "
          f"largest amplitude {amp.max():.6g} N, largest peak {peak.max():.6g} N"
          + (f", largest summed peak {tot.max():.6g} N" if total else ""))
    return 0


def _map_event_body(args, vehicle, label, shape, plt):
    W, S = len(args.widths), len(args.speeds)
    workers = args.workers
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise _BadInput(f"--workers must be an integer ≥ 1; got {workers}")
    chunks = math.ceil(S / _event_rows(W, workers))
    bar = _Progress(chunks, f"map {W}×{S}")
    vals, lift = map_event(vehicle, shape, args.depth, args.widths, args.speeds,
                           args.quantity, progress=bar.step, workers=workers)
    m = vehicle.n_contacts
    ratio = args.quantity == "load-ratio"
    fig, axes = plt.subplots(1, m, figsize=(4.6 * m, 3.8), squeeze=False)
    what = {"event-peak": "event peak |F| [kN]", "passage-peak": "passage peak |F| [kN]",
            "after-peak": "peak |F| after T_p [kN]",
            "load-ratio": "max load / static load"}[args.quantity]
    for i in range(m):
        ax = axes[0, i]
        _panel(fig, ax, args, vals[:, :, i] if ratio else vals[:, :, i] / 1e3,
               f"contact {i + 1}: {what}")
        if lift is not None and np.any(lift[:, :, i]):
            ax.contourf(args.widths, args.speeds, lift[:, :, i].astype(float),
                        levels=[0.5, 1.5], colors="none", hatches=["////"])
            ax.contour(args.widths, args.speeds, lift[:, :, i].astype(float), levels=[0.5],
                       colors="white", linewidths=0.8)
        ax.set_xlabel("width b [m]")
    axes[0, 0].set_ylabel("speed v [m/s]")
    note = "; hatched: lift-off (min load < 0)" if lift is not None and lift.any() else ""
    fig.suptitle(f"{label}, {args.shape} pothole, depth {args.depth:g} m{note}", fontsize=10)
    fig.tight_layout()
    _save_figure(fig, args)
    plt.close(fig)
    if args.csv is not None:
        _map_csv_event(args, vals, lift)
    n_lift = int(lift.any(axis=2).sum()) if lift is not None else 0
    unit = "" if ratio else " N"
    print(f"wrote {args.out}{_csv_note(args)}: {args.quantity}, {W} widths × {S} speeds, "
          f"{m} contact(s); "
          f"largest {vals.max():.6g}{unit}; lift-off in {n_lift} of {W * S} cells")
    return 0


def _save_figure(fig, args):
    """Write the figure whole (temp file in the same folder, then os.replace)."""
    import os
    import tempfile

    folder = os.path.dirname(os.path.abspath(args.out))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".map.", suffix=".tmp")
    os.close(fd)
    try:
        meta = {"Software": None} if args.out_format == "png" else None
        fig.savefig(tmp, dpi=100, format=args.out_format, metadata=meta)
        os.chmod(tmp, 0o644)
        os.replace(tmp, args.out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _csv_note(args):
    return "" if args.csv is None else f" and {args.csv}"


def _csv_header(args, what):
    return [f"# dafgen map --csv: vehicle {args.vehicle}, shape {args.shape}, depth "
            f"{args.depth:g} m (> 0 a depression); {what}",
            "# F = Eq. (2) dynamic contact force [N], positive when the tire unloads; peaks "
            "are of |F|; SI units (speed m/s, width m, forces N)"]


def _map_csv_harmonics(args, amp, peak, tot):
    from dafgen.outputs import atomic_write_text

    S, W, m, p = amp.shape
    rows = _csv_header(args, "per harmonic: amplitude and peak of |F| after T_p; mode "
                             "'sum': peak of the summed force after T_p")
    rows.append("speed_m_s,width_m,contact,mode,amplitude_n,peak_after_t_p_n")
    for a in range(S):
        for b in range(W):
            pre = f"{float(args.speeds[a])!r},{float(args.widths[b])!r}"
            for i in range(m):
                for j in range(p):
                    rows.append(f"{pre},{i + 1},{j + 1},{float(amp[a, b, i, j])!r},"
                                f"{float(peak[a, b, i, j])!r}")
                if tot is not None:
                    rows.append(f"{pre},{i + 1},sum,,{float(tot[a, b, i])!r}")
    atomic_write_text(args.csv, "\n".join(rows) + "\n")


def _map_csv_event(args, vals, lift):
    from dafgen.outputs import atomic_write_text

    S, W, m = vals.shape
    col = args.quantity.replace("-", "_") + ("" if args.quantity == "load-ratio" else "_n")
    rows = _csv_header(args, f"{args.quantity} over the whole event (t = 0 at the first "
                             "contact's entry); lift_off: min wheel load < 0 (empty without "
                             "a static load)")
    rows.append(f"speed_m_s,width_m,contact,{col},lift_off")
    for a in range(S):
        for b in range(W):
            for i in range(m):
                lo = "" if lift is None else str(bool(lift[a, b, i])).lower()
                rows.append(f"{float(args.speeds[a])!r},{float(args.widths[b])!r},{i + 1},"
                            f"{float(vals[a, b, i])!r},{lo}")
    atomic_write_text(args.csv, "\n".join(rows) + "\n")


def _panel(fig, ax, args, data, title):
    mesh = ax.pcolormesh(args.widths, args.speeds, data, shading="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax)
    ax.set_title(title, fontsize=9)


# ---------------------------------------------------------------------- verify
def _verify(args):
    return _run(_verify_body, args)


def _verify_body(args, vehicle, label, shape):
    from dafgen.vehicle.simulation import simulate

    if vehicle.matrices is None:
        print("error: --vehicle: verify needs a vehicle with matrices", file=sys.stderr)
        return 2
    slowest = float(np.min(-vehicle.eigenvalues.real))  # decay rate [1/s]; 0 if undamped
    t_after = args.t_after if args.t_after is not None else (
        min(30.0, 4.0 / slowest) if slowest > 0 else 30.0)
    res = vehicle.pothole(shape, args.depth, args.width, args.speed)
    T_p = float(res.passage_time)
    reason = _event_error(shape)
    if reason is not None:
        return _verify_after_only(args, vehicle, label, shape, res, t_after, reason)
    sim = simulate(vehicle, shape, args.depth, args.width, args.speed, t_after=t_after,
                   n_points=4001, t_event=np.linspace(0.0, T_p + t_after, 8001))
    analytic = res.force(sim.event_t)
    scale = float(np.max(np.abs(sim.event_force)))
    err = float(np.max(np.abs(analytic - sim.event_force)))
    rel = err / scale if scale > 0 else 0.0
    sampled = np.max(np.abs(sim.event_force), axis=0)
    # the analytic supremum can never be below a simulated sample (beyond the tolerance)
    peak_ok = bool(np.all(res.event_peak >= sampled - args.tolerance * scale))
    ok = rel <= args.tolerance and peak_ok
    print(f"vehicle  {label}; pothole {args.shape}, depth {args.depth:g} m, width "
          f"{args.width:g} m, speed {args.speed:g} m/s")
    print(f"time integration: solve_ivp DOP853, rtol 1e-12, {sim.event_t.size} samples over "
          f"the whole event, t = 0 (first entry) to T_p + {t_after:.4g} s (T_p = {T_p:.6g} s)")
    print("F = Eq. (2), positive when the tire unloads")
    for i in range(vehicle.n_contacts):
        print(f"contact {i + 1}: event peak {float(res.event_peak[i]):.6g} N (analytic "
              f"supremum); largest simulated sample {float(sampled[i]):.6g} N")
    if not peak_ok:
        print("event peak below a simulated sample: FAILED")
    print(f"force scale max|F| = {scale:.6g} N (largest |F| over the {sim.event_t.size} "
          "simulated samples, all contacts; `dafgen forces` prints the exact event peak, "
          f"the analytic supremum, which can be larger); max|analytic - simulated| = "
          f"{err:.3g} N")
    print(f"relative disagreement {rel:.3g} (tolerance {args.tolerance:g}): "
          + ("OK" if ok else "FAILED"))
    return 0 if ok else 1


def _verify_after_only(args, vehicle, label, shape, res, t_after, reason):
    """The after-T_p comparison, for a shape module without whole-event support."""
    from dafgen.vehicle.simulation import simulate

    sim = simulate(vehicle, shape, args.depth, args.width, args.speed, t_after=t_after,
                   n_points=4001)
    analytic = res.contact_force(sim.t)
    scale = float(np.max(np.abs(sim.force)))
    err = float(np.max(np.abs(analytic - sim.force)))
    rel = err / scale if scale > 0 else 0.0
    ok = rel <= args.tolerance
    print(f"vehicle  {label}; pothole {args.shape}, depth {args.depth:g} m, width "
          f"{args.width:g} m, speed {args.speed:g} m/s")
    print(f"whole event not verified: {reason}")
    print(f"time integration: solve_ivp DOP853, rtol 1e-12, {sim.t.size} samples over "
          f"{t_after:.4g} s after T_p = {sim.passage_time:.6g} s")
    print(f"force scale max|F| = {scale:.6g} N; max|analytic - simulated| = {err:.3g} N")
    print(f"relative disagreement {rel:.3g} (tolerance {args.tolerance:g}): "
          + ("OK" if ok else "FAILED"))
    return 0 if ok else 1
