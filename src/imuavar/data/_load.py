"""`load`, `fetch`, `fetch_all`, `available`: registered data sets as DataFrames in physical units."""

from __future__ import annotations

import hashlib
import importlib
import json
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ._common import (
    ACCEL_UNIT,
    CHANNELS,
    GYRO_UNIT,
    STANDARD_GRAVITY,
    ChecksumError,
    DataUnavailableError,
    make_frame,
    scale_factors,
    scale_from_sensitivity,
)
from ._csv import read_csv
from ._registry import DataSet, download_dir, fetch_file, get, locate, registry, verify

#: Bumped when the cache layout of generated data sets changes.
SIM_CACHE_VERSION = 2  # 2: stored column-major (read back without a copy)


@dataclass(frozen=True)
class DataSetStatus:
    """Whether a registered data set is on disk.

    Attributes
    ----------
    name : str
        Registry name.
    kind : str
        ``"download"`` or ``"generated"``.
    path : Path or None
        The local file that `load` would use (for a generated set, the cache of its default length and
        seed), or None.
    status : str
        ``"verified"`` (sha256 matches), ``"checksum mismatch"``, ``"missing"``, ``"cached"`` or
        ``"not generated"``.
    """

    name: str
    kind: str
    path: Path | None
    status: str

    @property
    def found(self) -> bool:
        """True when `load` can use a local copy without downloading or generating."""
        return self.status in ("verified", "cached")


def load(name: str, *, n_samples: int | None = None, seed: int | None = None, quantize: bool = False,
         scale: str | dict[str, float] | None = None, g: float = STANDARD_GRAVITY,
         download: bool = True) -> pd.DataFrame:
    """A registered data set as a DataFrame: accelerometers in m/s^2, gyros in deg/s.

    Files are looked for in ``$IMUAVAR_DATA_DIR/<folder>/``, ``<repo>/data/raw/<folder>/``,
    ``<repo>/../shared/data/<folder>/`` and ``<p>/shared/data/<folder>/`` for each parent ``p`` of the
    current directory, in that order, else downloaded from the registry's pinned URL into
    ``<repo>/data/raw/<folder>/``. Every file's sha256 is checked before use, wherever it was found.

    Parameters
    ----------
    name : str
        ``"mpu6050-static"``, ``"mpu6050-static-short"``, ``"adis16405"`` or ``"mpu9250-sim"`` (see
        `available`).
    n_samples, seed : int, optional
        Length and seed of a generated set (``mpu9250-sim``; default 3,240,000 samples, i.e. 9 h at
        100 Hz, and seed 0). The series is cached in ``data/raw/mpu9250-sim/``, keyed on the arguments and on
        a hash of the simulator's models and source, so a changed simulator rebuilds it.
    quantize : bool, optional
        For ``mpu9250-sim``: round to 16-bit counts (`imuavar.simulate.mpu9250`).
    scale : str or mapping, optional
        For raw-count sets (MPU-6050): factors from counts to m/s^2 and deg/s, ``{"accel": ..., "gyro": ...}``,
        or a preset name, the convention of `read_csv` (`imuavar.data.SCALE_PRESETS`). Default from the
        registry's sensitivities: 16384 LSB/g and 131 LSB/(deg/s), the chip's power-on full-scale ranges of
        ±2 g and ±250 deg/s.
    g : float, optional
        m/s^2 per g used to convert accelerometer data given in g or in counts per g (default 9.80665).
    download : bool, optional
        Allow a download when no local copy exists (default True).

    Returns
    -------
    pandas.DataFrame
        Index ``time_s`` (s, ``k / fs``); columns ``ax ay az`` (m/s^2) and ``gx gy gz`` (deg/s), float64.
        ``attrs``: ``name``, ``fs`` (Hz), ``sensor``, ``source`` (``repository@commit``, or the generator
        call), ``licence``, ``copyright``, ``units`` (per column), ``file`` and ``sha256`` (the file used),
        ``url``, ``scale`` (the factor applied to each raw column), ``units_note`` (how the units were
        established, e.g. inferred for the ADIS16405).

    Raises
    ------
    ValueError
        Unknown name, or an argument that does not apply to this data set.
    ChecksumError
        A file's sha256 differs from the registry's (the file is not used).
    DataUnavailableError
        No local copy and no download possible; the message names the file, the URL and
        ``IMUAVAR_DATA_DIR``.
    """
    ds = get(name)
    if not (math.isfinite(g) and g > 0):
        raise ValueError(f"g must be a positive number of m/s^2, got {g!r}")
    if ds.kind == "generated":
        if scale is not None:
            raise ValueError(f"{name!r} is generated in physical units; --scale does not apply")
        return _load_generated(ds, n_samples, seed, quantize)
    if n_samples is not None or seed is not None or quantize:
        raise ValueError(f"n_samples, seed and quantize apply to generated data sets only, not {name!r}")
    path = fetch_file(ds, download=download)
    if ds.format == "mpu6050-csv":
        return _load_mpu6050(ds, path, scale, g)
    if scale is not None:
        raise ValueError(f"{name!r} is not stored in raw counts; --scale does not apply")
    if ds.format == "imudata-rda":
        return _load_imudata_rda(ds, path, g)
    raise ValueError(f"data set {name!r} has unknown format {ds.format!r}")


