"""`read_csv`: an IMU log in CSV form (any delimiter, quoted fields, compressed, any common encoding).

The file may start with ``key,value`` metadata lines (the MPU-6050 logs of ImuCalibration: ``Fs,100``,
``Logging Type,1``), then a column-name line, then rows; or a names line only; or rows only (then
``--columns`` names the fields). Lines starting with ``#`` before the data are comments. Rows are read in
chunks straight into float64 columns, only the columns used (a text column such as ``rostopic echo -p``'s
``frame_id`` is never parsed). Every row is checked: NaN, infinite, empty and unparsable values are errors
giving the file's line numbers; nothing is dropped or filled silently. A time column of ISO 8601 date-times
(``2026-01-01T12:00:00.010``, with ``Z`` or an offset, or none for UTC) is read as seconds from its first stamp.
"""

from __future__ import annotations

import csv
import math
import os
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..timeline import TimeOptions
from . import _columns
from ._common import assemble, scale_factors
from ._kinds import refuse_kinds
from ._text import TextSource, open_text, text_source

#: Header keys (case-insensitive) whose value is the sampling frequency in Hz.
FS_KEYS: frozenset[str] = frozenset({"fs", "freq", "frequency", "sample rate", "sampling rate", "sample_rate",
                                     "sampling_rate", "sampling frequency", "sample rate (hz)", "fs (hz)", "rate"})
DELIMITERS: tuple[str, ...] = (",", ";", "\t", "|", " ")
_DELIMITER_NAMES = {",": "comma", ";": "semicolon", "\t": "tab", "|": "pipe", " ": "whitespace"}
_HEADER_SCAN_LINES = 10_000
_CHUNK_ROWS = 1 << 18
_MAX_LISTED = 10
#: The unit of a date-time (ISO 8601) time column, and where it comes from, for the jitter statement.
DATED_UNIT = ("s", "ISO 8601 date-times, read as s from the first stamp")
#: A cell of `check_problems`' list (``ax='-0,0123'``) that is a number with a decimal comma.
_DECIMAL_COMMA_CELL = re.compile(r"='[-+]?\d*,\d+([eE][-+]?\d+)?'$")


@dataclass(frozen=True)
class CsvLayout:
    """Where a CSV log's data start and how its fields are separated."""

    metadata: dict[str, str]
    names: list[str] | None
    first_data_line: int  # 1-based
    n_fields: int
    delimiter: str  # " " means runs of whitespace
    numeric: dict[str, bool]  # per column name: whether the first data row holds a number there
    #: Comma-separated rows without a names line that also read as numbers with decimal commas under another
    #: delimiter (``0,0123``): (the first data row, its fields so read, whether a names line then fits them, the
    #: flags that read them so).
    comma_reading: tuple[str, int, bool, str] | None = None


