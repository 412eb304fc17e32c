"""Profile files: CSV and the ERD text format (read and write).

Every error is one ValueError line naming the file and, where there is one, the line
number (``path:LINE: rule``). Files are written whole or not at all (a temporary file in
the same folder, then ``os.replace``). Units: metres unless the file or ``units=`` says
otherwise; heights up positive (a pothole is negative z).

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
  (the units of each channel, separated by blanks), ``XUNITS`` (unit of the spacing;
  metres if absent). Other keywords are ignored.
* After ``END``: channels × samples numbers in scan order (one scan per line, or wrapped),
  separated by blanks or commas. Positions are x_k = k·spacing from 0 (the format stores no
  start position).
* ``channel`` (1-based, default 1) picks the profile; its unit comes from UNITSNAM, else
  ``units=``; a channel unit that is not a length (m, mm, cm, km, in, ft) is refused.
"""

from __future__ import annotations

import os
import re

import numpy as np

from dafgen.outputs import atomic_write_text
from dafgen.road.profile import Profile

__all__ = ["read_profile", "write_csv", "write_erd", "UNITS"]

UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "km": 1e3, "in": 0.0254, "ft": 0.3048}
_SPLIT = re.compile(r"[,;\s]+")
_UNIT_IN_NAME = re.compile(r"^(?P<name>.*?)\s*(?:_(?P<u1>[A-Za-z]+)|\[(?P<u2>[^\]]*)\]|"
                           r"\((?P<u3>[^)]*)\))\s*$")


def _short(text, n=60):
    text = text.strip()
    return repr(text if len(text) <= n else text[:n] + "…")


def _unit_factor(unit, where):
    key = unit.strip().lower()
    if key in ("metre", "metres", "meter", "meters"):
        key = "m"
    if key not in UNITS:
        raise ValueError(f"{where}: unknown length unit {unit!r}; known: "
                         f"{', '.join(UNITS)}")
    return UNITS[key]


def _parse_units_arg(units):
    """``units=`` as (x unit, z unit) or (None, None)."""
    if units is None:
        return None, None
    if isinstance(units, str):
        _unit_factor(units, "units")
        return units, units
    try:
        ux, uz = units
    except (TypeError, ValueError):
        raise ValueError(f"units must be a unit name or a pair (x units, z units); got "
                         f"{units!r}") from None
    for u in (ux, uz):
        if not isinstance(u, str):
            raise ValueError(f"units must be unit names (strings); got {units!r}")
        _unit_factor(u, "units")
    return ux, uz


def _resolve_unit(from_file, from_arg, where, what):
    """Factor to metres: the file's unit, else ``units=``, else metres; both must agree.

    A unit the file states but that is not a known length is refused unless ``units=``
    is given (which then decides).
    """
    if from_file is not None and from_file.strip().lower() not in UNITS and \
            from_file.strip().lower() not in ("metre", "metres", "meter", "meters"):
        if from_arg is None:
            raise ValueError(f"{where}: {what} unit {from_file!r} is not a known length unit "
                             f"({', '.join(UNITS)}); give units= to say what it is")
        return _unit_factor(from_arg, "units")
    if from_file is not None and from_arg is not None and \
            _unit_factor(from_file, where) != _unit_factor(from_arg, "units"):
        raise ValueError(f"{where}: the file states {what} in {from_file!r} but units= says "
                         f"{from_arg!r}; remove one of them")
    unit = from_file if from_file is not None else from_arg
    return _unit_factor("m" if unit is None else unit, where)


def _read_text(path):
    p = os.fspath(path)
    try:
        with open(p, "rb") as fh:
            raw = fh.read()
    except OSError as exc:
        raise ValueError(f"{p}: cannot read the profile file ({exc.strerror or exc})") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{p}: not a text file (byte {exc.start} is not UTF-8)") from None
    if "\x00" in text:
        raise ValueError(f"{p}: not a text file (contains NUL bytes)")
    return p, text.splitlines()


def _number(token, path, lineno, what):
    try:
        v = float(token)
    except ValueError:
        raise ValueError(f"{path}:{lineno}: {what} {_short(token)} is not a number") from None
    if not np.isfinite(v):
        raise ValueError(f"{path}:{lineno}: {what} is {token.strip()!r}; every value must "
                         "be a finite number")
    return v