def fetch(name: str, *, download: bool = True) -> Path:
    """Make a registered data set available locally and return its verified file.

    A file already found (see `load`) is only verified, not copied; a missing one is downloaded into
    ``data/raw/<folder>/``. A generated set is built at its default length and seed and cached.

    Returns
    -------
    Path
        The local file.
    """
    ds = get(name)
    if ds.kind == "generated":
        return _generated_cache(ds, ds.n_samples, int(ds.seed or 0), False, build=True)[0]
    return fetch_file(ds, download=download)


def fetch_all(*, download: bool = True) -> dict[str, Path]:
    """`fetch` every registered data set (``make data``); returns name -> local file."""
    return {name: fetch(name, download=download) for name in registry()}


def available() -> list[DataSetStatus]:
    """Every registered data set and whether a verified local copy exists (no download, no generation)."""
    out = []
    for name, ds in registry().items():
        if ds.kind == "generated":
            path = _generated_cache(ds, ds.n_samples, int(ds.seed or 0), False, build=False)[0]
            out.append(DataSetStatus(name, ds.kind, path if path.is_file() else None,
                                     "cached" if path.is_file() else "not generated"))
            continue
        path = locate(ds)
        if path is None:
            out.append(DataSetStatus(name, ds.kind, None, "missing"))
            continue
        try:
            verify(ds, path)
            out.append(DataSetStatus(name, ds.kind, path, "verified"))
        except ChecksumError:
            out.append(DataSetStatus(name, ds.kind, path, "checksum mismatch"))
    return out


def _base_attrs(ds: DataSet, path: Path) -> dict[str, Any]:
    return {"name": ds.name, "sensor": ds.sensor, "source": ds.source, "licence": ds.licence,
            "copyright": ds.copyright, "description": ds.description, "url": ds.url,
            "file": str(path), "sha256": ds.sha256, "units_note": ds.units_note}


def _load_mpu6050(ds: DataSet, path: Path, scale: str | dict[str, float] | None, g: float) -> pd.DataFrame:
    if scale is None:
        scale = scale_from_sensitivity(float(ds.scale["accel_lsb_per_g"]), float(ds.scale["gyro_lsb_per_dps"]), g)
    factors = scale_factors(scale, CHANNELS)
    df = read_csv(path, columns=dict(ds.columns), scale=factors)
    _check_shape(ds, path, df)
    if not math.isclose(df.attrs["fs"], ds.fs, rel_tol=1e-9):
        raise ValueError(f"{path}: header gives fs = {df.attrs['fs']} Hz, the registry {ds.fs} Hz")
    timeline = df.attrs["timeline"]
    df.attrs.clear()
    df.attrs.update(_base_attrs(ds, path), fs=ds.fs, scale=factors, timeline=timeline, warnings=[],
                    segments=((0, len(df)),),
                    units={"time_s": "s", **{c: ACCEL_UNIT if c[0] == "a" else GYRO_UNIT for c in df.columns}},
                    raw_units={c: "LSB" for c in df.columns},
                    sensitivity={"accel_lsb_per_g": g / factors["ax"], "gyro_lsb_per_dps": 1.0 / factors["gx"],
                                 "g": g})
    return df


