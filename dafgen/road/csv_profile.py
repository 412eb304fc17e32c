"""CSV profile files, read in bounded memory (the format: :mod:`dafgen.road.io`).

:func:`read_csv` returns a :class:`~dafgen.road.io_common.Samples` (x, z [m], name, source).
A block of lines is parsed by numpy's reader and every rule is checked on the arrays
(finite values, x strictly increasing within and across blocks); a block that fails any
of them is read again line by line, which raises the one-line error naming the file, the
line and the rule. The header (if any) and the first data line are read line by line.
"""

from __future__ import annotations

import os
import re

import numpy as np

from dafgen.road.io_common import (
    _ODD_BREAKS,
    _SPLIT,
    Samples,
    _blocks,
    _fast_table,
    _lines,
    _number,
    _resolve_unit,
    _short,
)

__all__ = ["read_csv"]

_UNIT_IN_NAME = re.compile(r"^(?P<name>.*?)\s*(?:_(?P<u1>[A-Za-z]+)|\[(?P<u2>[^\]]*)\]|"
                           r"\((?P<u3>[^)]*)\))\s*$")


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


class _CsvState:
    """What the CSV reader carries from block to block."""

    def __init__(self, p):
        self.p = p
        self.header = None
        self.header_line = None
        self.seen_data = False
        self.last_x = None
        self.last_line = None
        self.xs = []
        self.zs = []
        self.count = 0


def _csv_slow(st, lines, line0):
    """Line by line (the exact rules and messages); appends the block's samples."""
    p = st.p
    xs, zs = [], []
    for lineno, line in enumerate(lines, start=line0):
        body = line.strip()
        if not body or body.startswith("#"):
            continue
        fields = [f for f in _SPLIT.split(body) if f]
        if st.header is None and not st.seen_data:
            try:
                [float(f) for f in fields]
            except ValueError:
                fields = _header_fields(body)
                if len(fields) != 2:
                    raise ValueError(f"{p}:{lineno}: header {_short(body)} must name exactly "
                                     f"2 columns (x, z); it has {len(fields)}") from None
                st.header = [_header_unit(f) for f in fields]
                st.header_line = lineno
                continue
        if len(fields) != 2:
            raise ValueError(f"{p}:{lineno}: expected 2 columns (x, z), found {len(fields)} "
                             f"in {_short(body)}")
        x = _number(fields[0], p, lineno, "x")
        z = _number(fields[1], p, lineno, "z")
        if st.last_x is not None and not x > st.last_x:
            what = "repeats" if x == st.last_x else "is smaller than"
            raise ValueError(f"{p}:{lineno}: x = {fields[0]} {what} x = {st.last_x!r} on line "
                             f"{st.last_line}; positions must be strictly increasing")
        st.last_x, st.last_line = x, lineno
        st.seen_data = True
        xs.append(x)
        zs.append(z)
    if xs:
        st.xs.append(np.array(xs))
        st.zs.append(np.array(zs))
        st.count += len(xs)


def _csv_block(st, text, line0):
    """One block: numpy's reader when it can (every rule checked on the arrays), else
    line by line."""
    while not st.seen_data and text:  # the header (if any) and the first data line
        cut = text.find("\n") + 1 or len(text)
        first = text[:cut].removesuffix("\n").removesuffix("\r")
        if any(c in first for c in _ODD_BREAKS):  # (an unusual line break: all line by line)
            return _csv_slow(st, _lines(text), line0)
        _csv_slow(st, [first], line0)
        text = text[cut:]
        line0 += 1
    if not text:
        return None
    body = text
    if "#" in body:  # comment lines (only whole lines; a '#' elsewhere is a bad field)
        body = "\n".join(ln for ln in _lines(body) if not ln.lstrip().startswith("#"))
        if "#" in body:
            return _csv_slow(st, _lines(text), line0)
    arr = _fast_table(body)
    if arr is None or (arr.size and arr.shape[1] != 2):
        return _csv_slow(st, _lines(text), line0)
    if arr.shape[0] == 0:
        return None
    x, z = arr[:, 0].copy(), arr[:, 1].copy()
    ok = bool(np.all(np.isfinite(x)) and np.all(np.isfinite(z)))
    ok = ok and bool(np.all(x[1:] > x[:-1])) and (st.last_x is None or x[0] > st.last_x)
    if not ok:
        return _csv_slow(st, _lines(text), line0)
    st.xs.append(x)
    st.zs.append(z)
    st.count += x.size
    st.last_x = float(x[-1])
    st.last_line = line0 + _last_data_line(text)
    return None


def _last_data_line(text):
    """Offset (from the block's first line) of its last data line (for messages only; a
    block on the fast path has no line breaks but \\n and \\r\\n)."""
    end = len(text)
    while end > 0:
        start = text.rfind("\n", 0, end - 1) + 1 if text[end - 1] == "\n" else \
            text.rfind("\n", 0, end) + 1
        body = text[start:end].strip()
        if body and not body.startswith("#"):
            return text.count("\n", 0, start)
        end = start
        if start == 0:
            break
    return 0


def read_csv(p, ux, uz, block_bytes=None):
    """Read a CSV profile file (format: :mod:`dafgen.road.io`).

    Parameters
    ----------
    p : str
        The path.
    ux, uz : str or None
        x and z units from ``units=`` (None: the header's, else metres).
    block_bytes : int, optional
        Bytes per block (default ``BLOCK_BYTES``).

    Returns
    -------
    Samples
        x, z [m], the file's stem as name, the path as source.
    """
    st = _CsvState(p)
    for text, line0 in _blocks(p, block_bytes):
        _csv_block(st, text, line0)
    if st.count < 2:
        raise ValueError(f"{p}: a profile needs at least 2 data lines (x, z); found "
                         f"{st.count}")
    hx = st.header[0][1] if st.header else None
    hz = st.header[1][1] if st.header else None
    where = f"{p}:{st.header_line}" if st.header else p
    fx = _resolve_unit(hx, ux, where, "x")
    fz = _resolve_unit(hz, uz, where, "z")
    x = _joined(st.xs, fx)
    st.xs = None
    z = _joined(st.zs, fz)
    st.zs = None
    name = os.path.splitext(os.path.basename(p))[0]
    return Samples(x, z, name, p)


def _joined(parts, factor):
    out = np.concatenate(parts) if len(parts) > 1 else parts[0]
    parts.clear()
    if factor != 1.0:
        out *= factor
    return out


# ---------------------------------------------------------------------- ERD
