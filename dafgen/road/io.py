"""Profile files: CSV and the ERD text format, read into arrays and written from arrays.

Plain functions on arrays (positions x [m], heights z [m]): :func:`read_samples` returns a
:class:`Samples` record, :func:`write_csv` and :func:`write_erd` take x and z. The profile
class (:class:`dafgen.road.piecewise.PiecewiseProfile`, :class:`dafgen.Profile`) calls them
from ``read``, ``write_csv`` and ``write_erd``; this module knows nothing of profiles.

Every error is one ValueError line naming the file and, where there is one, the line
number (``path:LINE: rule``). Files are written whole or not at all (a temporary file in
the same folder, then ``os.replace``). Units: metres unless the file or ``units=`` says
otherwise; heights up positive (a pothole is negative z).

Memory and time are bounded: a file is read in blocks of about ``BLOCK_BYTES`` (a block is
parsed by numpy's text reader; a block it cannot parse, or whose values break a rule, is
read again line by line, which gives the error naming the line). Peak memory is about the
result's arrays plus one block (measured in ``benchmarks/bench_profile_read.py``).

CSV (what is read)
------------------
* Blank lines and lines whose first non-blank character is ``#`` are skipped anywhere.
* Fields are separated by a comma, a semicolon, tabs or spaces; the decimal separator is
  the point (no decimal commas).
* The first remaining line is a header if any of its fields is not a number. It must then
  name exactly two columns, x first, z second; a column name may state its unit as a
  suffix ``_mm``, ``[mm]`` or ``(mm)`` (units: m, mm, cm, km, in, ft), e.g. ``x_m,z_mm``.
* Every other line has exactly two finite numbers: x (strictly increasing), z.
* Units: a unit in the header, else ``units=``, else metres. If both the header and
  ``units=`` state a unit and they differ, the file is refused.

ERD (the UMTRI Engineering Research Division text format; what is read)
-----------------------------------------------------------------------
::

    ERDFILEV2.00
        3,   6295,     -1,      1,      5,       0.0250,     -1,
    TITLE   LTPP SPS Section ...
    UNITSNAMmm      mm      mm
    XUNITS  m
    END
     0.12  0.08  0.10
     ...

* Line 1 starts with ``ERDFILEV2``. Data in a separate binary ``.bin`` file is not read.
* Line 2: comma-separated numbers; field 1 = number of channels (≥ 1), field 2 = number
  of samples per channel (≥ 2), field 6 = the constant sample spacing (> 0, in XUNITS).
  Fields 3–5 and 7 on are not interpreted.
* Keyword lines up to a line ``END``: ``TITLE`` (kept as the profile's name), ``UNITSNAM``
  (the units of each channel, separated by blanks), ``XUNITS`` (unit of the spacing).
  Other keywords are ignored.
* After ``END``: channels × samples numbers in scan order (one scan per line, or wrapped),
  separated by blanks or commas. Positions are x_k = k·spacing from 0 (the format stores no
  start position).
* ``channel`` (1-based, default 1) picks the profile; its unit comes from UNITSNAM, else
  ``units=``; a channel unit that is not a length (m, mm, cm, km, in, ft) is refused.
* **No UNITSNAM or no XUNITS line, and no** ``units=``: metres are assumed for what is not
  stated, with one :class:`dafgen.checks.UnitsWarning` line saying so and how to state the
  units (``units="mm"``, or the CLI's ``--units mm``). ERD files from profilers nearly
  always state their units; one that does not is read as the format's default, metres,
  rather than refused, so that old files keep working, but never silently.
"""

from __future__ import annotations

import os

import numpy as np

from dafgen.outputs import atomic_write_text
from dafgen.road.csv_profile import read_csv
from dafgen.road.erd_profile import read_erd
from dafgen.road.io_common import (
    BLOCK_BYTES,
    UNITS,
    Samples,
    _blocks,
    _lines,
    _parse_units_arg,
    _unit_factor,
)

__all__ = ["read_samples", "write_csv", "write_erd", "Samples", "UNITS", "BLOCK_BYTES"]


