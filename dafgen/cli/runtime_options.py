"""Options and set-up shared by ``dafgen forces``, ``map`` and ``verify``.

* argument types: :func:`number_arg` (and ``depth_arg``, ``positive_arg``), :func:`grid_arg`;
* :func:`add_vehicle_options`: ``--vehicle``, ``--shape``, ``--package`` and the one-case
  pothole (``--depth`` [m], ``--width`` [m], ``--speed`` [m/s]);
* :func:`setup` / :func:`run_command`: the vehicle, its label and the shape module; bad
  input becomes :class:`BadInput`, printed as one ``error:`` line with exit status 2.

Units: SI (depth, width m; speed m/s).
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

__all__ = ["BadInput", "number_arg", "depth_arg", "positive_arg", "grid_arg",
           "add_vehicle_options", "setup", "run_command", "whole_event_error", "import_package",
           "local_hint"]


# ---------------------------------------------------------------------- argument types
def number_arg(rule, test):
    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not math.isfinite(value) or not test(value):
            raise argparse.ArgumentTypeError(f"must be {rule}; got {text}")
        return value

    return parse


depth_arg = number_arg("a finite depth != 0 m (> 0 a depression, < 0 a bump)", lambda x: x != 0)
positive_arg = number_arg("a finite number > 0", lambda x: x > 0)


def grid_arg(text):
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


def add_vehicle_options(p, one_case=True, pothole_required=True):
    p.add_argument("--vehicle", default="quarter-car",
                   help="built-in (quarter-car, half-car, sdof, golden-car) or a TOML vehicle "
                        "file (see examples/); default quarter-car")
    p.add_argument("--shape", default="cosine", help="library shape name (default cosine)")
    p.add_argument("--package", metavar="DIR", default=None,
                   help="take the shape from a package made by `dafgen generate --out DIR`")
    if one_case:
        extra = "" if pothole_required else " (not with --profile/--road)"
        p.add_argument("--depth", type=depth_arg, required=pothole_required,
                       help="peak-to-peak depth a [m]; > 0 a depression, < 0 a bump" + extra)
        p.add_argument("--width", type=positive_arg, required=pothole_required,
                       help="pothole width b [m]" + extra)
        p.add_argument("--speed", type=positive_arg, required=True, help="vehicle speed v [m/s]")


# ---------------------------------------------------------------------- shared set-up
class BadInput(ValueError):
    """Bad command-line input: printed as one ``error: ...`` line, exit status 2."""


def setup(args):
    """(vehicle, vehicle label, shape module); BadInput with a clear message otherwise."""
    from dafgen.library import daf
    from dafgen.vehicle.files import load_vehicle

    try:
        vehicle, label = load_vehicle(args.vehicle)
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    package = "generated"
    if args.package is not None:
        package = import_package(args.package)
    try:
        shape = daf(args.shape, package)
    except ValueError as exc:
        raise BadInput(f"--shape: {exc}{local_hint(args)}") from None
    return vehicle, label, shape


def local_hint(args):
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


def import_package(folder):
    """Make the generated package ``folder`` importable; return its package name."""
    import importlib
    from pathlib import Path

    path = Path(folder).resolve()
    if not (path / "__init__.py").is_file():
        raise BadInput(f"--package {folder}: not a generated package (no __init__.py); make "
                        "it with `dafgen generate --shapes DIR --out DIR`")
    if str(path.parent) not in sys.path:
        sys.path.insert(0, str(path.parent))
    importlib.invalidate_caches()
    return path.name


def run_command(body, args):
    """Set up and run one subcommand; bad input → message on stderr and exit status 2."""
    try:
        return body(args, *setup(args))
    except (BadInput, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2



def whole_event_error(shape):
    """None if the shape module supports whole-event forces, else the reason (one line)."""
    from dafgen.vehicle.event import check_event_shape

    try:
        check_event_shape(shape)
    except ValueError as exc:
        return str(exc)
    return None