def read_csv(path: str | os.PathLike[str], *, fs: float | None = None,
             columns: Sequence[str] | Mapping[str, str] | None = None, scale: str | Mapping[str, float] | None = None,
             time: TimeOptions | None = None, delimiter: str | None = None, decimal: str = ".") -> pd.DataFrame:
    """Read an IMU log from a CSV file (also ``.gz``, ``.bz2``, ``.xz``, ``.zip``; UTF-8, UTF-16, Latin-1).

    Parameters
    ----------
    path : path-like
        The file.
    fs : float, optional
        ``--fs``: sampling frequency in Hz. Default: the slope of the time stamps if there is a time
        column, else a header line such as ``Fs,100``.
    columns : sequence of str or mapping, optional
        ``--columns``: the columns to use (names recognised as in `imuavar.data._columns`), or a mapping
        ``{file name: output name}``; without a names line, the names of all fields in order.
    scale : str or mapping, optional
        ``--scale``: factors from the file's values to m/s^2 and deg/s, keyed ``accel``, ``gyro`` or a
        column, or a preset (``mpu6050``: raw counts at the chip's power-on ranges).
    time : TimeOptions, optional
        ``--time-column``, ``--time-unit``, ``--ignore-time``, ``--on-gap``, ``--max-gap``, ``--time-base``.
    delimiter : str, optional
        ``--delimiter``: the field separator (default: sniffed among ``, ; tab | whitespace``).
    decimal : {".", ","}
        ``--decimal-comma`` gives ``","`` (then the delimiter cannot be a comma).

    Returns
    -------
    pandas.DataFrame
        As `imuavar.data.read`; attrs also ``header`` (metadata lines), ``delimiter``, ``encoding``, and for a
        date-time column ``time_origin`` (its first stamp, ISO 8601 in UTC).

    Raises
    ------
    ValueError
        Unreadable, empty or header-only file, unknown or missing column, NaN, infinite or unparsable rows (with line
        numbers), unknown rate, or gaps not accepted by ``--on-gap`` (`imuavar.timeline.GapError`).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "log.csv"
    >>> _ = p.write_text("time;gx;az\\n0;0,5;9,8\\n10;0,25;9,81\\n20;0,75;9,79\\n")
    >>> df = read_csv(p, decimal=",")             # ms stamps, semicolons, decimal commas
    >>> df.attrs["fs"], df.attrs["timeline"].unit, list(df.columns)
    (100.0, 'ms', ['az', 'gx'])
    """
    time = time if time is not None else TimeOptions()
    src, layout, names, sel, dated = prepare(path, columns, time, delimiter, decimal)
    origin: list[pd.Timestamp] = []
    raw = _read_columns(src, layout, names, sel.used, decimal, dated=dated, origin=origin)
    factors = scale_factors(scale, tuple(out for _, out, _ in sel.channels))
    values = {}
    for file_name, out, factor in channel_factors(sel, factors):
        col = raw.pop(file_name)
        if factor != 1.0:
            col *= factor
        values[out] = col
    stamps = _stamps(raw, sel.time)
    warnings, header_fs, attrs = file_attrs(src, layout, sel, factors)
    if origin:
        attrs["time_origin"] = origin[0].isoformat()  # the first stamp; the time axis counts seconds from it
    return assemble(str(src.path), values, stamps, time_name=sel.time_name, time=time, fs=fs,
                    stated_fs=header_fs, first_line=layout.first_data_line, scaled=scale is not None,
                    attrs=attrs, warnings=warnings, own_stamps=True, known_unit=DATED_UNIT if dated else None)


def prepare(path: str | os.PathLike[str], columns, time: TimeOptions, delimiter: str | None, decimal: str
            ) -> tuple[TextSource, CsvLayout, list[str], _columns.Selection, set[int]]:
    """Check the flags, scan the file's layout and choose its columns: the first step of every CSV read.

    Returns the source, layout, field names, selection and the indices of a date-time (ISO 8601) time column
    (read as seconds from the first stamp: its unit is `DATED_UNIT`, for `imuavar.data._common.timing`).
    """
    if decimal not in (".", ","):
        raise ValueError(f"decimal must be '.' or ',' (--decimal-comma), got {decimal!r}")
    if delimiter is not None and (not isinstance(delimiter, str) or len(delimiter) != 1 or delimiter in "\"'\r\n"):
        raise ValueError(f"--delimiter must be one character such as ';' or '\\t', got {delimiter!r}")
    if delimiter == "," and decimal == ",":
        raise ValueError("--decimal-comma needs a delimiter other than ',' (--delimiter ';')")
    src = text_source(path)
    layout = _scan(src, delimiter, decimal)
    names = _field_names(src.path, layout, columns)
    numeric = dict(zip(names, layout.numeric.values(), strict=True)) if layout.names is None else layout.numeric
    refuse_kinds(src, layout, names, numeric, {n for n in names if _columns.is_time_name(n)} | {time.column}, decimal)
    try:
        sel = _columns.select(names, columns if layout.names is not None else None, time.column,
                              ignore_time=time.ignore, base=time.base, numeric=numeric, source=str(src.path))
    except ValueError as exc:  # several time columns: its --ignore-time without --on-gap
        raise ValueError(time.suggest_ignore_time(str(exc))) from None
    dated = {c for c in sel.time if len(sel.time) == 1 and not numeric.get(c, True)}
    if dated and time.unit is not None:
        raise ValueError(f"{src.path}: --time-unit does not apply: the time column {sel.time[0]!r} holds "
                         f"date-times (ISO 8601), read as seconds from the first stamp")
    return src, layout, names, sel, {names.index(c) for c in dated}