def read_profile(path, *, units=None, channel=None, format=None):
    """Read a CSV or ERD profile file into a :class:`~dafgen.road.profile.Profile` (module doc)."""
    ux, uz = _parse_units_arg(units)
    p, lines = _read_text(path)
    if format is None:
        first = next((ln for ln in lines if ln.strip()), "")
        format = "erd" if first.lstrip().upper().startswith("ERDFILEV2") else "csv"
    if format == "csv":
        if channel is not None:
            raise ValueError(f"{p}: channel= applies to ERD files only (a CSV profile has "
                             "one z column)")
        return _read_csv(p, lines, ux, uz)
    if format == "erd":
        return _read_erd(p, lines, ux, uz, channel)
    raise ValueError(f"format must be 'csv', 'erd' or None (detect); got {format!r}")


def _header_fields(body):
    """Header names: split on commas, semicolons or tabs if any, else on blanks (a unit in
    brackets after a blank, ``x [mm]``, stays with its name)."""
    if re.search(r"[,;\t]", body):
        return [f.strip() for f in re.split(r"[,;\t]+", body) if f.strip()]
    out = []
    for tok in body.split():
        if out and tok[:1] in "[(":
            out[-1] += " " + tok
        else:
            out.append(tok)
    return out


def _header_unit(name):
    m = _UNIT_IN_NAME.match(name.strip())
    if not m:
        return name.strip(), None
    unit = m.group("u1") or m.group("u2") or m.group("u3")
    return m.group("name"), unit.strip()


def _read_csv(p, lines, ux, uz):
    xs, zs = [], []
    header = None
    header_line = None
    last_x, last_line = None, None
    for lineno, line in enumerate(lines, start=1):
        body = line.strip()
        if not body or body.startswith("#"):
            continue
        fields = [f for f in _SPLIT.split(body) if f]
        if header is None and not xs:
            try:
                [float(f) for f in fields]
            except ValueError:
                fields = _header_fields(body)
                if len(fields) != 2:
                    raise ValueError(f"{p}:{lineno}: header {_short(body)} must name exactly "
                                     f"2 columns (x, z); it has {len(fields)}") from None
                header = [_header_unit(f) for f in fields]
                header_line = lineno
                continue
        if len(fields) != 2:
            raise ValueError(f"{p}:{lineno}: expected 2 columns (x, z), found {len(fields)} "
                             f"in {_short(body)}")
        x = _number(fields[0], p, lineno, "x")
        z = _number(fields[1], p, lineno, "z")
        if last_x is not None and not x > last_x:
            what = "repeats" if x == last_x else "is smaller than"
            raise ValueError(f"{p}:{lineno}: x = {fields[0]} {what} x = {last_x!r} on line "
                             f"{last_line}; positions must be strictly increasing")
        last_x, last_line = x, lineno
        xs.append(x)
        zs.append(z)
    if len(xs) < 2:
        raise ValueError(f"{p}: a profile needs at least 2 data lines (x, z); found {len(xs)}")
    hx = header[0][1] if header else None
    hz = header[1][1] if header else None
    where = f"{p}:{header_line}" if header else p
    fx = _resolve_unit(hx, ux, where, "x")
    fz = _resolve_unit(hz, uz, where, "z")
    name = os.path.splitext(os.path.basename(p))[0]
    return _profile(p, np.array(xs) * fx, np.array(zs) * fz, name)


def _profile(p, x, z, name):
    try:
        return Profile(x, z, name=name, source=p)
    except ValueError as exc:
        raise ValueError(f"{p}: {exc}") from None


