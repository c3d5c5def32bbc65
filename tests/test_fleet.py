"""Fleets (several logs on a dask.distributed cluster), zarr stores as input, and ``imuavar convert``."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from imuavar.cli import main

FAST = ["--grid", "octave", "--method", "slopes"]  # the fleet machinery is under test here, not the fitter


def write_log(path, n=6000, fs=100.0, seed=3, gyro_noise=0.01):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    gyro = gyro_noise * np.sqrt(fs) * rng.normal(size=(n, 3)) + np.cumsum(rng.normal(size=(n, 3)), axis=0) * 2e-4
    accel = 0.002 * np.sqrt(fs) * rng.normal(size=(n, 3)) + [0, 0, 9.80665]
    rows = np.column_stack([t, accel, gyro])
    np.savetxt(path, rows, delimiter=",", header="time_s,ax,ay,az,gx,gy,gz", comments="", fmt="%.9g")
    return path


def files_of(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_fleet_outputs_equal_single_runs(tmp_path, capsys):
    """Each unit's folder of a 2-worker fleet holds the same bytes as a single run; a bad file fails alone."""
    logs = [write_log(tmp_path / f"unit{i}.csv", seed=i, gyro_noise=0.01 * (1 + 0.2 * i)) for i in range(2)]
    bad = tmp_path / "broken.csv"
    bad.write_text("time_s,gx\n0,1\n0.01,oops\n0.02,3\n")
    single = tmp_path / "single"
    for log in logs:
        assert main(["analyze", str(log), "--out", str(single / log.stem), *FAST]) == 0
    capsys.readouterr()
    out = tmp_path / "fleet"
    code = main(["analyze", *map(str, logs), str(bad), "--workers", "2", "--out", str(out), *FAST])
    printed = capsys.readouterr()
    assert code == 1 and "1 of 3 files failed" in printed.err and "broken.csv" in printed.err
    assert "failed: " in printed.out and "broken.csv" in printed.out
    for log in logs:
        assert files_of(out / log.stem) == files_of(single / log.stem), log.stem
    assert not (out / "broken").exists()
    terms = pd.read_csv(out / "fleet" / "fleet_terms.csv")
    assert sorted(set(terms["unit_name"])) == ["unit0", "unit1"]
    spread = pd.read_csv(out / "fleet" / "fleet_spread.csv")
    n_gx = spread[(spread["axis"] == "gx") & (spread["term"] == "N")].iloc[0]
    values = terms[(terms["axis"] == "gx") & (terms["term"] == "N") & (terms["unit"] == n_gx["unit"])]["value"]
    # both CSVs carry 6 significant digits (imuavar.report.SIGNIFICANT_DIGITS): each value within 5e-7 relative
    assert n_gx["n_units"] == 2 and n_gx["median"] == pytest.approx(np.median(values), rel=2e-6)
    assert n_gx["p05"] <= n_gx["median"] <= n_gx["p95"]
    summary = json.loads((out / "fleet" / "fleet_summary.json").read_text())
    assert summary["units"] == ["unit0", "unit1"] and "broken" in summary["failed"]
    for name in ("fleet_adev_gyro.png", "fleet_adev_accel.svg", "fleet_spread.md"):
        assert (out / "fleet" / name).exists()