def channel_factors(sel: _columns.Selection, factors: Mapping[str, float]) -> list[tuple[str, str, float]]:
    """(file column, output channel, factor into m/s^2 or deg/s) of each channel: its unit times ``--scale``."""
    return [(file_name, out, unit_factor * factors[out]) for file_name, out, unit_factor in sel.channels]


def file_attrs(src: TextSource, layout: CsvLayout, sel: _columns.Selection, factors: Mapping[str, float]
               ) -> tuple[list[str], tuple[float, str] | None, dict[str, Any]]:
    """The reader's findings, the rate its header states (Hz, where) and its attrs."""
    warnings = [*sel.notes, *([f"{src.path}: {src.note}"] if src.note else [])]
    attrs = {"name": src.path.stem, "sensor": _meta_get(layout.metadata, "sensor") or "unknown",
             "licence": "not stated (user data)", "header": dict(layout.metadata), "scale": dict(factors),
             "delimiter": _DELIMITER_NAMES.get(layout.delimiter, layout.delimiter), "encoding": src.encoding,
             "compression": src.compression, "stated_units": sel.stated_attrs()}
    return warnings, _header_fs(src.path, layout.metadata), attrs


def _stamps(raw: dict[str, np.ndarray], time_columns: tuple[str, ...]) -> np.ndarray | None:
    if not time_columns:
        return None
    if len(time_columns) == 1:
        return raw[time_columns[0]]
    sec, nsec = raw[time_columns[0]], raw[time_columns[1]]
    return sec.astype(np.int64) * 1_000_000_000 + nsec.astype(np.int64)  # exact integer ns


def _split(line: str, delimiter: str) -> list[str]:
    if delimiter == " ":
        return line.split()
    return [f.strip() for f in next(csv.reader([line], delimiter=delimiter, skipinitialspace=True))]


def _is_number(text: str, decimal: str) -> bool:
    if decimal == ",":
        text = text.replace(",", ".")
    try:
        float(text)
    except ValueError:
        return False
    return True


def _lines(src: TextSource) -> Iterator[tuple[int, str]]:
    with open_text(src) as fh:
        try:
            for lineno, line in enumerate(fh, start=1):
                if lineno > _HEADER_SCAN_LINES:
                    return
                yield lineno, line
        except UnicodeDecodeError as exc:
            raise ValueError(f"{src.path}: not valid {src.encoding} near line {lineno + 1} ({exc.reason})") from None


def _scan(src: TextSource, delimiter: str | None, decimal: str) -> CsvLayout:
    """The layout under the given or the best delimiter (the one giving the most fields per data row)."""
    lines = [(n, s.strip()) for n, s in _lines(src)]
    if not any(s for _, s in lines):
        raise ValueError(f"{src.path}: the file is empty")
    candidates = [delimiter] if delimiter else [d for d in DELIMITERS if not (d == "," and decimal == ",")]
    best, first_error = None, None
    for d in candidates:
        try:
            layout = _scan_with(src.path, lines, d, decimal)
        except ValueError as exc:
            first_error = first_error or exc
            continue
        if best is None or layout.n_fields > best.n_fields:
            best = layout
    explicit = delimiter is not None
    if best is None:
        comma = _decimal_comma_layout(src.path, lines, candidates if not explicit else DELIMITERS, decimal)
        if comma is not None:
            raise ValueError(_decimal_comma_error(src.path, lines, comma, explicit))
        raise first_error  # type: ignore[misc]
    if best.delimiter == "," and best.names is None:
        comma = _decimal_comma_layout(src.path, lines, DELIMITERS, decimal)
        if comma is not None and comma.first_data_line == best.first_data_line:
            row = next(s for n, s in lines if n == best.first_data_line)
            best = replace(best, comma_reading=(row, comma.n_fields, comma.names is not None, _comma_flag(explicit)))
    return best


