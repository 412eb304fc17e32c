"""What the profile file readers share: units, numbers, and bounded reading of text in blocks.

:func:`_blocks` yields a file's text in blocks of about ``BLOCK_BYTES`` that end at a line
end, with the number of the block's first line (the numbering of ``str.splitlines`` on the
whole file); :func:`_fast_table` parses a block with numpy's reader (None where it cannot:
the caller then reads the block line by line, which names the bad line). Used by
:mod:`dafgen.road.csv_profile` and :mod:`dafgen.road.erd_profile`; :mod:`dafgen.road.io` is
the public face. Units: lengths to metres by ``UNITS``.
"""

from __future__ import annotations

import io as _io
import os
import re
import warnings
from typing import NamedTuple

import numpy as np

__all__ = ["UNITS", "BLOCK_BYTES", "Samples"]

UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "km": 1e3, "in": 0.0254, "ft": 0.3048}
BLOCK_BYTES = 2 ** 20
"""Bytes of a file parsed at once (a block ends at a line end; 1 MB: measured faster than
8 MB, the block stays in cache, and 40 % less peak memory)."""

_SPLIT = re.compile(r"[,;\s]+")
_TO_BLANK = str.maketrans({",": " ", ";": " ", "\t": " ", "\r": " "})
# line breaks of str.splitlines() other than \n and \r\n (a block holding one is split exactly)
_ODD_BREAKS = ("\r", "\x0b", "\x0c", "\x1c", "\x1d", "\x1e", "\x85", "\u2028", "\u2029")


class Samples(NamedTuple):
    """What a profile file holds: ``x`` [m] (strictly increasing, finite), ``z`` [m] (up
    positive, finite), ``name`` (the ERD title or the file's stem) and ``source`` (the path)."""

    x: np.ndarray
    z: np.ndarray
    name: str
    source: str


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


def _number(token, path, lineno, what):
    try:
        v = float(token)
    except ValueError:
        raise ValueError(f"{path}:{lineno}: {what} {_short(token)} is not a number") from None
    if not np.isfinite(v):
        raise ValueError(f"{path}:{lineno}: {what} is {token.strip()!r}; every value must "
                         "be a finite number")
    return v


# ---------------------------------------------------------------------- blocks of text
def _blocks(path, block_bytes=None):
    """(text, first line number) of the file in blocks that end at a line end.

    UTF-8 (a byte-order mark at the start is dropped); NUL bytes and invalid UTF-8 are
    refused naming the byte. Line numbers are those of ``str.splitlines`` on the whole file.
    """
    size = BLOCK_BYTES if block_bytes is None else int(block_bytes)
    p = os.fspath(path)
    try:
        fh = open(p, "rb")
    except OSError as exc:
        raise ValueError(f"{p}: cannot read the profile file ({exc.strerror or exc})") from None
    with fh:
        offset = 0
        line = 1
        rest = b""
        first = True
        while True:
            try:
                raw = fh.read(size)
            except OSError as exc:
                raise ValueError(f"{p}: cannot read the profile file "
                                 f"({exc.strerror or exc})") from None
            data = rest + raw
            if not data:
                return
            if raw:
                cut = data.rfind(b"\n") + 1
                if cut == 0:  # no line end in this block: read on
                    rest = data
                    continue
                block, rest = data[:cut], data[cut:]
            else:
                block, rest = data, b""
            if b"\x00" in block:
                raise ValueError(f"{p}: not a text file (contains NUL bytes)")
            try:
                text = block.decode("utf-8-sig" if first else "utf-8")
            except UnicodeDecodeError as exc:
                raise ValueError(f"{p}: not a text file (byte {offset + exc.start} is not "
                                 "UTF-8)") from None
            first = False
            yield text, line
            offset += len(block)
            line += _line_count(text)
            if not raw:
                return


def _line_count(text):
    if any(c in text for c in _ODD_BREAKS):
        return len(text.splitlines())
    return text.count("\n") + (0 if text.endswith("\n") or not text else 1)


def _lines(text):
    return text.splitlines()


def _fast_table(text):
    """The rows of ``text`` (no header, comment lines already removed) as an (n, k) float
    array by numpy's reader, or None if it cannot parse them all (the caller then reads the
    block line by line, which names the bad line)."""
    if any(c in text for c in _ODD_BREAKS[1:]) or \
            "\r" in text and text.count("\r") != text.count("\r\n"):
        return None  # (a line break numpy's reader does not know: line by line)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # ("input contained no data": an empty block)
            arr = np.loadtxt(_io.StringIO(text.translate(_TO_BLANK)), dtype=float,
                             comments=None, ndmin=2)
    except ValueError:
        return None
    return arr