def _check_shape(ds: DataSet, path: Path, df: pd.DataFrame) -> None:
    if len(df) != ds.n_samples:
        raise ValueError(f"{path}: {len(df)} samples, the registry says {ds.n_samples}")


@dataclass(frozen=True)
class _RMatrix:
    values: np.ndarray
    columns: tuple[str, ...]
    r_attrs: dict[str, Any]


def _r_matrix(value: Any, attrs: Any) -> _RMatrix:
    """rdata constructor for R matrices (class ``imu`` or ``matrix``), whatever container rdata built."""
    names = None
    dims = getattr(value, "dims", None)
    if dims is not None and len(dims) == 2 and dims[1] in getattr(value, "coords", {}):
        names = [str(x) for x in np.asarray(value.coords[dims[1]].values)]
    elif attrs and attrs.get("dimnames") is not None and attrs["dimnames"][-1] is not None:
        names = [str(x) for x in np.asarray(attrs["dimnames"][-1])]
    arr = np.asarray(getattr(value, "values", value), dtype=np.float64)
    if arr.ndim != 2:
        raise ValueError(f"expected a 2-D R matrix, got shape {arr.shape}")
    return _RMatrix(arr, tuple(names) if names else (), dict(attrs or {}))


def _load_imudata_rda(ds: DataSet, path: Path, g: float) -> pd.DataFrame:
    import rdata

    constructors = {**rdata.conversion.DEFAULT_CLASS_MAP, "imu": _r_matrix, "matrix": _r_matrix}
    with warnings.catch_warnings():
        # rdata warns about R classes it has no constructor for; the ones we read are handled above.
        warnings.simplefilter("ignore", UserWarning)
        objects = rdata.conversion.convert(rdata.parser.parse_file(path), constructors)
    if ds.rda_object not in objects:
        raise ValueError(f"{path}: no R object {ds.rda_object!r}; objects present: {sorted(objects)}")
    obj = objects[ds.rda_object]
    if not isinstance(obj, _RMatrix):
        obj = _r_matrix(obj, {})
    missing = [c for c in ds.columns if c not in obj.columns]
    if missing:
        raise ValueError(f"{path}: column(s) {missing} not in {ds.rda_object!r}; columns present: "
                         f"{list(obj.columns)}")
    freq = obj.r_attrs.get("freq")
    if freq is not None and float(np.ravel(freq)[0]) != ds.fs:
        raise ValueError(f"{path}: attribute freq = {float(np.ravel(freq)[0])} Hz, the registry {ds.fs} Hz")
    out_names = tuple(ds.columns[c] for c in ds.columns)
    take = [obj.columns.index(c) for c in ds.columns]
    factors = np.array([_rda_factor(ds, n, g) for n in out_names])
    values = obj.values[:, take] * factors[None, :]
    if not np.isfinite(values).all():
        rows = np.flatnonzero(~np.isfinite(values).all(axis=1))
        raise ValueError(f"{path}: {rows.size} non-finite row(s), first at sample index {rows[0]}")
    attrs = _base_attrs(ds, path)
    attrs.update(scale=dict(zip(out_names, map(float, factors), strict=True)),
                 raw_units={n: ds.raw_units["accel" if n[0] == "a" else "gyro"] for n in out_names},
                 r_class=[str(c) for c in np.ravel(obj.r_attrs.get("class", []))],
                 r_columns=dict(ds.columns), g=g)
    df = make_frame(values, out_names, ds.fs, attrs)
    _check_shape(ds, path, df)
    return df


def _rda_factor(ds: DataSet, name: str, g: float) -> float:
    raw = ds.raw_units["accel" if name[0] == "a" else "gyro"]
    factors = {"g": g, ACCEL_UNIT: 1.0} if name[0] == "a" else {GYRO_UNIT: 1.0, "rad/s": 180.0 / math.pi}
    if raw not in factors:
        raise ValueError(f"data set {ds.name!r}: cannot convert {name} from {raw!r}")
    return factors[raw]


def _simulator(ds: DataSet) -> Any:
    module, _, func = str(ds.generator).rpartition(".")
    return importlib.import_module(module), func


