"""Tests of imuavar.data: the registry, verified local lookup and download, loaders, and read_csv.

Real-data tests use local copies only (``$IMUAVAR_DATA_DIR``, ``data/raw/`` or ``../shared/data/`` beside the
repository); without one they skip. No test touches the network: downloads are monkeypatched.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import requests

import imuavar.data as data
from imuavar.data import (
    ChecksumError,
    DataUnavailableError,
    _registry,
    load,
)

G = 9.80665
REAL = ("mpu6050-static", "mpu6050-static-short", "adis16405")
EXPECTED_ROWS = {"mpu6050-static": 44_930, "mpu6050-static-short": 9_986, "adis16405": 1_000_000}
ATTR_KEYS = {"name", "fs", "sensor", "source", "licence", "units", "file", "sha256", "scale", "url"}


@functools.cache
def _load_real(name: str) -> pd.DataFrame:
    """Each real data set is read once per session (the ADIS16405 takes about a second); callers do not mutate."""
    return load(name, download=False)


def _local_or_skip(name: str) -> Path:
    ds = _registry.get(name)
    path = _registry.locate(ds)
    if path is None:
        pytest.skip(f"no local copy of {ds.file} (looked in {_registry.search_paths(ds)}); tests do not "
                    f"download (run `make data` with network, or set IMUAVAR_DATA_DIR)")
    return path


@pytest.fixture
def short_src():
    """The real local copy of mpu6050-static-short (requested before `fake_repo` hides it)."""
    return _local_or_skip("mpu6050-static-short")


@pytest.fixture
def fake_repo(tmp_path, monkeypatch):
    """A repository root in tmp_path (registry copied) so lookups, downloads and caches stay in tmp_path."""
    root = tmp_path / "clone" / "repo"
    (root / "data").mkdir(parents=True)
    real_root = _registry.repo_root()
    assert real_root is not None
    shutil.copy(real_root / "data" / "registry.json", root / "data" / "registry.json")
    monkeypatch.setattr(_registry, "repo_root", lambda: root)
    monkeypatch.delenv(data.DATA_DIR_ENV, raising=False)
    (root / "notebooks").mkdir()
    monkeypatch.chdir(root / "notebooks")
    return root


def _no_network(monkeypatch):
    def refuse(url, **kwargs):
        raise requests.exceptions.ConnectionError(f"network disabled in tests: {url}")

    import pooch

    monkeypatch.setattr(pooch, "retrieve", refuse)


# ------------------------------------------------------------------------------------------- registry
def test_registry_entries_are_complete_and_pinned():
    reg = data.registry()
    assert set(reg) == {"mpu6050-static", "mpu6050-static-short", "adis16405", "mpu9250-sim"}
    for name in REAL:
        ds = reg[name]
        assert ds.kind == "download" and ds.fs == 100.0
        assert len(ds.upstream.commit) == 40 and len(ds.sha256) == 64
        # The raw URL is the pinned commit's path with spaces as %20 (PROVENANCE.md's form).
        assert ds.url == f"{ds.upstream.repository}/raw/{ds.upstream.commit}/{ds.upstream.path.replace(' ', '%20')}"
        assert set(ds.columns.values()) == set(data.CHANNELS)
        assert ds.licence and ds.sensor and ds.folder and ds.size > 0
    assert reg["mpu9250-sim"].kind == "generated" and reg["mpu9250-sim"].n_samples == 3_240_000


@pytest.mark.parametrize("name", REAL)
def test_local_copy_has_registered_size_and_hash(name):
    path = _local_or_skip(name)
    ds = _registry.get(name)
    assert path.stat().st_size == ds.size
    assert data.sha256_of(path) == ds.sha256


def test_unknown_name_lists_known_ones():
    with pytest.raises(ValueError, match="unknown data set 'nope'.*adis16405"):
        load("nope")


# ------------------------------------------------------------------------------------------ real data
# Accelerometer magnitude at rest, |mean(a)| / g. MPU-6050 (PS-MPU-6000A-00 rev 3.4, accelerometer table):
# sensitivity tolerance +-3 %, zero-g offsets +-50 mg (x, y) and +-80 mg (z); worst case
# 1 +- (0.03 + sqrt(0.05^2 + 0.05^2 + 0.08^2)) = 1 +- 0.137. ADIS16405 (factory calibrated): +-10 %, far
# wider than its bias/scale errors and far narrower than any unit mistake (g vs m/s^2 is x9.8, mg x1000).
ACCEL_BAND = {"mpu6050-static": (0.863, 1.137), "mpu6050-static-short": (0.863, 1.137),
              "adis16405": (0.9, 1.1)}
# Gyro bias bound at rest: the MPU-6050's zero-rate output tolerance, +-20 deg/s (same datasheet); the
# ADIS16405 is a higher grade and must satisfy it a fortiori.
GYRO_BIAS_MAX = 20.0


@pytest.mark.parametrize("name", REAL)
def test_real_data_shape_units_and_attrs(name):
    _local_or_skip(name)
    df = _load_real(name)
    ds = _registry.get(name)
    assert df.shape == (EXPECTED_ROWS[name], 6)
    assert list(df.columns) == list(data.CHANNELS)
    assert df.index.name == "time_s"
    assert df.attrs["fs"] == 100.0
    np.testing.assert_allclose(np.diff(df.index.to_numpy()), 0.01, rtol=1e-9)
    assert all(df.dtypes == np.float64) and np.isfinite(df.to_numpy()).all()
    assert ATTR_KEYS <= set(df.attrs)
    assert df.attrs["source"] == f"{ds.upstream.repository}@{ds.upstream.commit}"
    assert df.attrs["licence"] == ds.licence and df.attrs["name"] == name
    assert df.attrs["units"] == {"time_s": "s", **{c: ("m/s^2" if c[0] == "a" else "deg/s") for c in data.CHANNELS}}

    a_mean = df[["ax", "ay", "az"]].to_numpy().mean(axis=0)
    g_mean = df[["gx", "gy", "gz"]].to_numpy().mean(axis=0)
    ratio = float(np.linalg.norm(a_mean)) / G
    print(f"{name}: mean accel {a_mean} m/s^2, |mean a| = {ratio:.4f} g; mean gyro {g_mean} deg/s")
    lo, hi = ACCEL_BAND[name]
    assert lo <= ratio <= hi
    assert np.all(np.abs(g_mean) < GYRO_BIAS_MAX)


@pytest.mark.parametrize("name, accel_step, gyro_step", [
    # MPU-6050: one count is g/16384 m/s^2 and 1/131 deg/s.
    ("mpu6050-static-short", G / 16384, 1 / 131),
    # ADIS16405: the file's values step by 0.00333 g and 0.05 deg/s, its output LSB weights (3.33 mg, 0.05 deg/s).
    ("adis16405", 0.00333 * G, 0.05),
])
def test_values_are_whole_multiples_of_one_count(name, accel_step, gyro_step):
    _local_or_skip(name)
    df = _load_real(name)
    for cols, step in ((["ax", "ay", "az"], accel_step), (["gx", "gy", "gz"], gyro_step)):
        counts = df[cols].to_numpy() / step
        # Values are at most ~1000 counts and carry float64 rounding of the file's decimal text and one
        # multiplication: 1e-6 counts is orders above that and orders below a unit error.
        np.testing.assert_allclose(counts, np.rint(counts), rtol=0, atol=1e-6)


def test_mpu6050_scale_factors_are_parameters():
    _local_or_skip("mpu6050-static-short")
    default = load("mpu6050-static-short", download=False)
    # One scale convention in imuavar.data: factors into m/s^2 and deg/s per count (as read_csv's --scale).
    halved = load("mpu6050-static-short", download=False,
                  scale=data.scale_from_sensitivity(2 * 16384, 2 * 131))
    np.testing.assert_allclose(halved.to_numpy(), default.to_numpy() / 2, rtol=1e-15)
    assert halved.attrs["sensitivity"]["accel_lsb_per_g"] == pytest.approx(2 * 16384, rel=1e-15)
    with pytest.raises(ValueError, match="not stored in raw counts; --scale does not apply"):
        load("adis16405", scale="mpu6050")


def test_mpu6050_loader_matches_raw_file():
    path = _local_or_skip("mpu6050-static-short")
    raw = pd.read_csv(path, skiprows=4)
    df = load("mpu6050-static-short", download=False)
    np.testing.assert_array_equal(df["az"].to_numpy(), raw["az"].to_numpy() * (G / 16384))
    # x * (1/131) and x / 131 differ by at most 1 ulp of each (2 roundings vs 1): rtol 2.3e-16 per ulp.
    np.testing.assert_allclose(df["gx"].to_numpy(), raw["gx"].to_numpy() / 131, rtol=5e-16, atol=0)


# -------------------------------------------------------------------------------- lookup and download
def test_env_dir_comes_first(tmp_path, monkeypatch):
    src = _local_or_skip("mpu6050-static-short")
    ds = _registry.get("mpu6050-static-short")
    (tmp_path / ds.folder).mkdir()
    (tmp_path / ds.folder / ds.file).symlink_to(src)
    monkeypatch.setenv(data.DATA_DIR_ENV, str(tmp_path))
    assert _registry.search_paths(ds)[0] == tmp_path / ds.folder / ds.file
    assert load("mpu6050-static-short", download=False).attrs["file"] == str(tmp_path / ds.folder / ds.file)


def test_bad_checksum_is_an_error_and_the_file_is_not_used(tmp_path, monkeypatch):
    src = _local_or_skip("mpu6050-static-short")
    ds = _registry.get("mpu6050-static-short")
    bad = tmp_path / ds.folder / ds.file
    bad.parent.mkdir()
    raw = bytearray(src.read_bytes())
    raw[-2] = ord("9") if raw[-2] != ord("9") else ord("8")  # one digit of the last sample
    bad.write_bytes(bytes(raw))
    monkeypatch.setenv(data.DATA_DIR_ENV, str(tmp_path))
    with pytest.raises(ChecksumError) as err:
        load("mpu6050-static-short")
    msg = str(err.value)
    assert str(bad) in msg and ds.sha256 in msg and data.sha256_of(bad) in msg
    status = {s.name: s for s in data.available()}["mpu6050-static-short"]
    assert status.status == "checksum mismatch" and not status.found


def test_no_network_names_file_url_and_env_var(fake_repo, tmp_path, monkeypatch):
    _no_network(monkeypatch)
    ds = _registry.get("adis16405")
    with pytest.raises(DataUnavailableError) as err:
        load("adis16405")
    msg = str(err.value)
    assert ds.file in msg and ds.url in msg and data.DATA_DIR_ENV in msg and "ConnectionError" in msg
    with pytest.raises(DataUnavailableError, match="download=False"):
        load("adis16405", download=False)


def test_download_lands_in_data_raw_and_is_verified(short_src, fake_repo, monkeypatch):
    src = short_src
    ds = _registry.get("mpu6050-static-short")
    calls = []

    def fake_retrieve(url, known_hash, fname, path, progressbar):
        calls.append((url, known_hash))
        Path(path, fname).write_bytes(src.read_bytes())
        return str(Path(path, fname))

    import pooch

    monkeypatch.setattr(pooch, "retrieve", fake_retrieve)
    df = load("mpu6050-static-short")
    assert calls == [(ds.url, f"sha256:{ds.sha256}")]
    assert df.attrs["file"] == str(fake_repo / "data" / "raw" / ds.folder / ds.file)
    assert len(df) == EXPECTED_ROWS["mpu6050-static-short"]
    load("mpu6050-static-short")  # now found locally: no second download
    assert len(calls) == 1


def test_shared_copy_found_from_cwd_parents(tmp_path, monkeypatch):
    """A clone elsewhere, run from its notebooks/ folder, with shared/ beside the clone."""
    src = _local_or_skip("mpu6050-static-short")
    ds = _registry.get("mpu6050-static-short")
    shared = tmp_path / "ci" / "shared" / "data" / ds.folder
    shared.mkdir(parents=True)
    (shared / ds.file).symlink_to(src)
    root = tmp_path / "elsewhere" / "repo"
    (root / "data").mkdir(parents=True)
    shutil.copy(_registry.repo_root() / "data" / "registry.json", root / "data")
    monkeypatch.setattr(_registry, "repo_root", lambda: root)
    monkeypatch.delenv(data.DATA_DIR_ENV, raising=False)
    (tmp_path / "ci" / "clone" / "notebooks").mkdir(parents=True)
    monkeypatch.chdir(tmp_path / "ci" / "clone" / "notebooks")
    _no_network(monkeypatch)
    assert load("mpu6050-static-short").attrs["file"] == str(shared / ds.file)


def test_fetch_all_and_cli_list(fake_repo, monkeypatch, capsys):
    _no_network(monkeypatch)
    from imuavar.data.__main__ import main

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in data.registry())
    with pytest.raises(DataUnavailableError):
        data.fetch_all()


# -------------------------------------------------------------------------------------- mpu9250-sim
def test_mpu9250_sim_matches_simulator_and_is_cached(fake_repo, monkeypatch):
    from imuavar import simulate

    n = 4096
    df = load("mpu9250-sim", n_samples=n, seed=0)
    sim = simulate.mpu9250(n, 100.0, 0)
    assert df.shape == (n, 6) and list(df.columns) == list(data.CHANNELS)
    np.testing.assert_array_equal(df.to_numpy(), sim.data)
    assert df.attrs["fs"] == 100.0 and df.attrs["seed"] == 0 and ATTR_KEYS - {"sha256", "url"} <= set(df.attrs)
    cache = Path(df.attrs["file"])
    assert cache.parent == fake_repo / "data" / "raw" / "mpu9250-sim" and cache.is_file()

    def must_not_run(*args, **kwargs):
        if args and args[0] == n:
            raise AssertionError("the cache should have been used")
        return real(*args, **kwargs)

    real = simulate.mpu9250
    monkeypatch.setattr(simulate, "mpu9250", must_not_run)
    np.testing.assert_array_equal(load("mpu9250-sim", n_samples=n, seed=0).to_numpy(), sim.data)
    monkeypatch.setattr(simulate, "mpu9250", real)
    assert not np.array_equal(load("mpu9250-sim", n_samples=n, seed=1).to_numpy(), sim.data)


def test_mpu9250_sim_cache_rebuilt_when_models_change(fake_repo, monkeypatch):
    from imuavar import simulate

    n = 1024
    first = load("mpu9250-sim", n_samples=n, seed=0)
    real = simulate.mpu9250

    def changed(*args, **kwargs):
        out = real(*args, **kwargs)
        models = dict(out.models)
        models["gz"] = dataclasses.replace(models["gz"], K=2 * models["gz"].K)
        return dataclasses.replace(out, models=models, data=out.data + 1.0)

    monkeypatch.setattr(simulate, "mpu9250", changed)
    second = load("mpu9250-sim", n_samples=n, seed=0)
    assert second.attrs["file"] != first.attrs["file"] and not Path(first.attrs["file"]).exists()
    np.testing.assert_array_equal(second.to_numpy(), first.to_numpy() + 1.0)


def test_mpu9250_sim_rejects_bad_arguments():
    with pytest.raises(ValueError, match="n_samples"):
        load("mpu9250-sim", n_samples=1)
    with pytest.raises(ValueError, match="generated data sets only"):
        load("mpu6050-static", seed=3)


def test_registry_json_is_valid_json():
    root = _registry.repo_root()
    raw = json.loads((root / "data" / "registry.json").read_text())
    assert raw["schema_version"] == 1


def test_r_matrix_constructor_accepts_dataarray_or_ndarray():
    """rdata may hand the constructor an xarray DataArray (dimnames as coords) or a bare ndarray."""
    import xarray

    from imuavar.data._load import _r_matrix

    arr = np.arange(6.0).reshape(3, 2)
    names = np.array(["Gyro. X", "Accel. Z"])
    attrs = {"dimnames": [None, names], "freq": np.array([100.0])}
    from_xr = _r_matrix(xarray.DataArray(arr, dims=["dim_0", "dim_1"], coords={"dim_1": names}), attrs)
    from_np = _r_matrix(arr, attrs)
    for m in (from_xr, from_np):
        np.testing.assert_array_equal(m.values, arr)
        assert m.columns == ("Gyro. X", "Accel. Z") and m.r_attrs["freq"][0] == 100.0
    with pytest.raises(ValueError, match="2-D"):
        _r_matrix(np.zeros(3), {})


@pytest.mark.parametrize("order", ["C", "F"])
def test_make_frame_puts_each_column_in_one_contiguous_array_in_channel_order(order):
    from imuavar.data._common import make_frame

    values = np.asarray(np.arange(30.0).reshape(5, 6), order=order)
    given = ("gz", "ax", "ay", "az", "gx", "gy")
    df = make_frame(values, given, 100.0, {})
    assert list(df.columns) == ["ax", "ay", "az", "gx", "gy", "gz"]
    for c in df.columns:
        column = df[c].to_numpy()
        assert column.flags.c_contiguous
        np.testing.assert_array_equal(column, values[:, given.index(c)])
