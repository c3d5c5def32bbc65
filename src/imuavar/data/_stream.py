"""Logs larger than memory into zarr stores: CSV streamed chunk by chunk, other formats read whole first.

`convert_to_zarr` is ``imuavar convert LOG OUT.zarr``. A CSV log (also compressed) goes through the CSV
reader's own steps (`imuavar.data._csv`: layout scan, column choice, unit factors, ``--scale``, row checks
with line numbers) in two passes: the first reads only the time column, for the timing analysis of
`imuavar.timeline` (8 bytes per row: the one part held whole); the second reads the channels chunk by
chunk into the store (`imuavar.data.write_zarr`). Other formats (bags, Parquet, HDF5, MATLAB, NumPy) have
no block reader here: they are read whole by `imuavar.data.read`, then written in pieces.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np

from ..timeline import TimeOptions, regularize
from . import _csv
from ._common import raw_count_warning, scale_factors, timing, unit_factors
from ._read import detect_format

#: Formats `convert_to_zarr` streams; the others are read whole first.
STREAMED = ("csv",)
_PIECE = 2**20


def convert_to_zarr(path: str | os.PathLike[str], out: str | os.PathLike[str], *, fs: float | None = None,
                    columns: Sequence[str] | Mapping[str, str] | None = None,
                    scale: str | Mapping[str, float] | None = None, units: Mapping[str, str] | None = None,
                    time: TimeOptions | None = None, delimiter: str | None = None, decimal: str = ".",
                    topic: str | None = None, overwrite: bool = False, chunk: int | None = None) -> tuple[Path, dict]:
    """Write an IMU log into a chunked zarr store for `imuavar.data.open_zarr` (``imuavar convert``).

    Parameters
    ----------
    path : path-like
        The log: a CSV file is streamed (never held whole; its time column is, 8 bytes per row); any other
        format `imuavar.data.read` takes is read whole, then written.
    out : path-like
        The store to create (a folder, e.g. ``long.zarr``); written beside it and moved into place whole.
    fs, columns, scale, time, delimiter, decimal, topic
        As for `imuavar.data.read` (``--fs``, ``--columns``, ``--scale``, the time flags, ``--delimiter``,
        ``--decimal-comma``, ``--topic``).
    units : mapping of str to str, optional
        ``--units``: sensor group (``"gyro"``, ``"accel"``) -> the unit the log's values are in; refused for a
        unit the log states itself, as ``imuavar analyze`` refuses it (`imuavar.data._common.unit_factors`).
    overwrite : bool
        ``--force``: replace an existing store.
    chunk : int, optional
        Samples per zarr chunk (default `imuavar.data._zarr.CHUNK_BYTES` of float64).

    Returns
    -------
    store : pathlib.Path
        ``out``.
    info : dict
        ``n_samples``, ``fs`` (Hz), ``columns``, ``streamed`` (bool) and ``warnings`` (list of str).

    Raises
    ------
    ValueError
        As `imuavar.data.read` (naming the file and line), and for a streamed log with gaps unless
        ``--on-gap error`` reports them: segments and interpolation need the log in memory; ``--units`` for a
        unit the log states, or a stated unit imuavar does not know without ``--units``.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from imuavar.data import open_zarr
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "log.csv").write_text("time,gz\\n" + "".join(f"{i / 100},{(-1) ** i * 0.1}\\n" for i in range(500)))
    >>> store, info = convert_to_zarr(d / "log.csv", d / "log.zarr")
    >>> info["n_samples"], round(info["fs"], 6), info["streamed"], open_zarr(store).columns
    (500, 100.0, True, ('gz',))
    """
    from ._zarr import write_zarr

    time = time if time is not None else TimeOptions()
    kind = detect_format(path)
    if kind not in STREAMED:
        from ._read import read

        frame = read(path, fs=fs, columns=columns, scale=scale, time=time, topic=topic if kind == "bag" else None,
                     delimiter=delimiter, decimal=decimal)
        for c, factor in unit_factors(str(path), frame.attrs.get("stated_units", {}), frame.columns,
                                      units or {}).items():
            frame[c] = frame[c] * factor
        if len(frame.attrs.get("segments", ())) > 1:
            raise ValueError(f"{path}: --on-gap segments keeps gaps that a zarr store cannot hold; convert with "
                             "--on-gap interpolate --max-gap N, or analyse the log directly")
        meta = {k: frame.attrs[k] for k in ("source", "topic", "fs_source", "time_column", "warnings",
                                            "unit_warnings") if k in frame.attrs}
        values = frame.to_numpy(dtype=np.float64)
        pieces = (values[i: i + _PIECE] for i in range(0, len(values), _PIECE))
        units = {c: u for c, u in frame.attrs["units"].items() if c in frame.columns}
        store = write_zarr(out, pieces, columns=tuple(frame.columns), fs=frame.attrs["fs"], units=units,
                           attrs=meta, n_samples=len(values), overwrite=overwrite, chunk=chunk)
        return store, {"n_samples": len(values), "fs": float(frame.attrs["fs"]), "columns": tuple(frame.columns),
                       "streamed": False, "warnings": list(meta.get("warnings", []))}
    pieces, meta = _csv_pieces(path, fs=fs, columns=columns, scale=scale, units=units or {}, time=time,
                               delimiter=delimiter, decimal=decimal)
    counted = _Counted(pieces)
    store = write_zarr(out, counted, columns=meta["columns"], fs=meta["fs"], units=meta["units"],
                       attrs={k: meta[k] for k in ("source", "fs_source", "time_column", "warnings", "unit_warnings",
                                                   "time_origin") if k in meta},
                       n_samples=meta["n_samples"], overwrite=overwrite, chunk=chunk)
    return store, {"n_samples": counted.n, "fs": meta["fs"], "columns": meta["columns"], "streamed": True,
                   "warnings": list(meta["warnings"])}


class _Counted:
    """An iterator of pieces that counts their rows."""

    def __init__(self, pieces: Iterator[np.ndarray]) -> None:
        self.pieces, self.n = pieces, 0

    def __iter__(self):
        for piece in self.pieces:
            self.n += piece.shape[0]
            yield piece


def _csv_pieces(path, *, fs, columns, scale, units, time: TimeOptions, delimiter, decimal
                ) -> tuple[Iterator[np.ndarray], dict]:
    """The channels of a CSV log in (k, n_channels) float64 pieces, and the store's metadata (known up front)."""
    from . import UNITS

    src, layout, names, sel, dated = _csv.prepare(path, columns, time, delimiter, decimal)
    factors = scale_factors(scale, tuple(out for _, out, _ in sel.channels))
    for c, factor in unit_factors(str(src.path), sel.stated_attrs(), factors, units).items():
        factors[c] *= factor  # --units, applied chunk by chunk with --scale
    channels = _csv.channel_factors(sel, factors)
    warnings, header_fs, _ = _csv.file_attrs(src, layout, sel, factors)
    stamps = None
    n = None
    origin: list = []
    if sel.time and not time.ignore:
        stamps = _csv._stamps(_csv._read_columns(src, layout, names, list(sel.time), decimal, dated=dated,
                                                 origin=origin), sel.time)
        n = int(stamps.size)
    rows = n if n is not None else _csv._row_bound(src, layout)
    tl, found = timing(str(src.path), stamps, rows, time_name=sel.time_name, time=time, fs=fs, stated_fs=header_fs,
                       first_line=layout.first_data_line, warnings=warnings, own_stamps=True,
                       known_unit=_csv.DATED_UNIT if dated else None)
    del stamps
    if tl.gaps:
        if time.on_gap == "error":
            regularize({}, tl, time, str(src.path))  # raises the reader's GapError, naming the first gap
        raise ValueError(f"{src.path}: {len(tl.gaps)} gap(s) in the time stamps; imuavar convert streams gap-free "
                         f"logs only (--on-gap {time.on_gap} needs the log in memory): analyse it directly with "
                         f"imuavar analyze {src.path} {time.gap_flags()}, or pass --ignore-time --fs "
                         f"{tl.fs_line:.6g} in place of {time.gap_flags()} (the samples taken as evenly spaced)")
    order = [(file_name, out, factor) for c in UNITS for file_name, out, factor in channels if out == c]
    meta = {"columns": tuple(out for _, out, _ in order), "fs": float(tl.fs),
            "units": {o: UNITS[o] for _, o, _ in order},
            "source": str(src.path), "fs_source": tl.fs_source, "time_column": None if time.ignore else sel.time_name,
            "warnings": found, "unit_warnings": list(tl.unit_doubts), "n_samples": n}
    if origin:
        meta["time_origin"] = origin[0].isoformat()  # a date-time column: the first stamp
    return _channel_pieces(src, layout, names, order, decimal, scale is not None, meta), meta


