"""``dafgen forces``, ``dafgen map`` and ``dafgen verify``: the vehicle runtime on the command line.

One module per command, with the options they share in one place:

* :mod:`dafgen.cli.forces_command`: ``forces``, per contact the whole event (event peak and
  where it is, passage peak, after peak, max/min wheel load against the static load, a
  lift-off warning), then amplitude, phase and peak of every harmonic after the pothole;
  ``--json``; ``--history``;
* :mod:`dafgen.cli.map_command`: ``map``, maps over a grid of widths × speeds;
* :mod:`dafgen.cli.verify_command`: ``verify``, the analytic force history over the whole
  event against direct time integration for one case;
* :mod:`dafgen.cli.runtime_options`: the shared options, argument types and set-up.

This module registers the three commands and keeps the names other code imports from it
(``map_forces``, ``map_event``, ``map_bytes``, ``QUANTITIES``, ``VERIFY_TOLERANCE``, ...).

Sign convention: F is the paper's Eq. (2) dynamic contact force, positive when the tire
unloads; the wheel load is static_load − F (positive pressing on the road). Two time
origins: "t" from the first contact's entry (whole event) and "after T_p" from the last exit.

Vehicles: a built-in name or a TOML file (:mod:`dafgen.vehicle.files`). Shapes: a library name,
or a shape in a package made by ``dafgen generate --out DIR`` (``--package DIR``).
Units: SI (depth, width m; speed m/s; time s; frequency Hz; force N; phase rad).
Exit status: 0 success, 1 ``verify`` disagreement above the tolerance, 2 bad input.
"""

from __future__ import annotations

from dafgen.cli import forces_command, map_command, verify_command
from dafgen.cli.map_command import (  # noqa: F401  (kept importable from here)
    _CHUNK_POINTS,
    _EVENT_CHUNK_POINTS,
    MAP_MEMORY_FRACTION,
    QUANTITIES,
    _Progress,
    map_bytes,
    map_event,
    map_forces,
)
from dafgen.cli.runtime_options import BadInput  # noqa: F401
from dafgen.cli.runtime_options import BadInput as _BadInput  # noqa: F401
from dafgen.cli.verify_command import VERIFY_TOLERANCE  # noqa: F401

__all__ = ["register", "map_forces", "map_event", "map_bytes", "QUANTITIES",
           "VERIFY_TOLERANCE", "MAP_MEMORY_FRACTION"]


def register(subparsers):
    """Add the ``forces``, ``map`` and ``verify`` subcommands to ``dafgen``'s subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The object ``ArgumentParser.add_subparsers`` returned.
    """
    forces_command.register(subparsers)
    map_command.register(subparsers)
    verify_command.register(subparsers)