def _decimal_comma_layout(path: Path, lines: list[tuple[int, str]], candidates: Sequence[str], decimal: str
                          ) -> CsvLayout | None:
    """The layout of rows read as numbers written with decimal commas (``0,0123;0,0456``: German or French
    Excel) under the first of the `candidates` delimiters other than a comma that reads them; None if none does
    or ``--decimal-comma`` was given."""
    if decimal != ".":
        return None
    for d in candidates:
        if d == ",":
            continue
        try:
            return _scan_with(path, lines, d, ",")
        except ValueError:
            continue
    return None


def _decimal_comma_error(path: Path, lines: list[tuple[int, str]], layout: CsvLayout, explicit: bool) -> str:
    """The message naming ``--decimal-comma`` for rows that read as `layout` with it."""
    row = next(s for n, s in lines if n == layout.first_data_line)
    what, how = (("a number", "one number per row") if layout.n_fields == 1 else
                 ("numbers", f"the fields are separated by {_DELIMITER_NAMES.get(layout.delimiter)}"))
    return (f"{path}: line {layout.first_data_line}: {row!r} holds {what} written with a decimal comma; pass "
            f"{_comma_flag(explicit)} ({how})")


def _comma_flag(explicit: bool) -> str:
    return "--decimal-comma instead of --delimiter ," if explicit else "--decimal-comma"


def _scan_with(path: Path, lines: list[tuple[int, str]], delimiter: str, decimal: str) -> CsvLayout:
    pre: list[tuple[int, list[str]]] = []
    for lineno, s in lines:
        if not s or s.startswith("#"):
            continue
        fields = _split(s, delimiter)
        num = [_is_number(f, decimal) for f in fields]
        names = pre[-1][1] if pre and len(pre[-1][1]) == len(fields) and not any(
            _is_number(f, decimal) for f in pre[-1][1]) else None
        if all(num) or (names is not None and 2 * sum(num) > len(fields)):
            if names is not None:
                pre.pop()
            meta = {f[0]: delimiter.join(f[1:]) for _, f in pre}
            keys = names if names is not None else [str(i) for i in range(len(fields))]
            return CsvLayout(meta, names, lineno, len(fields), delimiter, dict(zip(keys, num, strict=True)))
        if (not fields[0] or num[0]) and any(num):
            # Metadata lines start with a key, names lines hold no number: this is a broken data row.
            raise ValueError(f"{path}: line {lineno}: unparsable data row {s!r} (an empty or non-numeric field)")
        pre.append((lineno, fields))
    if len(lines) >= _HEADER_SCAN_LINES:
        raise ValueError(f"{path}: no data row in the first {_HEADER_SCAN_LINES} lines (delimiter "
                         f"{_DELIMITER_NAMES.get(delimiter, delimiter)}); check --delimiter and --decimal-comma")
    if not pre:
        raise ValueError(f"{path}: no data rows, only comment lines")
    span = f"line {pre[0][0]}" if len(pre) == 1 else f"lines {pre[0][0]}-{pre[-1][0]}"
    raise ValueError(f"{path}: no data rows, only header {span}")


def _field_names(path: Path, layout: CsvLayout, columns: Sequence[str] | Mapping[str, str] | None) -> list[str]:
    if layout.names is not None:
        return layout.names
    if columns is None or isinstance(columns, (str, Mapping)):
        def example(n: int) -> str:
            return ",".join(["time", "ax", "ay", "az", "gx", "gy", "gz"][-n:])
        n_fields = layout.n_fields
        fields = f"--columns with the names of its {n_fields} fields in order, e.g. --columns {example(n_fields)}"
        if layout.comma_reading is not None:
            row, n, named, flag = layout.comma_reading
            if named:  # the line before the rows names their fields only when they are read with decimal commas
                what = "a number" if n == 1 else f"{n} numbers"
                raise ValueError(f"{path}: line {layout.first_data_line}: {row!r} holds {what} written with a "
                                 f"decimal comma, one for each name on the line before it; pass {flag}")
            raise ValueError(
                f"{path}: no column-name line before the first data row (line {layout.first_data_line}, {row!r}); "
                f"pass {fields}, "
                f"or, if it holds {'one number' if n == 1 else f'{n} numbers'} written with a decimal comma, "
                + flag.replace("comma", f"comma --columns {example(n)}", 1))
        raise ValueError(
            f"{path}: no column-name line before the first data row (line {layout.first_data_line}); pass {fields}")
    names = list(columns)
    if len(names) != layout.n_fields:
        raise ValueError(f"{path}: --columns gives {len(names)} names but the rows have {layout.n_fields} fields "
                         f"(line {layout.first_data_line})")
    return names