def _channel_pieces(src, layout, names: list[str], order, decimal: str, scaled: bool, meta: dict
                    ) -> Iterator[np.ndarray]:
    """The channels chunk by chunk, in m/s^2 and deg/s. Rows with missing or bad values are noted as the
    reader notes them and reported together at the end (an exception there discards the partial store)."""
    use = sorted({names.index(file_name) for file_name, _, _ in order})
    take = [names.index(file_name) for file_name, _, _ in order]
    factors = np.array([factor for _, _, factor in order])
    problems = _csv.Problems()
    rows = held = 0  # data rows so far (up to the last non-blank one); all-NaN rows after it (blank lines?)
    for chunk in _csv.iter_chunks(src, layout, names, use, decimal, src.encoding, problems):
        block = np.column_stack([chunk[i].to_numpy(dtype=np.float64) for i in take])
        block *= factors
        if rows == 0 and held == 0 and not scaled:
            warning = raw_count_warning({o: block[:, j] for j, (_, o, _) in enumerate(order)})
            if warning:  # a doubt about the units, too: imu.yaml's # UNITS? line (`imuavar.characterize`)
                meta["unit_warnings"].append(f"{src.path}: {warning} (judged on its first {len(block):,} rows)")
                meta["warnings"].append(meta["unit_warnings"][-1])
        blank = np.isnan(block).all(axis=1)
        first = layout.first_data_line + rows + held  # the file line of the chunk's first row
        blank[: max(0, problems.last_text - first + 1)] = False  # rows up to a line of text are no blank lines
        keep = len(block) - (len(block) if blank.all() else int(np.argmin(blank[::-1])))
        if keep:
            rows += held + keep
            held = 0
            if problems:  # this log will be refused (check_problems): keep the writer going to list every row
                block[~np.isfinite(block)] = 0.0
            yield block[:keep]
        held += len(block) - keep
    _csv.check_problems(src, layout, problems, rows)
    if meta["n_samples"] is not None and rows != meta["n_samples"]:
        raise ValueError(f"{src.path}: {rows} data rows on the second pass, {meta['n_samples']} on the first "
                         "(was the file changed while converting?)")


__all__ = ["STREAMED", "convert_to_zarr"]
