"""What `imuavar.characterize` is given, as columns: the samples of a DataFrame, array or zarr store, with
their sampling frequency and units."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import units as _units


def as_columns(data, columns: Sequence[str] | None
                ) -> tuple[Mapping[str, Any], list[np.ndarray], list[str], int]:
    """(attrs, float64 samples of each column, column names, number of samples) of a DataFrame or an array.

    Column by column, so a DataFrame's float64 columns are used in place: `DataFrame.to_numpy` would copy a
    frame of one block per column (as the readers make) into a new (n, k) array, the size of the data again.
    """
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover - pandas is a dependency
        pd = None
    if pd is not None and isinstance(data, pd.DataFrame):
        if columns is not None:
            data = data[list(columns)]
        cols = [str(c) for c in data.columns]
        return dict(data.attrs), [data.iloc[:, j].to_numpy(dtype=np.float64) for j in range(len(cols))], cols, \
            len(data)
    from .data import LazyFrame

    if isinstance(data, LazyFrame):
        cols = list(columns) if columns is not None else list(data.columns)
        missing = [c for c in cols if c not in data.columns]
        if missing:
            raise ValueError(f"{data.path}: no column {', '.join(missing)}; the store has {', '.join(data.columns)}")
        return dict(data.attrs), [data.data[:, data.columns.index(c)] for c in cols], cols, int(data.data.shape[0])
    if isinstance(data, str | bytes | os.PathLike):
        raise TypeError(f"data must be samples (a DataFrame or an array), got the path {data!r}; read it with "
                        "imuavar.data.read_csv or imuavar.data.load first")
    values = np.asarray(data)
    if values.ndim != 2 or not np.issubdtype(values.dtype, np.number):
        raise ValueError(f"data must be a DataFrame or a numeric (n_samples, n_axes) array, got shape "
                         f"{values.shape} of {values.dtype}")
    if columns is None:
        raise ValueError("an array needs columns=, e.g. ('ax', 'ay', 'az', 'gx', 'gy', 'gz')")
    cols = [str(c) for c in columns]
    if len(cols) != values.shape[1]:
        raise ValueError(f"columns has {len(cols)} names but data has {values.shape[1]} columns")
    values = values.astype(np.float64, copy=False)
    return {}, [values[:, j] for j in range(values.shape[1])], cols, values.shape[0]


def rate(fs: float | None, attrs: Mapping[str, Any]) -> float:
    """Sampling frequency (Hz): ``fs``, else the data's ``attrs["fs"]``."""
    from ._validation import check_fs

    if fs is None:
        if "fs" not in attrs:
            raise ValueError("the sampling frequency is unknown: give it with --fs")
        fs = attrs["fs"]
    return check_fs(fs)


def units_of(cols: Sequence[str], units: Mapping[str, str] | None) -> dict[str, str]:
    """Rate unit of each column: the given ``units``, else the default of its name (ax..gz)."""
    from .data import UNITS

    out = {}
    for col in cols:
        unit = (units or {}).get(col, UNITS.get(col))
        if unit is None:
            raise ValueError(f"column {col!r} has no unit: name the columns ax ay az (m/s^2) and gx gy gz (deg/s) "
                             "(--columns) or give their units")
        _units.sensor_kind(unit)
        out[col] = unit
    return out
