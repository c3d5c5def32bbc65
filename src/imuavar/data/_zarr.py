"""zarr stores of IMU logs: written chunk by chunk, opened lazily as dask arrays.

A store is a zarr (v3) group holding one 1-D float64 array per channel (``ax ay az gx gy gz`` or any
subset, dimension ``time``), chunked along time, and group attributes ``imuavar_format`` (1), ``fs``
(Hz), ``columns`` (their order), ``units`` (per column), ``n_samples``, and whatever else the source
carried (``source``, ``t0_s``, ``warnings``, ``topic``, ``unit_warnings``: the reader's doubts about the units,
which ``imuavar analyze`` repeats in imu.yaml). xarray opens the same store as a Dataset.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

FORMAT_VERSION = 1
#: Target bytes per chunk of one channel: large enough for fast reads, small enough for a bounded working set.
CHUNK_BYTES = 8 * 2**20


@dataclass(frozen=True)
class LazyFrame:
    """An IMU log held in a zarr store, as one lazy (dask) array.

    Attributes
    ----------
    data : dask.array.Array, shape (n, n_columns)
        The samples, float64, chunked along time (axis 0) as the store is; nothing is read until computed.
    columns : tuple of str
        Channel names, in column order.
    attrs : dict
        ``fs`` (Hz), ``units`` (column -> unit), ``source`` and the rest of the store's attributes.
    path : pathlib.Path
        The store.
    """

    data: Any
    columns: tuple[str, ...]
    attrs: Mapping[str, Any] = field(default_factory=dict)
    path: Path | None = None

    @property
    def fs(self) -> float:
        """Sampling frequency in Hz."""
        return float(self.attrs["fs"])

    @property
    def units(self) -> dict[str, str]:
        """Unit of each column."""
        return dict(self.attrs.get("units", {}))

    def __len__(self) -> int:
        return int(self.data.shape[0])

    def __getitem__(self, column: str):
        """One channel as a lazy 1-D array."""
        if column not in self.columns:
            raise KeyError(f"{self.path}: no column {column!r}; the store has {', '.join(self.columns)}")
        return self.data[:, self.columns.index(column)]

    def to_pandas(self):
        """The whole log in memory, in the readers' layout (index ``time_s``; columns, ``attrs`` as stored)."""
        import pandas as pd

        values = self.data.compute()
        t0 = float(self.attrs.get("t0_s", 0.0))
        index = pd.Index(t0 + np.arange(len(self), dtype=np.float64) / self.fs, name="time_s")
        frame = pd.DataFrame(values, index=index, columns=list(self.columns), copy=False)
        frame.attrs.update({k: v for k, v in self.attrs.items() if k not in ("imuavar_format", "columns")})
        frame.attrs["units"] = {"time_s": "s", **self.units}
        return frame