def _pandas_args(src: TextSource, layout: CsvLayout, names: list[str], use: list[int], decimal: str,
                 encoding: str) -> dict[str, Any]:
    # No names and no usecols: with either, pandas drops the extra fields of a row too long without a word.
    # Only empty fields are NA: a written "nan" goes to `_coerce_chunk`, so a last row of NaN is not a blank line.
    return dict(sep=r"\s+" if layout.delimiter == " " else layout.delimiter, header=None,
                skiprows=layout.first_data_line - 1, keep_default_na=False, na_values=[""],
                skip_blank_lines=False, encoding=encoding, compression=src.compression, decimal=decimal,
                engine="c", quotechar='"', skipinitialspace=True)


def _read_columns(src: TextSource, layout: CsvLayout, names: list[str], used: list[str], decimal: str, *,
                  dated: set[int] = frozenset(), origin: list | None = None) -> dict[str, np.ndarray]:
    """The used columns of every data row as float64 arrays; bad rows raise with their line numbers.

    Columns ``dated`` hold ISO 8601 date-times: they come back as seconds from the first stamp, which is
    appended to ``origin`` (UTC; stamps without a zone are taken as UTC).
    """
    use = sorted({names.index(u) for u in used})
    origin = [] if origin is None else origin
    try:
        columns = _read_chunks(src, layout, names, use, decimal, src.encoding, dated, origin)
    except UnicodeDecodeError:
        origin.clear()
        columns = _read_chunks(src, layout, names, use, decimal, "latin-1", dated, origin)
    return {names[i]: col for i, col in columns.items()}


class _Columns:
    """Output columns filled chunk by chunk, grown in place (realloc: the rows read so far are not copied)."""

    def __init__(self, use: list[int], capacity: int) -> None:
        self.cols = {i: np.empty(max(capacity, 1)) for i in use}
        self.n = 0

    def append(self, chunk: pd.DataFrame) -> None:
        m = len(chunk)
        capacity = next(iter(self.cols.values())).size
        if self.n + m > capacity:
            for col in self.cols.values():
                col.resize(max(2 * capacity, self.n + m), refcheck=False)
        for i, col in self.cols.items():
            col[self.n: self.n + m] = chunk[i].to_numpy(dtype=np.float64, copy=False)
        self.n += m

    def finish(self, n: int) -> dict[int, np.ndarray]:
        for col in self.cols.values():
            col.resize(n, refcheck=False)
        return self.cols


def _seconds_from_origin(text: pd.Series, origin: list) -> pd.Series:
    """ISO 8601 date-time strings as float seconds from ``origin[0]`` (set from the first valid stamp)."""
    stamps = pd.to_datetime(text.str.strip(), format="ISO8601", utc=True, errors="coerce")
    if not origin:
        valid = stamps.dropna()
        if valid.empty:
            return pd.Series(np.nan, index=text.index)
        origin.append(valid.iloc[0])
    ns = (stamps - origin[0]).to_numpy(dtype="timedelta64[ns]").astype(np.int64).astype(np.float64)
    return pd.Series(np.where(stamps.isna().to_numpy(), np.nan, ns * 1e-9), index=text.index)


def _read_chunks(src: TextSource, layout: CsvLayout, names: list[str], use: list[int], decimal: str,
                 encoding: str, dated: set[int] = frozenset(), origin: list | None = None) -> dict[int, np.ndarray]:
    out = _Columns(use, _row_bound(src, layout))
    problems = Problems()
    for chunk in iter_chunks(src, layout, names, use, decimal, encoding, problems, dated, origin):
        out.append(chunk)
    n = out.n - _trailing_blank_rows(out, use, layout.first_data_line, problems.last_text)
    check_problems(src, layout, problems, n)
    return out.finish(n)