def _read_erd(p, lines, ux, uz, channel):
    if not lines or not lines[0].lstrip().upper().startswith("ERDFILEV2"):
        raise ValueError(f"{p}:1: not an ERD file (the first line must start with "
                         "ERDFILEV2.00)")
    if len(lines) < 2:
        raise ValueError(f"{p}: ERD file ends after line 1 (line 2 must give channels, "
                         "samples, …, spacing)")
    counts = [f.strip() for f in lines[1].split(",")]
    counts = [f for f in counts if f]
    if len(counts) < 6:
        raise ValueError(f"{p}:2: ERD line 2 must have at least 6 comma-separated numbers "
                         f"(channels, samples, …, spacing); got {_short(lines[1])}")
    vals = [_number(f, p, 2, f"ERD line 2 field {i + 1}") for i, f in enumerate(counts[:6])]
    nchan, nscan, dx = vals[0], vals[1], vals[5]
    if nchan != int(nchan) or nchan < 1:
        raise ValueError(f"{p}:2: number of channels (field 1) must be a positive integer; "
                         f"got {counts[0]}")
    if nscan != int(nscan) or nscan < 2:
        raise ValueError(f"{p}:2: number of samples (field 2) must be an integer ≥ 2; got "
                         f"{counts[1]}")
    if not dx > 0:
        raise ValueError(f"{p}:2: sample spacing (field 6) must be > 0; got {counts[5]}")
    nchan, nscan = int(nchan), int(nscan)
    title, chan_units, xunits = None, None, None
    end = None
    for i in range(2, len(lines)):
        line = lines[i]
        key = line[:8].strip().upper()
        if line.strip().upper() == "END":
            end = i
            break
        if key.startswith("TITLE"):
            title = line[5:].strip() or None
        elif key.startswith("UNITSNAM"):
            chan_units = line.strip()[8:].split()
        elif key.startswith("XUNITS"):
            xunits = line.strip()[6:].strip() or None
    if end is None:
        raise ValueError(f"{p}: ERD header has no END line (a binary .bin data file is not "
                         "supported; the data must follow END as text)")
    if channel is None:
        channel = 1
    if not isinstance(channel, (int, np.integer)) or isinstance(channel, bool) or \
            not 1 <= channel <= nchan:
        raise ValueError(f"{p}: channel must be an integer 1…{nchan} (the file has {nchan} "
                         f"channel(s)); got {channel!r}")
    values = []
    for i in range(end + 1, len(lines)):
        body = lines[i].strip()
        if not body:
            continue
        for tok in _SPLIT.split(body):
            if tok:
                values.append(_number(tok, p, i + 1, "value"))
        if len(values) > nchan * nscan:
            raise ValueError(f"{p}:{i + 1}: more data than the header's {nchan} channel(s) × "
                             f"{nscan} samples")
    if len(values) != nchan * nscan:
        raise ValueError(f"{p}: ERD data has {len(values)} values; the header (line 2) "
                         f"promises {nchan} channel(s) × {nscan} samples = {nchan * nscan}")
    data = np.array(values).reshape(nscan, nchan)
    zunit_file = None
    if chan_units is not None:
        if len(chan_units) < channel:
            raise ValueError(f"{p}: UNITSNAM lists {len(chan_units)} unit(s) but channel "
                             f"{channel} was asked for")
        zunit_file = chan_units[channel - 1]
    fx = _resolve_unit(xunits, ux, p, "XUNITS")
    fz = _resolve_unit(zunit_file, uz, p, f"channel {channel}")
    x = np.arange(nscan) * (dx * fx)
    name = title or os.path.splitext(os.path.basename(p))[0]
    return _profile(p, x, data[:, channel - 1] * fz, name)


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


def write_csv(path, profile, *, header_lines=(), units="m", digits=None):
    """Write ``# `` comment lines, a header ``x_<u>,z_<u>`` and the samples (atomic).

    ``digits=None`` writes the shortest decimal that reads back to the same double, so a
    file written in metres reads back bit for bit; an integer gives that many significant
    digits.
    """
    f = _check_unit(units)
    fmt = _fmt(digits)
    out = []
    for line in header_lines:
        for part in str(line).splitlines() or [""]:
            out.append(f"# {part}".rstrip())
    out.append(f"x_{units},z_{units}")
    xs = profile.x / f
    zs = profile.z / f
    out.extend(f"{fmt(x)},{fmt(z)}" for x, z in zip(xs.tolist(), zs.tolist()))
    atomic_write_text(path, "\n".join(out) + "\n")


def write_erd(path, profile, *, title="", units="mm", comments=(), digits=None):
    """Write a one-channel ERD text file (spacing in m, heights in ``units``; atomic).

    The profile must be equally spaced (ERD stores one spacing); the file stores no start
    position, so it reads back with x from 0. ``comments`` become ``COMMENT`` keyword lines
    of the header (ignored by readers); ``digits`` as for :func:`write_csv`.
    """
    f = _check_unit(units)
    fmt = _fmt(digits)
    if not profile.uniform:
        raise ValueError("write_erd: the ERD format stores one sample spacing; this profile "
                         "is not equally spaced")
    n = len(profile)
    dx = profile.width / (n - 1)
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
    lines.extend(fmt(v) for v in (profile.z / f).tolist())
    atomic_write_text(path, "\n".join(lines) + "\n")
