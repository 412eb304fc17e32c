"""Survey tables in row chunks, for :mod:`dafgen.screening.run`.

Reading
-------
A survey is a CSV file, a Parquet file or a pandas DataFrame. It is cut once into *parts* of
at most ``chunk_rows`` rows (:func:`plan_parts`); the in-process path and the Dask path read
exactly the same parts with :func:`read_part`, so both compute on identical chunks.

* CSV: UTF-8 (a BOM is allowed), comma-separated, one record per line (no line breaks inside
  quoted fields), a header line naming the columns, optionally preceded by comment lines
  starting with ``#``. Blank lines are skipped. Every cell is read as text, untouched; the
  screening parses the columns it uses. A line with more or fewer fields than the header is
  not dropped: it becomes a row with an error (`FIELD_COUNT`).
* Parquet: read by row groups with pyarrow; columns keep their types.
* DataFrame: taken as it is (its index is ignored).

Every part carries the survey's row numbers (column ``row``, 1-based, in file order) and, for
CSV, the file's line numbers (column ``line``, 1-based), so that an error can name both.

Writing
-------
Output files go through :class:`dafgen.outputs.AtomicFile` (re-exported here): a locked
temporary file in the destination folder, moved into place with :func:`os.replace` only when
everything was written, so an output file appears complete or not at all.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

from dafgen.outputs import AtomicFile  # noqa: F401  (re-exported; it lived here)

__all__ = ["SurveyError", "SurveySource", "open_survey", "plan_parts", "read_part",
           "FIELD_COUNT"]

FIELD_COUNT = "__field_count__"
"""Hidden column: for a CSV line whose field count differs from the header's, the message."""


class SurveyError(ValueError):
    """A survey that cannot be read at all (the message names the file and the rule)."""


@dataclass(frozen=True)
class SurveySource:
    """Where a survey comes from.

    Attributes
    ----------
    kind : str
        ``'csv'``, ``'parquet'`` or ``'frame'``.
    name : str
        The file path, or ``'<DataFrame>'``.
    columns : tuple of str
        Column names in file order.
    n_rows : int
        Data rows (blank CSV lines not counted).
    header_line, data_start : int
        CSV: the 1-based line number of the header, the byte offset of the line after it.
    frame : pandas.DataFrame or None
        The DataFrame, for kind ``'frame'``.
    """

    kind: str
    name: str            # file path, or '<DataFrame>'
    columns: tuple       # column names in file order
    n_rows: int
    header_line: int = 0     # CSV: 1-based line number of the header
    data_start: int = 0      # CSV: byte offset of the first line after the header
    frame: object = None     # the DataFrame for kind 'frame'


@dataclass(frozen=True)
class Part:
    """One chunk of the survey: rows ``start_row + 1`` … ``start_row + n_rows`` (1-based).

    Attributes
    ----------
    index, start_row, n_rows : int
    byte_start, byte_end, first_line : int
        CSV: the byte range of the chunk's lines and the line number of its first byte.
    row_groups : tuple of (int, int)
        Parquet: (row group, first survey row of the group) of the groups the chunk touches.
    """

    index: int
    start_row: int
    n_rows: int
    byte_start: int = 0      # CSV
    byte_end: int = 0
    first_line: int = 0      # CSV: line number of the part's first byte
    row_groups: tuple = ()   # Parquet: (group, first row of the group)


def open_survey(survey):
    """Open a survey: its kind, columns and number of rows (the rows are read later).

    Parameters
    ----------
    survey : str, os.PathLike or pandas.DataFrame
        A .csv (or .txt) or .parquet (.pq) file, or a DataFrame.

    Returns
    -------
    SurveySource

    Raises
    ------
    SurveyError
        No such file, an unknown file type, an unreadable file, an empty CSV, or an empty or
        repeated column name (the message names the file and the line).
    """
    import pandas as pd

    if isinstance(survey, pd.DataFrame):
        cols = tuple(str(c) for c in survey.columns)
        if len(set(cols)) != len(cols):
            raise SurveyError("<DataFrame>: column names must be unique")
        return SurveySource("frame", "<DataFrame>", cols, len(survey), frame=survey)
    path = Path(survey)
    if not path.is_file():
        raise SurveyError(f"{path}: no such survey file")
    suffix = path.suffix.lower()
    if suffix in (".parquet", ".pq"):
        import pyarrow.parquet as pq

        try:
            f = pq.ParquetFile(path)
        except Exception as exc:  # pyarrow raises several types for a broken file
            raise SurveyError(f"{path}: not a readable Parquet file ({exc})") from None
        return SurveySource("parquet", str(path), tuple(f.schema_arrow.names),
                            f.metadata.num_rows)
    if suffix in (".csv", ".txt"):
        return _open_csv(path)
    raise SurveyError(f"{path}: unknown survey file type {path.suffix!r}: use .csv or .parquet")


