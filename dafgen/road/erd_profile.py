"""ERD text profile files, read in bounded memory (the format: :mod:`dafgen.road.io`).

:func:`read_erd` reads the header up to END line by line, then the data in blocks (each
parsed by numpy, or line by line where that fails, which names the bad line), keeping only
the chosen channel (memory of one channel). An ERD file that states no units (no UNITSNAM
or no XUNITS line) and no ``units=``: metres are assumed, with one
:class:`dafgen.checks.UnitsWarning` line saying so.
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from dafgen.checks import UnitsWarning
from dafgen.road.io_common import (
    _ODD_BREAKS,
    _SPLIT,
    _TO_BLANK,
    Samples,
    _blocks,
    _lines,
    _number,
    _resolve_unit,
    _short,
)

__all__ = ["read_erd"]


def _erd_header(p, lines):
    """(nchan, nscan, dx, title, channel units, xunits, index of the END line)."""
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
    title, chan_units, xunits = None, None, None
    for i in range(2, len(lines)):
        line = lines[i]
        key = line[:8].strip().upper()
        if line.strip().upper() == "END":
            return int(nchan), int(nscan), dx, title, chan_units, xunits, i
        if key.startswith("TITLE"):
            title = line[5:].strip() or None
        elif key.startswith("UNITSNAM"):
            chan_units = line.strip()[8:].split()
        elif key.startswith("XUNITS"):
            xunits = line.strip()[6:].strip() or None
    return None


_ERD_HEADER_LINES = 100_000
"""An ERD header (line 1 to END) longer than this is refused (a file with no END line)."""


def read_erd(p, ux, uz, channel, block_bytes=None):
    """Read an ERD text profile file (format: :mod:`dafgen.road.io`).

    Parameters
    ----------
    p : str
        The path.
    ux, uz : str or None
        x and z units from ``units=`` (None: the file's, else metres with a warning).
    channel : int or None
        1-based channel (default 1).
    block_bytes : int, optional
        Bytes per block (default ``BLOCK_BYTES``).

    Returns
    -------
    Samples
        x (from 0) and z [m], the TITLE (or the file's stem) as name, the path as source.
    """
    blocks = _blocks(p, block_bytes)
    head = []  # the header's lines (the first block(s), up to END)
    parsed = None
    rest_text, rest_line = "", 1
    checked = False
    for text, _first_line in blocks:
        lines = _lines(text)
        head.extend(lines)
        if len(head) >= 2 and (not checked or any(ln.strip().upper() == "END"
                                                  for ln in lines)):
            checked = True  # (lines 1 and 2 are checked as soon as they are read)
            parsed = _erd_header(p, head)
            if parsed is not None:
                end = parsed[-1]
                rest_text = "\n".join(head[end + 1:])
                rest_line = end + 2
                break
        if len(head) > _ERD_HEADER_LINES:
            break
    if parsed is None:
        if len(head) < 2:
            _erd_header(p, head)  # the message for a file of ≤ 1 line
        raise ValueError(f"{p}: ERD header has no END line (a binary .bin data file is not "
                         "supported; the data must follow END as text)")
    del head
    nchan, nscan, dx, title, chan_units, xunits, _ = parsed
    if channel is None:
        channel = 1
    if not isinstance(channel, (int, np.integer)) or isinstance(channel, bool) or \
            not 1 <= channel <= nchan:
        raise ValueError(f"{p}: channel must be an integer 1…{nchan} (the file has {nchan} "
                         f"channel(s)); got {channel!r}")
    zunit_file = None
    if chan_units is not None:
        if len(chan_units) < channel:
            raise ValueError(f"{p}: UNITSNAM lists {len(chan_units)} unit(s) but channel "
                             f"{channel} was asked for")
        zunit_file = chan_units[channel - 1]
    fx = _resolve_unit(xunits, ux, p, "XUNITS")
    fz = _resolve_unit(zunit_file, uz, p, f"channel {channel}")
    total = nchan * nscan
    out = np.empty(nscan)  # the chosen channel only (memory of one channel)
    got = 0  # values read so far (all channels, scan order)
    for text, first_line in _chain([(rest_text, rest_line)], blocks):
        vals = _erd_values(p, text, first_line, total - got, nchan, nscan)
        if vals.size:
            i0 = (channel - 1 - got) % nchan
            sel = vals[i0::nchan]
            k0 = (got + i0) // nchan
            out[k0:k0 + sel.size] = sel
            got += vals.size
    if got != total:
        raise ValueError(f"{p}: ERD data has {got} values; the header (line 2) "
                         f"promises {nchan} channel(s) × {nscan} samples = {total}")
    no_z = zunit_file is None and uz is None
    no_x = xunits is None and ux is None
    if no_z or no_x:
        what = {(True, True): ("UNITSNAM and no XUNITS", "heights and spacing"),
                (True, False): ("UNITSNAM", "heights"),
                (False, True): ("XUNITS", "spacing")}[(no_z, no_x)]
        warnings.warn(f"{p}: no {what[0]} line: {what[1]} read as metres; if not, give the "
                      "units (units='mm', CLI --units mm)", UnitsWarning, stacklevel=4)
    x = np.arange(nscan) * (dx * fx)
    if fz != 1.0:
        out *= fz
    name = title or os.path.splitext(os.path.basename(p))[0]
    return Samples(x, out, name, p)


def _chain(first, rest):
    yield from first
    yield from rest


def _erd_values(p, text, line0, room, nchan, nscan):
    """The numbers of a block of ERD data (blanks or commas between them), at most
    ``room`` of them (more is an error naming the line)."""
    if not text.strip():
        return np.empty(0)
    vals = None
    if not any(c in text for c in _ODD_BREAKS[1:]) and \
            text.count("\r") == text.count("\r\n"):
        try:
            vals = np.array(text.translate(_TO_BLANK).split(), dtype=float)
        except ValueError:
            vals = None
    if vals is not None and vals.size <= room and np.all(np.isfinite(vals)):
        return vals
    out = []
    for i, line in enumerate(_lines(text)):
        body = line.strip()
        if not body:
            continue
        for tok in _SPLIT.split(body):
            if tok:
                out.append(_number(tok, p, line0 + i, "value"))
        if len(out) > room:
            raise ValueError(f"{p}:{line0 + i}: more data than the header's {nchan} "
                             f"channel(s) × {nscan} samples")
    return np.array(out)


# ---------------------------------------------------------------------- writing
