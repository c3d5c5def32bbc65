"""Refuse a table (CSV, Parquet) whose rows are of several kinds, named by a text column
(``timestamp_ns,sensor,x,y,z`` with ``ACCEL`` and ``GYRO`` rows interleaved, as phone and embedded loggers write).

Read as one stream, such a file mixes the sensors: the rate is the sum of theirs and one sensor's values go into
the other's axes, with no error. imuavar reads one sensor per file, so the reader stops and says how to split it.
A text column with one value (``frame_id``) or with many (free text) is no kind column.
"""

from __future__ import annotations

import re
import shlex
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

#: At most this many distinct values make a text column a column of row kinds.
MAX_KINDS = 16
_CAT = {"gzip": "zcat", "bz2": "bzcat", "xz": "xzcat"}


def kind_counts(src, layout, names: Sequence[str], name: str, decimal: str) -> Counter | None:
    """The number of rows of each value of the text column `name` of a CSV log, or None when it holds one
    value or more than `MAX_KINDS` (read in chunks, stopping there) or cannot be read this way (the reader
    proper reports that)."""
    from ._csv import _pandas_args

    i = names.index(name)
    args = _pandas_args(src, layout, list(names), [i], decimal, src.encoding)
    args.update(usecols=[i], dtype=str, keep_default_na=False, na_filter=False, chunksize=1 << 18)
    counts: Counter = Counter()
    try:
        with pd.read_csv(src.path, **args) as chunks:
            for chunk in chunks:
                counts.update(v for v in chunk[i].str.strip() if v)
                if len(counts) > MAX_KINDS:
                    return None
    except (ValueError, UnicodeDecodeError, pd.errors.ParserError):
        return None
    return counts if len(counts) > 1 else None


def refuse_kinds(src, layout, names: Sequence[str], numeric: Mapping[str, bool], skip: set[str],
                 decimal: str) -> None:
    """Raise if a text column of a CSV log (not in `skip`, the time columns) splits its rows into kinds."""
    for name in names:
        if numeric.get(name, True) or name in skip:
            continue
        counts = kind_counts(src, layout, names, name, decimal)
        if counts is not None:
            split = _split_command(src, layout, names.index(name) + 1, _example_kind(counts))
            raise ValueError(kinds_message(str(src.path), name, counts, split))


def refuse_parquet_kinds(source: str, file, names: Sequence[str], numeric: Mapping[str, bool],
                         skip: set[str]) -> None:
    """Raise if a text column of a Parquet file (a `pyarrow.parquet.ParquetFile`) splits its rows into kinds."""
    import pyarrow.compute as pc

    for name in names:
        if numeric.get(name, True) or name in skip:
            continue
        counted = pc.value_counts(file.read(columns=[name]).column(0).combine_chunks()).to_pylist()
        counts = {str(c["values"]): c["counts"] for c in counted if c["values"] not in (None, "")}
        if 1 < len(counts) <= MAX_KINDS:
            raise ValueError(kinds_message(source, name, counts, None))


def _example_kind(counts: Mapping[str, int]) -> str:
    return next((k for k in sorted(counts) if "gyr" in k.lower()), max(sorted(counts), key=lambda k: counts[k]))


def kinds_message(source: str, name: str, counts: Mapping[str, int], split: str | None) -> str:
    """The one-line error for the kind column `name` with `counts` rows of each kind; `split`, a command that
    writes one kind's rows (and the lines before the data) to a file of their own, if there is one."""
    kinds = sorted(counts)
    listed = ", ".join(f"{k} {counts[k]:,}{' rows' if j == 0 else ''}" for j, k in enumerate(kinds))
    how = f"e.g. {split}" if split else f"one file per value of {name!r}"
    return (f"{source}: column {name!r} holds rows of {len(kinds)} kinds ({listed}): read as one stream they "
            f"would mix (the rate the sum of theirs, one kind's values in the other's axes). imuavar reads one "
            f"sensor per file; split it first ({how}), or, if the kinds are not sensors, remove the column")


def _split_command(src, layout, field: int, kind: str) -> str | None:
    """An awk command keeping the lines before the data and the rows whose field `field` is `kind`."""
    if src.encoding.lower().replace("_", "-") not in ("utf-8", "utf-8-sig", "ascii", "latin-1"):
        return None
    if layout.delimiter == " ":
        sep = ""
    elif layout.delimiter == "\t":
        sep = "-F'\\t' "
    else:
        sep = f"-F{shlex.quote(layout.delimiter)} "
    value = kind.replace("\\", "\\\\").replace('"', '\\"')
    program = shlex.quote(f'NR<{layout.first_data_line} || ${field}=="{value}"')
    path = Path(src.path)
    out = path.with_name(f"{path.name.split('.')[0]}_{re.sub(r'[^A-Za-z0-9]+', '_', kind)}.csv")
    if src.compression is None:
        return f"awk {sep}{program} {shlex.quote(str(path))} > {shlex.quote(str(out))}"
    cat = _CAT.get(src.compression, "unzip -p" if src.compression == "zip" else None)
    if cat is None:
        return None
    return f"{cat} {shlex.quote(str(path))} | awk {sep}{program} > {shlex.quote(str(out))}"
