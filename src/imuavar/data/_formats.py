"""Parquet (pyarrow), HDF5 (h5py), MATLAB ``.mat`` (v7.3 through h5py, older through scipy.io), NumPy.

Each becomes a set of named 1-D columns, chosen and mapped as a CSV's columns are (`imuavar.data._columns`):
a table's columns (Parquet, a structured array or a compound HDF5 dataset), or the variables of a file
(HDF5 datasets, MATLAB variables, ``.npz`` arrays) where a 1-D variable is a column and an ``(n, 3)`` one
named like ``acc``/``accel``/``gyro`` gives ``ax ay az``/``gx gy gz``; an unnamed ``(n, k)`` array takes its
names from ``--columns``. A variable or attribute ``fs`` (``Fs``, ``sample_rate``, ``rate``) is the stated
rate. An HDF5 dataset's ``units`` (or ``unit``) attribute states its columns' unit, as a bracketed unit in a
CSV column name does (converted to m/s^2 and deg/s; ``--units`` then refused; a unit imuavar does not know refused
unless ``--units`` says what it is). Parquet is read row group by row group into float64 columns.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..timeline import TimeOptions
from . import _columns
from ._common import CHANNELS, assemble, scale_factors
from ._kinds import refuse_parquet_kinds

#: The unit of a date-time (datetime64) time column, and where it comes from, for the jitter statement.
DATED_UNIT = ("ns", "a date-time column, read in ns")
_FS_NAMES = ("fs", "sample_rate", "sampling_rate", "rate", "frequency", "sampling_frequency", "samplerate")
_GROUPS = {"a": ("acc", "accel", "accelerometer", "acceleration", "a", "linear_acceleration", "imu_acc"),
           "g": ("gyr", "gyro", "gyroscope", "omega", "w", "angular_velocity", "imu_gyro", "rate_gyro")}


def _table(source: str, names: list[str], column: Callable[[str], np.ndarray], *, fs, columns, scale,
           time: TimeOptions, stated_fs: tuple[float, str] | None, attrs: dict[str, Any],
           numeric: Mapping[str, bool] | None = None,
           column_units: Mapping[str, tuple[str, str]] | None = None) -> pd.DataFrame:
    try:
        sel = _columns.select(names, columns, time.column, ignore_time=time.ignore, base=time.base, numeric=numeric,
                              source=source)
    except ValueError as exc:  # several time columns: its --ignore-time without --on-gap
        raise ValueError(time.suggest_ignore_time(str(exc))) from None
    factors = scale_factors(scale, tuple(out for _, out, _ in sel.channels))
    channels, stated, notes = _attribute_units(source, sel, column_units or {})
    values = {}
    for name, out, unit_factor in channels:
        col = np.array(column(name), dtype=np.float64)  # our own copy: scaled in place
        if col.ndim != 1:
            raise ValueError(f"{source}: column {name!r} has shape {col.shape}, not one value per sample")
        if factors[out] * unit_factor != 1.0:
            col *= factors[out] * unit_factor
        bad = np.flatnonzero(~np.isfinite(col))
        if bad.size:
            raise ValueError(f"{source}: column {name!r} has {bad.size} non-finite value(s), the first at sample "
                             f"{bad[0]} (nothing is dropped silently)")
        values[out] = col
    lengths = {len(v) for v in values.values()}
    if len(lengths) > 1:
        raise ValueError(f"{source}: the columns have different lengths {sorted(lengths)}")
    stamps, known_unit = None, None
    if sel.time:
        raw_parts = [column(c) for c in sel.time]
        if len(raw_parts) == 1 and np.issubdtype(np.asarray(raw_parts[0]).dtype, np.datetime64):
            if time.unit is not None:
                raise ValueError(f"{source}: --time-unit does not apply: the time column {sel.time[0]!r} holds "
                                 f"date-times, read in ns")
            known_unit = DATED_UNIT
        parts = [_time_values(c) for c in raw_parts]
        stamps = parts[0] if len(parts) == 1 else parts[0].astype(np.int64) * 1_000_000_000 + parts[1].astype(
            np.int64)
    attrs = {"name": Path(source).stem, "sensor": "unknown", "licence": "not stated (user data)", "scale": factors,
             "stated_units": stated, **attrs}
    return assemble(source, values, stamps, time_name=sel.time_name, time=time, fs=fs, stated_fs=stated_fs,
                    scaled=scale is not None, attrs=attrs, warnings=notes, known_unit=known_unit)


def _attribute_units(source: str, sel: _columns.Selection, column_units: Mapping[str, tuple[str, str]]
                     ) -> tuple[list[tuple[str, str, float]], dict[str, list], list[str]]:
    """The selection's channels with the units a file's attributes state (file column -> (where, unit)) applied.

    Returns the channels as (file column, output, unit factor), ``attrs["stated_units"]`` (`Selection.stated_attrs`
    plus the attributes') and the reader's notes (the selection's plus the conversions and unknown units).
    """
    channels, stated, notes = [], sel.stated_attrs(), list(sel.notes)
    converted, unknown = [], []
    for name, out, factor in sel.channels:
        if name in column_units:
            where, text = column_units[name]
            unit = _columns.spelled_unit(text.strip().lower())
            if out in stated and stated[out][1] != unit:
                raise ValueError(f"{source}: {stated[out][0]} states the unit {stated[out][1]!r} and {where} "
                                 f"{unit!r}; which is it?")
            known, factor = _columns.is_known_unit(unit, out[0]), _columns.stated_factor(unit, out[0])
            stated[out] = [where, unit, known]
            if not known:
                unknown.append(f"{name} ({unit!r}, {where})")
            elif factor != 1.0:
                converted.append(f"{out} ({unit}, {where}, x {factor:.6g})")
        channels.append((name, out, factor))
    if converted:
        notes.append(f"units from the file's unit attributes converted to m/s^2 and deg/s: {', '.join(converted)}")
    if unknown:
        notes.append(f"unit(s) in the file's unit attributes not known, read as m/s^2 and deg/s: "
                     f"{', '.join(unknown)}")
    return channels, stated, notes


def _time_values(values: Any) -> np.ndarray:
    arr = np.asarray(values)
    if np.issubdtype(arr.dtype, np.datetime64):
        return arr.astype("datetime64[ns]").astype(np.int64)
    return arr


def _stated(mapping: Mapping[str, Any], where: str) -> tuple[float, str] | None:
    for key, value in mapping.items():
        if str(key).strip().lower() in _FS_NAMES:
            try:
                rate = float(np.ravel(np.asarray(value, dtype=np.float64))[0])
            except (TypeError, ValueError, IndexError):
                continue
            if math.isfinite(rate) and rate > 0:
                return rate, f"{where} {key!r}"
    return None


def read_parquet(path: str | os.PathLike[str], *, fs=None, columns=None, scale=None,
                 time: TimeOptions | None = None) -> pd.DataFrame:
    """A Parquet table (pyarrow), read row group by row group; schema metadata ``fs`` is the stated rate."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    time = time if time is not None else TimeOptions()
    source = str(path)
    try:
        file = pq.ParquetFile(path)
    except (pa.ArrowException, OSError) as exc:
        raise ValueError(f"{source}: not a readable Parquet file ({exc})") from None
    schema = file.schema_arrow
    names = list(schema.names)
    numeric = {f.name: pa.types.is_integer(f.type) or pa.types.is_floating(f.type) or pa.types.is_timestamp(f.type)
               for f in schema}
    meta = {k.decode(): v.decode() for k, v in (schema.metadata or {}).items() if k != b"pandas"}

    def column(name: str) -> np.ndarray:
        if pa.types.is_timestamp(schema.field(name).type):  # datetime64 in the type's own unit (s to ns), UTC
            stamps = file.read(columns=[name]).column(0)
            if stamps.null_count:
                raise ValueError(f"{source}: column {name!r} has {stamps.null_count} null time stamp(s)")
            return stamps.to_numpy()
        out = np.empty(file.metadata.num_rows)
        pos = 0
        for batch in file.iter_batches(columns=[name]):
            arr = batch.column(0)
            if arr.null_count:
                first = int(np.flatnonzero(arr.is_null().to_numpy(zero_copy_only=False))[0])
                raise ValueError(f"{source}: column {name!r} has {arr.null_count} null value(s), the first at "
                                 f"sample {pos + first}")
            out[pos: pos + len(arr)] = arr.to_numpy(zero_copy_only=False)
            pos += len(arr)
        return out

    refuse_parquet_kinds(source, file, names, numeric, {n for n in names if _columns.is_time_name(n)} | {time.column})
    return _table(source, names, column, fs=fs, columns=columns, scale=scale, time=time,
                  stated_fs=_stated(meta, "Parquet metadata"), attrs={"format": "parquet"}, numeric=numeric)


def _variables_to_columns(source: str, variables: Mapping[str, np.ndarray], columns) -> tuple[
        dict[str, np.ndarray], Sequence[str] | Mapping[str, str] | None, dict[str, str]]:
    """Flatten file variables into named 1-D columns (see the module docstring); with each column's variable."""
    out: dict[str, np.ndarray] = {}
    origin: dict[str, str] = {}
    for name, value in variables.items():
        arr = np.asarray(value)
        before = set(out)
        if arr.dtype.names:  # a structured array or compound dataset: its fields are columns
            for field in arr.dtype.names:
                out[field] = np.ravel(arr[field])
        elif not (np.issubdtype(arr.dtype, np.number) or np.issubdtype(arr.dtype, np.datetime64)) or arr.size < 2:
            continue
        elif arr.ndim == 1 or (arr.ndim == 2 and 1 in arr.shape):
            out[name] = np.ravel(arr)
        elif arr.ndim == 2:
            matrix = arr if arr.shape[0] >= arr.shape[1] else arr.T  # samples along the longer side
            group = next((g for g, words in _GROUPS.items() if name.strip().lower() in words), None)
            if group is not None and matrix.shape[1] == 3:
                for j, axis in enumerate("xyz"):
                    out[group + axis] = matrix[:, j]
            elif columns is not None and not isinstance(columns, Mapping) and len(columns) == matrix.shape[1]:
                for j, col in enumerate(columns):
                    out[col] = matrix[:, j]
                columns = None
            else:
                raise ValueError(f"{source}: variable {name!r} is a {matrix.shape[0]} x {matrix.shape[1]} matrix "
                                 f"without column names; pass --columns with its {matrix.shape[1]} names in order")
        origin.update({col: name for col in out if col not in before})
    if not out:
        raise ValueError(f"{source}: no numeric variable with one value per sample (variables: "
                         f"{sorted(variables)})")
    lengths = [len(v) for v in out.values()]
    n = max(set(lengths), key=lengths.count)
    return {k: v for k, v in out.items() if len(v) == n}, columns, origin


def _from_variables(source: str, variables: Mapping[str, Any], kind: str, *, fs, columns, scale,
                    time: TimeOptions, stated: tuple[float, str] | None = None,
                    units: Mapping[str, tuple[str, str]] | None = None) -> pd.DataFrame:
    """`_table` of a file's variables; ``units``: variable -> (where, the unit its attribute states)."""
    stated = stated or _stated({k: v for k, v in variables.items() if np.size(v) == 1}, f"{kind} variable")
    table, columns, origin = _variables_to_columns(source, {k: v for k, v in variables.items() if np.size(v) > 1},
                                                   columns)
    column_units = {col: units[var] for col, var in origin.items() if units and var in units}
    return _table(source, list(table), table.__getitem__, fs=fs, columns=columns, scale=scale, time=time,
                  stated_fs=stated, attrs={"format": kind}, column_units=column_units)


def read_hdf5(path: str | os.PathLike[str], *, fs=None, columns=None, scale=None,
              time: TimeOptions | None = None) -> pd.DataFrame:
    """An HDF5 file (h5py): the datasets of the root group, or of its only group; attribute ``fs`` states a rate."""
    import h5py

    time = time if time is not None else TimeOptions()
    source = str(path)
    try:
        fh = h5py.File(path, "r")
    except OSError as exc:
        raise ValueError(f"{source}: not a readable HDF5 file ({exc})") from None
    with fh:
        group = fh
        while not any(isinstance(v, h5py.Dataset) for v in group.values()):
            subgroups = [v for v in group.values() if isinstance(v, h5py.Group)]
            if len(subgroups) != 1:
                raise ValueError(f"{source}: no datasets in {group.name!r} and {len(subgroups)} groups; imuavar "
                                 f"reads the datasets of one group")
            group = subgroups[0]
        variables = {name: ds[()] for name, ds in group.items() if isinstance(ds, h5py.Dataset)}
        units = {name: unit for name, ds in group.items() if isinstance(ds, h5py.Dataset)
                 for unit in [_unit_attribute(name, ds.attrs)] if unit is not None}
        stated = _stated(dict(group.attrs), "HDF5 attribute") or _stated(dict(fh.attrs), "HDF5 attribute")
    return _from_variables(source, variables, "hdf5", fs=fs, columns=columns, scale=scale, time=time, stated=stated,
                           units=units)


def _unit_attribute(name: str, attrs: Mapping[str, Any]) -> tuple[str, str] | None:
    """(where, unit) from an HDF5 dataset's ``units`` or ``unit`` attribute (any case), or None."""
    for key, value in attrs.items():
        if str(key).strip().lower() in ("units", "unit"):
            value = np.ravel(np.asarray(value))[0] if np.size(value) == 1 else value
            text = value.decode("utf-8", "replace") if isinstance(value, bytes) else value
            if isinstance(text, str) and text.strip():
                return f"HDF5 dataset {name!r} attribute {key!r}", text
    return None


def read_mat(path: str | os.PathLike[str], *, fs=None, columns=None, scale=None,
             time: TimeOptions | None = None) -> pd.DataFrame:
    """A MATLAB ``.mat`` file: v7.3 (HDF5) through h5py, v4-v7 through scipy.io; a struct's fields count as
    variables."""
    time = time if time is not None else TimeOptions()
    source = str(path)
    with open(path, "rb") as fh:
        head = fh.read(512)
    if b"MATLAB 7.3" in head[:128] or head[512 - 8:512].startswith(b"\x89HDF") or _is_hdf5(path):
        import h5py

        with h5py.File(path, "r") as f:
            variables = _h5_variables(f)
    else:
        import scipy.io

        try:
            raw = scipy.io.loadmat(path, simplify_cells=True)
        except (ValueError, NotImplementedError, TypeError) as exc:
            raise ValueError(f"{source}: not a readable MATLAB file ({exc})") from None
        variables = {}
        for name, value in raw.items():
            if name.startswith("__"):
                continue
            if isinstance(value, dict):  # a struct: its fields
                variables.update({k: v for k, v in value.items() if isinstance(v, np.ndarray | int | float)})
            else:
                variables[name] = value
    return _from_variables(source, variables, "mat", fs=fs, columns=columns, scale=scale, time=time)


def _is_hdf5(path) -> bool:
    with open(path, "rb") as fh:
        fh.seek(512)
        return fh.read(8) == b"\x89HDF\r\n\x1a\n"


def _h5_variables(group) -> dict[str, np.ndarray]:
    import h5py

    out = {}
    for name, item in group.items():
        if name.startswith("#"):
            continue
        if isinstance(item, h5py.Group):  # a MATLAB struct
            out.update(_h5_variables(item))
        elif item.dtype.kind in "fiu":
            out[name] = np.asarray(item[()]).T  # MATLAB writes column-major: transpose back to n x k
    return out


def read_numpy(path: str | os.PathLike[str], *, fs=None, columns=None, scale=None,
               time: TimeOptions | None = None) -> pd.DataFrame:
    """``.npy`` (a structured array, or an ``(n, k)`` array with ``--columns``) or ``.npz`` (named arrays)."""
    time = time if time is not None else TimeOptions()
    source = str(path)
    try:
        loaded = np.load(path, mmap_mode=None if str(path).endswith(".npz") else "r", allow_pickle=False)
    except (ValueError, OSError) as exc:
        raise ValueError(f"{source}: not a readable NumPy file ({exc})") from None
    if isinstance(loaded, np.lib.npyio.NpzFile):
        with loaded:
            variables = {k: loaded[k] for k in loaded.files}
        return _from_variables(source, variables, "npz", fs=fs, columns=columns, scale=scale, time=time)
    arr = np.asarray(loaded)
    if arr.dtype.names is None:
        if arr.ndim == 1 and columns is not None and len(columns) == 1:
            arr = arr[:, None]
        if arr.ndim != 2 or columns is None or isinstance(columns, Mapping) or len(columns) != arr.shape[1]:
            width = arr.shape[1] if arr.ndim == 2 else 1
            names = ("time", *CHANNELS) if width == len(CHANNELS) + 1 else CHANNELS
            raise ValueError(f"{source}: an array of shape {arr.shape} has no column names; pass --columns with its "
                             f"{width} names in order (e.g. --columns {','.join(names[:width])}"
                             f"{'' if names[0] == 'time' else ', and --fs'})")
        variables = {name: arr[:, j] for j, name in enumerate(columns)}
        columns = None
    else:
        variables = {name: arr[name] for name in arr.dtype.names}
    return _table(source, list(variables), variables.__getitem__, fs=fs, columns=columns, scale=scale, time=time,
                  stated_fs=None, attrs={"format": "npy"})