class Problems(list):
    """The bad cells found so far, as (file line, what); `last_text`: the last line with a cell of text that is
    no number (0: none), so that rows up to it are never taken for blank lines after the data."""

    def __init__(self) -> None:
        super().__init__()
        self.last_text = 0

    def text(self, line: int, name: str, value: str) -> None:
        """Note the cell ``name`` of file line `line`, whose text `value` is no number."""
        self.append((line, f"{name}={value!r}"))
        self.last_text = max(self.last_text, line)


def iter_chunks(src: TextSource, layout: CsvLayout, names: list[str], use: list[int], decimal: str, encoding: str,
                problems: Problems, dated: set[int] = frozenset(), origin: list | None = None
                ) -> Iterator[pd.DataFrame]:
    """The data rows in consecutive chunks (columns `use`, float64; bad cells NaN, each noted in `problems` as
    (file line, what)); a malformed row raises. `check_problems` turns the notes into the error. Columns
    `dated` (ISO 8601) come as seconds from the first stamp, appended to `origin`."""
    kwargs = _pandas_args(src, layout, names, use, decimal, encoding)
    origin = [] if origin is None else origin

    def convert(chunk: pd.DataFrame, offset: int) -> pd.DataFrame:
        for i in dated:
            text = chunk[i]
            chunk[i] = _seconds_from_origin(text.fillna(""), origin)
            for r in np.flatnonzero(chunk[i].isna().to_numpy() & text.notna().to_numpy()):
                problems.text(layout.first_data_line + offset + int(r), names[i], text.iloc[r])
        return chunk
    rows = _chunk_rows(len(names))
    offset = 0
    done = False
    try:
        while not done:
            done = True
            reader = pd.read_csv(src.path, dtype={i: str if i in dated else np.float64 for i in use}, chunksize=rows,
                                 **{**kwargs, "skiprows": kwargs["skiprows"] + offset})
            with reader:
                try:
                    for chunk in reader:
                        chunk = convert(chunk, offset)
                        _note_nan(chunk, use, names, offset, layout.first_data_line, problems)
                        offset += len(chunk)
                        yield chunk
                except ValueError as exc:
                    if isinstance(exc, pd.errors.ParserError):
                        raise
                    # A chunk with unparsable text: read it as text to name the cells, then go on after it.
                    chunk = _coerce_chunk(src, kwargs, use, names, offset, layout.first_data_line, problems, dated,
                                          origin)
                    _note_nan(chunk, use, names, offset, layout.first_data_line, problems)
                    offset += len(chunk)
                    yield chunk
                    done = len(chunk) < rows
    except pd.errors.ParserError as exc:
        detail = str(exc).replace("Error tokenizing data. C error: ", "")
        raise ValueError(f"{src.path}: malformed row: {detail} (line {layout.first_data_line} has "
                         f"{layout.n_fields})") from None


def check_problems(src: TextSource, layout: CsvLayout, problems: list[tuple[int, str]], n: int) -> None:
    """ValueError listing the rows with missing, NaN, infinite or unparsable values among the first `n` data rows."""
    last_line = layout.first_data_line + n - 1
    problems = [(ln, what) for ln, what in problems if ln <= last_line]
    if problems:
        lines = sorted(problems)
        listed = "; ".join(f"line {ln}: {what}" for ln, what in lines[:_MAX_LISTED])
        more = f" (and {len(lines) - _MAX_LISTED} more)" if len(lines) > _MAX_LISTED else ""
        comma = next(((ln, what) for ln, what in lines if _DECIMAL_COMMA_CELL.search(what)), None)
        fix = ("Fix or remove these rows (nothing is dropped silently)" if comma is None or layout.delimiter == ","
               else f"Line {comma[0]}'s {comma[1]} is a number written with a decimal comma: pass --decimal-comma")
        raise ValueError(f"{src.path}: {len({ln for ln, _ in lines})} row(s) with missing, NaN, infinite or "
                         f"unparsable values: {listed}{more}. {fix}.")
    if n <= 0:
        raise ValueError(f"{src.path}: no data rows")