def open_zarr(path: str | os.PathLike) -> LazyFrame:
    """Open an IMU log written by `write_zarr` (or ``imuavar convert``) without reading its samples.

    Parameters
    ----------
    path : str or path-like
        The store's folder (``*.zarr``).

    Returns
    -------
    LazyFrame
        ``data`` a dask array (n, n_columns) chunked as the store; ``attrs`` with ``fs`` in Hz and ``units``.

    Raises
    ------
    ValueError
        If the path is not a zarr store written by imuavar (naming what is missing).

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> from imuavar.data import open_zarr, write_zarr
    >>> store = write_zarr(tempfile.mkdtemp() + "/log.zarr", [np.zeros((1000, 2))], columns=("gx", "gz"),
    ...                    fs=200.0, units={"gx": "deg/s", "gz": "deg/s"})
    >>> log = open_zarr(store)
    >>> len(log), log.fs, log.columns, log["gz"].shape
    (1000, 200.0, ('gx', 'gz'), (1000,))
    """
    import dask.array as da
    import zarr

    path = Path(path)
    if not path.exists():
        raise ValueError(f"{path}: no such zarr store")
    try:
        group = zarr.open_group(str(path), mode="r")
    except Exception as exc:  # zarr raises several types for a folder that is not a store
        raise ValueError(f"{path}: not a zarr store ({type(exc).__name__}: {exc})") from None
    attrs = dict(group.attrs)
    missing = [key for key in ("fs", "columns") if key not in attrs]
    if missing:
        raise ValueError(f"{path}: not an IMU log written by imuavar (no {' or '.join(missing)} attribute); "
                         "write one with: imuavar convert LOG OUT.zarr")
    columns = tuple(attrs["columns"])
    absent = [c for c in columns if c not in group]
    if absent:
        raise ValueError(f"{path}: the store lists columns {', '.join(absent)} but holds no such arrays")
    arrays = [da.from_zarr(group[c]) for c in columns]
    lengths = {a.shape[0] for a in arrays}
    if len(lengths) != 1:
        raise ValueError(f"{path}: its columns differ in length ({sorted(lengths)} samples)")
    data = da.stack(arrays, axis=1) if len(arrays) > 1 else arrays[0][:, None]
    return LazyFrame(data=data, columns=columns, attrs=attrs, path=path)