def read_samples(path, *, units=None, channel=None, format=None, block_bytes=None):
    """Read a CSV or ERD profile file into arrays (module docstring for the formats).

    Parameters
    ----------
    path : str or os.PathLike
        The profile file (UTF-8 text).
    units : str or (str, str), optional
        "m", "mm", "cm", "km", "in", "ft", or a pair (x units, z units); must agree with
        units the file states (else ValueError).
    channel : int, optional
        ERD channel, 1-based (default 1). Not for CSV files.
    format : {"csv", "erd"}, optional
        Default: ERD if the first non-blank line starts with ERDFILEV2, else CSV.
    block_bytes : int, optional
        Bytes parsed at once (default :data:`BLOCK_BYTES`; the tests use small blocks).

    Returns
    -------
    Samples
        x [m] (strictly increasing), z [m] (up positive), the name and the source path.

    Raises
    ------
    ValueError
        One line naming the file, the line and the rule broken.
    """
    ux, uz = _parse_units_arg(units)
    p = os.fspath(path)
    if format is None:
        format = _detect(p)
    if format == "csv":
        if channel is not None:
            raise ValueError(f"{p}: channel= applies to ERD files only (a CSV profile has "
                             "one z column)")
        return read_csv(p, ux, uz, block_bytes)
    if format == "erd":
        return read_erd(p, ux, uz, channel, block_bytes)
    raise ValueError(f"format must be 'csv', 'erd' or None (detect); got {format!r}")


def _detect(p):
    for text, _ in _blocks(p, 65536):
        first = next((ln for ln in _lines(text) if ln.strip()), None)
        if first is not None:
            return "erd" if first.lstrip().upper().startswith("ERDFILEV2") else "csv"
    return "csv"




def _check_unit(units):
    if not isinstance(units, str):
        raise ValueError(f"units must be a unit name; got {units!r}")
    return _unit_factor(units, "units")


def _fmt(digits):
    if digits is None:
        return repr
    if not isinstance(digits, int) or isinstance(digits, bool) or not 1 <= digits <= 17:
        raise ValueError(f"digits must be an integer 1…17 (significant digits) or None "
                         f"(shortest exact); got {digits!r}")
    return lambda v: f"{v:.{digits}g}"


def write_csv(path, x, z, *, header_lines=(), units="m", digits=None):
    """Write ``#`` comment lines, a header ``x_<u>,z_<u>`` and the samples (atomic).

    Parameters
    ----------
    path : str or os.PathLike
        The file to write (replaced whole, or left as it was on error).
    x, z : numpy.ndarray
        Positions and heights [m].
    header_lines : sequence of str
        Comment lines written first, each prefixed ``#`` and a space.
    units : str
        Unit of both columns in the file ("m", "mm", ...).
    digits : int, optional
        Significant digits; None writes the shortest decimal that reads back to the same
        double, so a file written in metres reads back bit for bit.
    """
    f = _check_unit(units)
    fmt = _fmt(digits)
    out = []
    for line in header_lines:
        for part in str(line).splitlines() or [""]:
            out.append(f"# {part}".rstrip())
    out.append(f"x_{units},z_{units}")
    xs = np.asarray(x, dtype=float) / f
    zs = np.asarray(z, dtype=float) / f
    out.extend(f"{fmt(a)},{fmt(b)}" for a, b in zip(xs.tolist(), zs.tolist()))
    atomic_write_text(path, "\n".join(out) + "\n")


def write_erd(path, z, spacing, *, title="", units="mm", comments=(), digits=None):
    """Write a one-channel ERD text file (spacing in m, heights in ``units``; atomic).

    The ERD format stores one sample spacing and no start position, so the file reads back
    with x from 0.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.
    z : numpy.ndarray
        Heights [m] of equally spaced samples.
    spacing : float
        The sample spacing [m].
    title : str
        The TITLE line (blank runs collapsed).
    units : str
        Unit of the heights in the file (UNITSNAM).
    comments : sequence of str
        COMMENT keyword lines of the header (ignored by readers).
    digits : int, optional
        As for :func:`write_csv`.
    """
    f = _check_unit(units)
    fmt = _fmt(digits)
    z = np.asarray(z, dtype=float)
    n = z.size
    dx = float(spacing)
    title = " ".join(str(title).split())
    lines = ["ERDFILEV2.00",
             f"{1:7d},{n:7d},{-1:7d},{1:7d},{1:7d},{dx!r:>14},{-1:7d},"]
    if title:
        lines.append(f"TITLE   {title}")
    for c in comments:
        for part in str(c).splitlines():
            lines.append(f"COMMENT {' '.join(part.split())}".rstrip())
    lines.append(f"UNITSNAM{units:<8s}")
    lines.append("XUNITS  m")
    lines.append("END")
    lines.extend(fmt(v) for v in (z / f).tolist())
    atomic_write_text(path, "\n".join(lines) + "\n")