def _row_bound(src: TextSource, layout: CsvLayout, block: int = 1 << 24) -> int:
    """At most how many data rows an uncompressed file has (its newlines, counted block by block), so the
    columns are allocated once; a compressed file's columns grow (the first guess 1 M rows)."""
    if src.compression is not None or src.encoding.startswith("utf-16"):
        return 1 << 20
    newlines = 0
    with src.path.open("rb") as fh:
        while chunk := fh.read(block):
            newlines += chunk.count(b"\n")
    return max(1, newlines - layout.first_data_line + 2)


def _trailing_blank_rows(out: _Columns, use: list[int], first_line: int, last_text: int) -> int:
    """Rows at the end that are NaN in every used column (blank lines after the data), after the last line
    holding text that is no number, `last_text` (``end of log``: reported, not dropped)."""
    n = 0
    while (n < out.n and first_line + out.n - 1 - n > last_text
           and all(np.isnan(out.cols[i][out.n - 1 - n]) for i in use)):
        n += 1
    return n


def _chunk_rows(n_fields: int) -> int:
    """Rows per chunk: at most about 2 M fields, so wide files (rostopic exports) keep small chunks."""
    return min(_CHUNK_ROWS, max(1 << 12, (2 << 20) // max(1, n_fields)))


def _coerce_chunk(src: TextSource, kwargs: dict[str, Any], use: list[int], names: list[str], offset: int,
                  first_line: int, problems: Problems, dated: set[int] = frozenset(),
                  origin: list | None = None) -> pd.DataFrame:
    """Re-read one chunk as text to name its unparsable cells; returns it with those cells NaN."""
    text = pd.read_csv(src.path, dtype=str, na_filter=False, nrows=_chunk_rows(len(names)),
                       **{**kwargs, "skiprows": kwargs["skiprows"] + offset, "decimal": ".", "na_values": None})
    out = pd.DataFrame(index=text.index)
    na_tokens = {"", "nan", "NaN", "NAN", "NA", "N/A", "null", "NULL", "None"}
    for i in use:
        col = text[i].fillna("").str.strip()
        numeric = col.str.replace(",", ".", regex=False) if kwargs["decimal"] == "," else col
        num = _seconds_from_origin(col, origin) if i in dated else pd.to_numeric(numeric, errors="coerce")
        for r in np.flatnonzero(num.isna().to_numpy() & ~col.isin(na_tokens).to_numpy()):
            problems.text(first_line + offset + int(r), names[i], col.iloc[r])
        written = np.flatnonzero(col.isin(na_tokens - {""}).to_numpy())
        if written.size:  # a NaN written out ("nan"): reported as NaN, and never taken for a blank line
            problems.last_text = max(problems.last_text, first_line + offset + int(written[-1]))
        out[i] = num.astype(np.float64)
    return out


def _note_nan(chunk: pd.DataFrame, use: list[int], names: list[str], offset: int, first_line: int,
              problems: list[tuple[int, str]]) -> None:
    known = {ln for ln, _ in problems}
    for i in use:
        col = chunk[i].to_numpy(dtype=np.float64, copy=False)
        for r in np.flatnonzero(~np.isfinite(col)):
            line = first_line + offset + int(r)
            if line not in known:
                problems.append((line, f"{names[i]} missing or NaN" if np.isnan(col[r]) else
                                 f"{names[i]}={col[r]:+} (not finite)"))


def _meta_get(meta: Mapping[str, str], key: str) -> str | None:
    for k, v in meta.items():
        if k.strip().lower() == key:
            return v
    return None


def _header_fs(path: Path, meta: Mapping[str, str]) -> tuple[float, str] | None:
    key = next((k for k in meta if k.strip().lower() in FS_KEYS), None)
    if key is None:
        return None
    try:
        value = float(meta[key])
    except ValueError:
        raise ValueError(f"{path}: header line {key!r} = {meta[key]!r} is not a number of Hz") from None
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{path}: header line {key!r} = {meta[key]!r} is not a positive number of Hz")
    return value, f"header line {key!r}"