def write_zarr(path: str | os.PathLike, pieces: Iterable, *, columns: Sequence[str] | None = None,
               fs: float | None = None, units: Mapping[str, str] | None = None, attrs: Mapping[str, Any] | None = None,
               n_samples: int | None = None, chunk: int | None = None, overwrite: bool = False) -> Path:
    """Stream an IMU log into a chunked zarr store, piece by piece, never holding it whole.

    The store is built in a sibling folder and moved into place when complete, so ``path`` is never left
    half-written.

    Parameters
    ----------
    path : str or path-like
        The store to create (a folder, conventionally ``*.zarr``).
    pieces : iterable of ndarray or pandas.DataFrame
        Consecutive pieces of the log, each (k, n_columns) (a 1-D array for one column). For DataFrames,
        ``columns``, ``fs`` and ``units`` default to the first piece's columns and ``attrs``.
    columns : sequence of str, optional
        Channel names, e.g. ``("ax", "ay", "az", "gx", "gy", "gz")``.
    fs : float, optional
        Sampling frequency in Hz (required unless the pieces' attrs carry it).
    units : mapping, optional
        Unit of each column, e.g. ``{"gz": "deg/s"}``.
    attrs : mapping, optional
        More JSON-serialisable attributes to store (``source``, ``t0_s``, ``warnings``, ...).
    n_samples : int, optional
        Expected length; the writer checks it.
    chunk : int, optional
        Samples per chunk (default: 8 MiB of float64 per column, 1,048,576 samples).
    overwrite : bool
        Replace an existing store at ``path``.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        For an existing ``path`` (without ``overwrite``), a piece of the wrong width, non-finite samples
        (naming the sample), a missing ``fs``, or fewer samples than ``n_samples`` said.
    """
    import zarr

    path = Path(path)
    if path.exists() and not overwrite:
        raise ValueError(f"{path}: already exists; choose another output or remove it")
    chunk = int(chunk or CHUNK_BYTES // 8)
    if chunk < 1:
        raise ValueError(f"chunk must be >= 1 sample, got {chunk}")
    partial = path.with_name(f".{path.name}.partial-{os.getpid()}")
    shutil.rmtree(partial, ignore_errors=True)
    meta: dict[str, Any] = {}
    arrays: list = []
    buffer: list[np.ndarray] = []
    buffered = written = 0
    try:
        for piece in pieces:
            values, piece_meta = _values(piece, columns)
            if not arrays:
                meta = _metadata(columns, fs, units, attrs, piece_meta, values.shape[1], path)
                group = zarr.open_group(str(partial), mode="w")
                arrays = [group.create_array(c, shape=(0,), chunks=(chunk,), dtype="f8", dimension_names=["time"])
                          for c in meta["columns"]]
            if values.shape[1] != len(arrays):
                raise ValueError(f"{path}: a piece has {values.shape[1]} columns, the first had {len(arrays)}")
            _check_finite(values, written + buffered, meta["columns"], path)
            buffer.append(values)
            buffered += values.shape[0]
            if buffered >= chunk:
                whole = np.concatenate(buffer)
                cut = (buffered // chunk) * chunk
                _append(arrays, whole[:cut])
                written += cut
                buffer, buffered = [whole[cut:]], buffered - cut
        if not arrays:
            raise ValueError(f"{path}: no samples to write")
        if buffered:
            _append(arrays, np.concatenate(buffer))
            written += buffered
        if n_samples is not None and written != n_samples:
            raise ValueError(f"{path}: expected {n_samples} samples, got {written}")
        group.attrs.update({**meta, "n_samples": written})
        _move_into_place(partial, path, overwrite)
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    return path


def _values(piece, columns) -> tuple[np.ndarray, dict]:
    if hasattr(piece, "to_numpy") and hasattr(piece, "columns"):
        names = [str(c) for c in piece.columns]
        if columns is not None and list(columns) != names:
            piece = piece[list(columns)]
            names = list(columns)
        return np.asarray(piece.to_numpy(dtype=np.float64)), {"columns": names, **dict(piece.attrs)}
    values = np.asarray(piece, dtype=np.float64)
    if values.ndim == 1:
        values = values[:, None]
    if values.ndim != 2:
        raise ValueError(f"a piece must be 1-D or 2-D (samples, columns), got shape {values.shape}")
    return values, {}


def _metadata(columns, fs, units, attrs, piece_meta: dict, width: int, path: Path) -> dict:
    names = list(columns) if columns is not None else piece_meta.get("columns")
    if names is None:
        names = [f"c{i}" for i in range(width)]
    if len(names) != width:
        raise ValueError(f"{path}: {len(names)} column names for pieces of {width} columns")
    rate = fs if fs is not None else piece_meta.get("fs")
    if rate is None:
        raise ValueError(f"{path}: the sampling frequency is unknown; give it (imuavar convert --fs HZ)")
    rate = float(rate)
    if not math.isfinite(rate) or rate <= 0:
        raise ValueError(f"{path}: fs must be a positive sampling frequency in Hz, got {rate}")
    unit_map = dict(units if units is not None else piece_meta.get("units", {}))
    extra = {k: v for k, v in {**piece_meta, **dict(attrs or {})}.items()
             if k not in ("columns", "fs", "units", "n_samples", "imuavar_format")}
    meta = {"imuavar_format": FORMAT_VERSION, "fs": rate, "columns": names,
            "units": {c: str(unit_map[c]) for c in names if c in unit_map}, **_jsonable(extra)}
    return meta


def _jsonable(attrs: Mapping[str, Any]) -> dict:
    """The attributes JSON can hold; others (a reader's timing analysis object, say) as their text."""
    out = {}
    for key, value in attrs.items():
        try:
            json.dumps(value)
            out[str(key)] = value
        except TypeError:
            out[str(key)] = str(value)
    return out


def _check_finite(values: np.ndarray, start: int, columns: Sequence[str], path: Path) -> None:
    bad = ~np.isfinite(values)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise ValueError(f"{path}: sample {start + int(row)} of column {columns[col]} is {values[row, col]}; "
                         "the store would hold a non-finite value")


def _append(arrays: list, block: np.ndarray) -> None:
    for j, array in enumerate(arrays):
        array.append(np.ascontiguousarray(block[:, j]))


def _move_into_place(partial: Path, path: Path, overwrite: bool) -> None:
    if path.exists():
        if not overwrite:
            raise ValueError(f"{path}: appeared while writing; not replaced")
        old = path.with_name(f".{path.name}.old-{os.getpid()}")
        os.replace(path, old)
        os.replace(partial, path)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(partial, path)