def _generated_cache(ds: DataSet, n_samples: int, seed: int, quantize: bool, *,
                     build: bool) -> tuple[Path, pd.DataFrame | None]:
    """The cache file of a generated set (and, with `build`, the DataFrame, generating it if needed)."""
    module, func = _simulator(ds)
    generate = getattr(module, func)
    # The models do not depend on n_samples, so a 2-sample call gives their repr cheaply.
    probe = generate(2, ds.fs, seed, quantize=quantize)
    source = Path(module.__file__).read_bytes() if getattr(module, "__file__", None) else b""
    key_src = json.dumps({"cache_version": SIM_CACHE_VERSION, "generator": ds.generator, "n_samples": n_samples,
                          "fs": ds.fs, "seed": seed, "quantize": quantize, "numpy": np.__version__,
                          "models": repr(probe.models), "units": repr(probe.units),
                          "source_sha256": hashlib.sha256(source).hexdigest()}, sort_keys=True)
    key = hashlib.sha256(key_src.encode()).hexdigest()[:16]
    stem = f"{ds.name}_n{n_samples}_seed{seed}{'_q' if quantize else ''}"
    path = download_dir(ds) / f"{stem}_{key}.npy"
    if not build:
        return path, None
    if path.is_file():
        data = np.load(path, mmap_mode="c")  # mapped, not read: the axes' passes page it in (writable, privately)
        if data.shape != (n_samples, len(probe.columns)):
            raise ValueError(f"{path}: cached array has shape {data.shape}, expected ({n_samples}, "
                             f"{len(probe.columns)}); delete it")
    else:
        sim = generate(n_samples, ds.fs, seed, quantize=quantize)
        data = sim.data
        _write_cache(path, data, key_src, stem)
    return path, _sim_frame(ds, probe, data, path, n_samples, seed, quantize, key)


def _write_cache(path: Path, data: np.ndarray, key_src: str, stem: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    for old in path.parent.glob(f"{stem}_*.npy"):
        if old != path:  # a cache of the same call from an older simulator
            old.unlink(missing_ok=True)
            old.with_suffix(".json").unlink(missing_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with tmp.open("wb") as fh:
        np.save(fh, np.asfortranarray(data))  # read back column-major, as `make_frame` lays the frame out
    os.replace(tmp, path)
    path.with_suffix(".json").write_text(key_src + "\n", encoding="utf-8")


def _sim_frame(ds: DataSet, probe: Any, data: np.ndarray, path: Path, n_samples: int, seed: int,
               quantize: bool, key: str) -> pd.DataFrame:
    columns = tuple(probe.columns)
    if set(columns) != set(CHANNELS):
        raise ValueError(f"{ds.generator} returned columns {columns}, expected {CHANNELS}")
    for c in columns:
        want = ACCEL_UNIT if c[0] == "a" else GYRO_UNIT
        if probe.units[c] != want:
            raise ValueError(f"{ds.generator} gives {c} in {probe.units[c]!r}; load expects {want!r}")
    attrs = {"name": ds.name, "sensor": ds.sensor,
             "source": f"{ds.generator}(n_samples={n_samples}, fs={ds.fs}, seed={seed}, quantize={quantize})",
             "licence": ds.licence, "copyright": ds.copyright, "description": probe.description,
             "file": str(path), "cache_key": key, "seed": seed, "n_samples": n_samples, "quantized": quantize,
             "models": {c: repr(probe.models[c]) for c in columns}, "units_note": ds.units_note,
             "scale": {c: 1.0 for c in columns}}
    return make_frame(data, columns, ds.fs, attrs)


def _load_generated(ds: DataSet, n_samples: int | None, seed: int | None, quantize: bool) -> pd.DataFrame:
    n = ds.n_samples if n_samples is None else n_samples
    s = int(ds.seed or 0) if seed is None else seed
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
        raise ValueError(f"n_samples must be an integer >= 2, got {n_samples!r}")
    if isinstance(s, bool) or not isinstance(s, int | np.integer):
        raise ValueError(f"seed must be an integer, got {seed!r}")
    frame = _generated_cache(ds, int(n), int(s), bool(quantize), build=True)[1]
    assert frame is not None
    return frame


__all__ = ["DataSetStatus", "DataUnavailableError", "available", "fetch", "fetch_all", "load"]