@pytest.mark.parametrize("args, message", [
    (["a.csv", "b.csv", "--workers", "0"], "--workers must be at least 1"),
    (["a.csv", "b.csv", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "give one of them"),
    (["x/log.csv", "y/log.csv", "--workers", "1"], "would both write into log/"),
])
def test_fleet_flag_errors(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    assert main(["analyze", *args]) == 1
    assert message in capsys.readouterr().err


def test_convert_then_analyze_the_store(tmp_path, capsys):
    """convert writes a store with rate and units; analyze on it gives what analyze on the CSV gives."""
    from imuavar.data import open_zarr

    log = write_log(tmp_path / "log.csv", n=8000)
    store = tmp_path / "log.zarr"
    assert main(["convert", str(log), str(store)]) == 0
    lazy = open_zarr(store)
    assert lazy.fs == pytest.approx(100.0) and lazy.columns == ("ax", "ay", "az", "gx", "gy", "gz")
    assert lazy.units["gz"] == "deg/s" and lazy.units["ax"] == "m/s^2"
    assert main(["convert", str(log), str(store)]) == 1
    assert "already exists" in capsys.readouterr().err
    assert main(["analyze", str(store), "--out", str(tmp_path / "z"), "--json", *FAST]) == 0
    from_store = json.loads(capsys.readouterr().out)
    assert main(["analyze", str(log), "--out", str(tmp_path / "c"), "--json", *FAST]) == 0
    from_csv = json.loads(capsys.readouterr().out)
    for axis in ("gx", "az"):
        for term, rows in from_csv["axes"][axis]["quoted"].items():
            got = from_store["axes"][axis]["quoted"][term]
            np.testing.assert_allclose(np.array([r["value"] for r in got], dtype=float),  # null (undetermined): NaN
                                       np.array([r["value"] for r in rows], dtype=float), rtol=1e-9)
    assert main(["analyze", str(store), "--fs", "50"]) == 1
    assert "carries its rate and units" in capsys.readouterr().err


def test_scheduler_address_route(tmp_path, capsys):
    """--scheduler ADDRESS runs the files on an existing cluster (here an in-process LocalCluster of 2 workers)."""
    from distributed import LocalCluster

    log = write_log(tmp_path / "solo.csv")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        code = main(["analyze", str(log), "--scheduler", cluster.scheduler_address, "--out", str(tmp_path / "o"),
                     *FAST])
    assert code == 0, capsys.readouterr().err
    assert (tmp_path / "o" / "solo" / "summary.json").exists()
    assert json.loads((tmp_path / "o" / "fleet" / "fleet_summary.json").read_text())["units"] == ["solo"]


def test_a_misfit_unit_is_counted_not_pooled():
    """A unit whose axis is a misfit is not a result: out of the spread's statistics, counted in n_misfit."""
    from imuavar.fleet import Fleet, UnitResult

    def unit(name, value, fit=""):
        table = pd.DataFrame([{"axis": "gx", "term": "N", "value": value, "low": value, "high": value,
                               "unit": "deg/sqrt(h)", "fit": fit}])
        return UnitResult(source=f"{name}.csv", name=name, table=table)

    fleet = Fleet((unit("a", 1.0), unit("b", 3.0), unit("c", 50.0, "MISFIT: intervals withheld")))
    row = fleet.spread().iloc[0]
    assert (row["n_units"], row["n_misfit"], row["median"], row["max"]) == (2, 1, 2.0, 3.0)
    only_misfit = Fleet((unit("c", 50.0, "MISFIT: intervals withheld"),)).spread().iloc[0]
    assert only_misfit["n_units"] == 0 and only_misfit["n_misfit"] == 1 and np.isnan(only_misfit["median"])


def test_a_unit_doubt_reaches_the_fleet_outputs(tmp_path):
    """Bad input: a unit in g read as m/s^2 (its folder and the console say so) left no trace in fleet_terms,
    fleet_spread or fleet_summary.json, and was pooled into the spread 9.8x off. Its doubt is now in each of them
    and it is left out of the spread, counted in n_unit_doubt."""
    import functools

    from imuavar.cli import _fleet_one, _options, build_parser
    from imuavar.fleet import Fleet, _unit

    good = write_log(tmp_path / "good.csv", seed=1)
    rows = np.loadtxt(good, delimiter=",", skiprows=1)
    rows[:, 1:4] /= 9.80665  # the accelerometers in g, read as m/s^2
    in_g = tmp_path / "in_g.csv"
    np.savetxt(in_g, rows, delimiter=",", header="time_s,ax,ay,az,gx,gy,gz", comments="", fmt="%.9g")
    one = functools.partial(_fleet_one, options=_options(build_parser().parse_args(["analyze", "x.csv", *FAST])))
    units = [_unit(one, str(path), path.stem, str(tmp_path / "out" / path.stem)) for path in (good, in_g)]
    assert not units[0].unit_doubts and len(units[1].unit_doubts) == 1 and "g" in units[1].unit_doubts[0]
    fleet = Fleet(tuple(units))
    terms = fleet.table()
    assert set(terms.loc[terms["unit_name"] == "in_g", "doubt"]) == {"UNITS?"}
    assert set(terms.loc[terms["unit_name"] == "good", "doubt"]) == {""}
    spread = fleet.spread()
    n_ax = spread[(spread["axis"] == "ax") & (spread["term"] == "N")].iloc[0]
    good_ax = terms[(terms["unit_name"] == "good") & (terms["axis"] == "ax") & (terms["term"] == "N")
                    & (terms["unit"] == n_ax["unit"])]["value"].iloc[0]
    assert (n_ax["n_units"], n_ax["n_unit_doubt"], n_ax["median"]) == (1, 1, good_ax)
    fleet.write(tmp_path / "fleet")
    summary = json.loads((tmp_path / "fleet" / "fleet_summary.json").read_text())
    assert summary["doubts"]["in_g"]["unit_doubts"] == list(units[1].unit_doubts)
    assert summary["doubts"]["good"]["unit_doubts"] == []
    assert any(units[1].unit_doubts[0] in w for w in summary["doubts"]["in_g"]["warnings"])
    md = (tmp_path / "fleet" / "fleet_spread.md").read_text()
    assert "in_g: left out of the spread (n_unit_doubt): UNITS?" in md and "good:" not in md
    assert "UNITS?" in (tmp_path / "fleet" / "fleet_terms.csv").read_text()


def test_misfit_axes_are_named():
    from imuavar.fleet import Fleet, UnitResult

    table = pd.DataFrame([{"axis": a, "term": "N", "value": 1.0, "unit": "deg/sqrt(h)", "fit": f}
                          for a, f in (("gx", ""), ("gy", "MISFIT: intervals withheld"))])
    fleet = Fleet((UnitResult(source="a.csv", name="a", table=table),))
    assert fleet.summary()["doubts"]["a"]["misfit_axes"] == ["gy"]
    assert fleet.doubt_lines() == ["a: misfit on gy, left out of those axes' spread (n_misfit)"]