def _open_csv(path):
    with path.open("rb") as f:
        data_start, header_line, header = 0, 0, None
        lineno = 0
        while True:
            raw = f.readline()
            if not raw:
                break
            lineno += 1
            text = _decode(path, raw, lineno)
            if lineno == 1 and text.startswith("\ufeff"):
                text = text[1:]
            if not text.strip() or text.lstrip().startswith("#"):
                continue
            header = text
            header_line = lineno
            data_start = f.tell()
            break
        if header is None:
            raise SurveyError(f"{path}: empty survey (no header line)")
        cols = next(csv.reader([header]))
        cols = tuple(c.strip() for c in cols)
        if any(not c for c in cols):
            raise SurveyError(f"{path}: line {header_line}: the header has an empty column name")
        dup = sorted({c for c in cols if cols.count(c) > 1})
        if dup:
            raise SurveyError(f"{path}: line {header_line}: column {dup[0]!r} appears twice "
                              "in the header")
        n = 0
        for raw in f:
            if raw.strip():
                n += 1
    return SurveySource("csv", str(path), cols, n, header_line=header_line,
                        data_start=data_start)


def _decode(path, raw, lineno):
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise SurveyError(f"{path}: line {lineno}: not UTF-8 text") from None


def plan_parts(src, chunk_rows):
    """Cut the survey into :class:`Part` s of at most ``chunk_rows`` rows.

    Parameters
    ----------
    src : SurveySource
    chunk_rows : int
        At least 1.

    Returns
    -------
    list of Part
        In survey order; empty for a survey without rows.
    """
    if not (isinstance(chunk_rows, int) and chunk_rows >= 1):
        raise ValueError(f"chunk_rows must be an integer ≥ 1; got {chunk_rows!r}")
    parts = []
    if src.kind == "frame":
        for i, s in enumerate(range(0, src.n_rows, chunk_rows)):
            parts.append(Part(i, s, min(chunk_rows, src.n_rows - s)))
        return parts
    if src.kind == "parquet":
        import pyarrow.parquet as pq

        md = pq.ParquetFile(src.name).metadata
        starts, s = [], 0
        for g in range(md.num_row_groups):
            starts.append(s)
            s += md.row_group(g).num_rows
        for i, a in enumerate(range(0, src.n_rows, chunk_rows)):
            b = min(a + chunk_rows, src.n_rows)
            groups = tuple((g, starts[g]) for g in range(md.num_row_groups)
                           if starts[g] < b and starts[g] + md.row_group(g).num_rows > a)
            parts.append(Part(i, a, b - a, row_groups=groups))
        return parts
    # CSV: byte offsets of every chunk_rows-th non-blank data line
    data_start = src.data_start
    with open(src.name, "rb") as f:
        f.seek(data_start)
        lineno = src.header_line
        pos = data_start
        count = 0
        cur_start, cur_line, cur_rows = None, None, 0
        for raw in f:
            lineno += 1
            if raw.strip():
                if cur_start is None:
                    cur_start, cur_line = pos, lineno
                cur_rows += 1
                count += 1
                if cur_rows == chunk_rows:
                    end = pos + len(raw)
                    parts.append(Part(len(parts), count - cur_rows, cur_rows, cur_start, end,
                                      cur_line))
                    cur_start, cur_rows = None, 0
            pos += len(raw)
        if cur_rows:
            parts.append(Part(len(parts), count - cur_rows, cur_rows, cur_start, pos, cur_line))
    return parts


def read_part(src, part):
    """The rows of one :class:`Part`.

    Parameters
    ----------
    src : SurveySource
    part : Part

    Returns
    -------
    pandas.DataFrame
        ``row`` (1-based survey row), for CSV ``line`` (1-based file line) and
        :data:`FIELD_COUNT`, then the survey's columns (CSV cells as text, untouched).
    """
    import numpy as np
    import pandas as pd

    rows = np.arange(part.start_row + 1, part.start_row + part.n_rows + 1, dtype=np.int64)
    if src.kind == "frame":
        df = src.frame.iloc[part.start_row:part.start_row + part.n_rows].copy()
        df.columns = [str(c) for c in df.columns]
        df.index = pd.RangeIndex(part.n_rows)
        df.insert(0, "row", rows)
        return df
    if src.kind == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        f = pq.ParquetFile(src.name)
        if part.n_rows == 0:
            table = f.schema_arrow.empty_table()
        else:
            table = f.read_row_groups([g for g, _ in part.row_groups])
            first = part.row_groups[0][1]
            table = table.slice(part.start_row - first, part.n_rows)
        df = pa.Table.to_pandas(table) if isinstance(table, pa.Table) else table.to_pandas()
        df.index = pd.RangeIndex(len(df))
        df.insert(0, "row", rows)
        return df
    ncol = len(src.columns)
    cols = [[] for _ in range(ncol)]
    lines, bad = [], []
    if part.n_rows:
        with open(src.name, "rb") as f:
            f.seek(part.byte_start)
            data = f.read(part.byte_end - part.byte_start)
        lineno = part.first_line - 1
        for raw in io.BytesIO(data):
            lineno += 1
            if not raw.strip():
                continue
            text = _decode(src.name, raw, lineno).rstrip("\r\n")
            fields = next(csv.reader([text]), [])
            lines.append(lineno)
            if len(fields) != ncol:
                bad.append(f"line {lineno} has {len(fields)} fields, the header has {ncol}")
                fields = (fields + [""] * ncol)[:ncol]
            else:
                bad.append("")
            for c, v in zip(cols, fields):
                c.append(v)
    df = pd.DataFrame({name: pd.Series(c, dtype=object) for name, c in zip(src.columns, cols)})
    df = df.astype({name: "str" for name in src.columns})
    df.insert(0, "row", rows)
    df.insert(1, "line", np.asarray(lines, dtype=np.int64))
    df[FIELD_COUNT] = pd.Series(bad, dtype="str") if bad else pd.Series([], dtype="str")
    return df
