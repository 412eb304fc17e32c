"""The ``dafgen`` command line.

* ``dafgen generate [--shapes DIR] [--out DIR] [--check] [--no-cache]``: shapes → DAF library;
* ``dafgen shapes [--out DIR]``: each shape with its formula, its Φ and its branches;
* ``dafgen new NAME "EXPR" [--description TEXT] [--shapes DIR]``: write a shape file from
  an expression string (parsed without eval, validated before anything is written);
* ``dafgen forces | map | verify``: the vehicle runtime (:mod:`dafgen.cli.vehicle_commands`).

Modules: ``main`` (the parser; a broken pipe ends quietly with status 141),
``shape_commands`` (generate, shapes, new), ``vehicle_commands`` (registers forces, map,
verify), ``forces_command``, ``map_command``, ``verify_command`` (one per command),
``runtime_options`` (their shared options and set-up), ``screen_command`` (survey
screening), ``vehicles_command`` (the built-in vehicles). TOML vehicles are read by
:mod:`dafgen.vehicle.files`.

Exit status: 0 success, 1 ``--check`` found stale files, 2 bad input.
"""

import sys

try:
    from dafgen.cli.main import main, parser
except KeyboardInterrupt:  # Ctrl-C while the command's modules load: the same one line
    sys.stderr.write("dafgen: interrupted\n")
    raise SystemExit(130) from None

__all__ = ["main", "parser"]
