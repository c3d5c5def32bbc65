"""characterize(): the whole-log analysis the command line, notebooks and fleets share."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from imuavar import Characterization, Finding, allan_variance, characterize, fit_noise
from imuavar.simulate import mpu9250


@pytest.fixture(scope="module")
def sim():
    return mpu9250(2**14, 100.0, seed=5)


def test_each_axis_is_what_the_package_functions_give(sim):
    result = characterize(sim.data, sim.fs, columns=sim.columns, method="slopes")
    assert isinstance(result, Characterization) and result.columns == sim.columns
    j = sim.columns.index("gy")
    res = allan_variance(sim.data[:, j], sim.fs, "log")
    np.testing.assert_array_equal(result.results["gy"].avar, res.avar)
    direct = fit_noise(res, "slopes", unit="deg/s", y=sim.data[:, j])
    assert [t.value for t in result.fits["gy"].term_list] == pytest.approx(
        [t.value for t in direct.term_list], nan_ok=True, rel=0)
    assert result.sensors() == {"gyro": ["gx", "gy", "gz"], "accel": ["ax", "ay", "az"]}


def test_reader_warnings_and_topic_come_from_the_frame(sim):
    frame = pd.DataFrame(sim.data, columns=list(sim.columns))
    frame.attrs.update(fs=sim.fs, source="bag.mcap", topic="/imu/data",
                       warnings=["3 duplicate time stamps (lines 10, 11, 12) were dropped"])
    result = characterize(frame, method="slopes")
    assert result.findings[0] == Finding("warning", None, "3 duplicate time stamps (lines 10, 11, 12) were dropped")
    assert result.source == "bag.mcap" and result.rostopic == "/imu/data"
    summary = result.summary()
    assert summary["notes"][0] == "3 duplicate time stamps (lines 10, 11, 12) were dropped"
    assert summary["findings"][0] == {"level": "warning", "axis": None, "message": summary["notes"][0]}


def test_a_spectral_line_is_modelled_and_said_so(sim):
    data = sim.data[:, [0, 3]].copy()
    t = np.arange(data.shape[0]) / sim.fs
    data[:, 1] += 0.05 * np.sin(2 * np.pi * 0.5 * t)  # a 0.5 Hz vibration no noise term has
    result = characterize(data, sim.fs, columns=("ax", "gx"))
    clean = characterize(sim.data[:, [0, 3]], sim.fs, columns=("ax", "gx")).fits["gx"]
    notes = [f.message for f in result.findings if f.axis == "gx" and f.level == "note"]
    assert any("0.5004 Hz" in n and "taken out of the curve" in n for n in notes)
    assert result.fits["gx"].window.modelled and result.fits["gx"].window.chosen == "auto"
    # the line's AVAR is taken out of the same realisation: N as on the clean record, within its standard error
    low, high = clean.interval("N")
    assert abs(result.fits["gx"].N - clean.N) < (high - low) / 2


def test_a_misfit_is_a_warning_and_marks_its_rows(sim):
    data = sim.data[:, [0, 3]].copy()
    t = np.arange(data.shape[0]) / sim.fs
    # a vibration whose frequency wanders 0.3-0.7 Hz: a broad hump no term describes, forced into the fit
    data[:, 1] += 0.05 * np.sin(2 * np.pi * 0.5 * t + 20 * np.sin(2 * np.pi * 0.01 * t))
    result = characterize(data, sim.fs, columns=("ax", "gx"), tau_min=0.01)
    misfits = [f for f in result.warnings if "MISFIT" in f.message]
    assert [f.axis for f in misfits] == ["gx"]
    table = result.table()
    assert table.loc[table["axis"] == "gx", "fit"].str.startswith("MISFIT").all()
    assert (table.loc[table["axis"] == "ax", "fit"] == "").all()
    gx = result.fits["gx"]
    assert gx.window.misfit and gx.window.chosen == "tau_range" and gx.window.intervals == "withheld"
    assert math.isnan(gx.interval("N")[0])  # withheld, never reported as if the model held
    summary = result.summary()
    assert summary["axes"]["gx"]["misfit"] and not summary["axes"]["ax"]["misfit"]
    assert summary["axes"]["gx"]["window"]["tau_min_s"] == pytest.approx(0.01)


def test_a_dead_axis_is_left_out_and_reported_everywhere(sim):
    data = sim.data[:, [0, 1, 3]].copy()
    data[:, 0] = 9.80665
    result = characterize(data, sim.fs, columns=("ax", "ay", "gx"))
    assert "ax" not in result.fits and result.skipped["ax"].startswith("constant: every sample is 9.80665 m/s^2")
    table = result.table()
    dead = table[table["axis"] == "ax"]
    assert len(dead) == 5 and dead["value"].isna().all() and dead["note"].str.contains("not analysed").all()
    assert result.summary()["skipped_axes"] == {"ax": result.skipped["ax"]}
    assert (f"# LEFT OUT ax: not analysed ({result.skipped['ax']}); the accelerometer values below come from ay "
            "only.\n") in result.kalibr_yaml


def test_a_non_finite_sample_leaves_its_axis_out_and_says_so_once(sim):
    data = sim.data.copy()
    data[500, 2] = np.inf  # az: its mean is inf too
    result = characterize(data, sim.fs, columns=sim.columns)
    assert "az" not in result.fits and "non-finite value at sample index 500" in result.skipped["az"]
    assert [f.message for f in result.warnings if f.axis == "az"] == [
        f"not analysed, left out of the tables, plots and imu.yaml: {result.skipped['az']}"]
    assert not [f for f in result.findings if "inf" in f.message.replace(result.skipped["az"], "")]
    assert result.kalibr_yaml.startswith("# az: 1 spike sample(s) found; the axis was not analysed (LEFT OUT "
                                         "below)\n")
    assert "kept in the analysis" not in result.kalibr_yaml
    assert "# LEFT OUT az: not analysed (y has a non-finite value" in result.kalibr_yaml


def test_nothing_to_analyse_is_an_error():
    flat = np.ones((500, 2))
    with pytest.raises(ValueError, match=r"no axis could be analysed: column ax: constant: .*; column gx: constant"):
        characterize(flat, 100.0, columns=("ax", "gx"))


@pytest.mark.parametrize(("call", "error", "match"), [
    (lambda d: characterize(d), ValueError, "an array needs columns="),
    (lambda d: characterize(d, columns=("ax",) * 6), ValueError, "sampling frequency is unknown: give it with --fs"),
    (lambda d: characterize(d, 100.0, columns=("ax", "ay")), ValueError, "columns has 2 names but data has 6"),
    (lambda d: characterize(d, 100.0, columns=("a", "b", "c", "d", "e", "f")), ValueError, "column 'a' has no unit"),
    (lambda d: characterize("log.csv", 100.0), TypeError, "read it with imuavar.data.read_csv"),
    (lambda d: characterize(d, 100.0, columns=("ax", "ay", "az", "gx", "gy", "gz"), tau_min=5, tau_max=1),
     ValueError, r"--tau-min 5.0 must be below --tau-max 1.0"),
    (lambda d: characterize(d, 100.0, columns=("ax",) * 6, method="lsq"), ValueError, "--method must be one of"),
    (lambda d: characterize(d, 100.0, columns=("ax",) * 6, grid="fine"), ValueError, "--grid must be one of"),
])
def test_bad_arguments(sim, call, error, match):
    with pytest.raises(error, match=match):
        call(sim.data[:2000])


def test_tau_range_reaches_every_fit(sim):
    result = characterize(sim.data, sim.fs, columns=sim.columns, tau_min=0.5, method="slopes")
    assert all(math.isnan(f.terms["N"].tau_range[0]) or f.terms["N"].tau_range[0] >= 0.5
               for f in result.fits.values())
    assert all(any("(tau_range)" in n for n in f.notes) for f in result.fits.values())


def test_spikes_reported_with_indices_and_excluded_on_request(sim):
    data = sim.data.copy()
    data[[100, 5000], 3] = [-17.0, 12.0]  # two spikes on gx
    clean = characterize(sim.data, sim.fs, columns=sim.columns).fits["gx"]
    kept = characterize(data, sim.fs, columns=sim.columns)
    warning = next(f for f in kept.warnings if f.axis == "gx" and "spike" in f.message)
    assert "sample index 100 (-17), 5000 (+12)" in warning.message and "--exclude-spikes" in warning.message
    out = characterize(data, sim.fs, columns=sim.columns, exclude_spikes=True)
    assert not [f for f in out.warnings if "spike" in f.message]
    assert out.summary()["spikes"] == {"gx": {"count": 2, "index": [100, 5000], "excluded": True}}
    assert out.kalibr_yaml.startswith("# gx: 2 spike sample(s) replaced by the running median (--exclude-spikes)")
    assert (out.table().query("axis == 'gx'")["fit"] == "2 spike sample(s) replaced (--exclude-spikes)").all()
    # two replaced samples of 16,384 leave N where the clean record has it, to well within its standard error
    low, high = clean.interval("N")
    assert abs(out.fits["gx"].N - clean.N) < (high - low) / 4 < abs(kept.fits["gx"].N - clean.N)


def test_accelerometers_in_g_read_as_m_s2_are_a_warning(sim):
    data = sim.data.copy()
    data[:, :3] /= 9.80665
    warnings = [f.message for f in characterize(data, sim.fs, columns=sim.columns, method="slopes").warnings]
    assert any("0.103 g, not 1 g" in w and "--units accel=g" in w for w in warnings)
    assert not [f for f in characterize(sim.data, sim.fs, columns=sim.columns, method="slopes").warnings
                if "1 g" in f.message]


@pytest.mark.parametrize("side_by_side", ["threads", "processes"])
def test_axes_side_by_side_give_what_one_at_a_time_gives(sim, monkeypatch, side_by_side):
    """Threads over the axes (`imuavar._threads.thread_map`) or forked processes (`imuavar._axes.run_axes`,
    the kernel received from its own process) change neither a value nor the findings' order."""
    import sys

    import imuavar._axes as axes
    import imuavar._threads as threads
    import imuavar.characterization as characterization

    if side_by_side == "processes" and not sys.platform.startswith("linux"):
        pytest.skip("the axes fork on Linux only")
    forks = side_by_side == "processes"  # (whatever threads this test process has: their rule is tested apart)
    for module in (axes, threads, characterization):
        monkeypatch.setattr(module, "can_fork", lambda: forks)
    mapped = []
    monkeypatch.setattr(axes, "forked_map", lambda *a: mapped.append(a[2]) or threads.forked_map(*a))
    data = sim.data.copy()
    data[:, 4] = 0.0  # a dead gy: its finding must stay in its column's place
    data[77, 1] += 40.0  # a spike in ay
    runs = {}
    for workers in (1, 3):
        monkeypatch.setattr(characterization, "axis_workers", lambda n_rows, n_axes, w=workers: w)
        runs[workers] = characterize(data, sim.fs, columns=sim.columns).summary()
    assert json.dumps(runs[3], sort_keys=True) == json.dumps(runs[1], sort_keys=True)  # NaN as text: equal
    assert "gy" in runs[1]["skipped_axes"] and "ay" in runs[1]["spikes"]
    assert mapped == ([3] if forks else [])


def test_axis_workers_keep_long_logs_on_one_thread(monkeypatch):
    from imuavar._threads import axis_workers

    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    monkeypatch.setattr("os.sched_getaffinity", lambda pid: set(range(8)), raising=False)
    assert axis_workers(3_240_000, 6) == 2  # 16 columns of 26 MB: one more axis fits in 512 MiB
    assert axis_workers(100_000, 6) == 6 and axis_workers(100_000, 2) == 2
    assert axis_workers(20_000_000, 6) == 1  # 160 MB per column: one axis at a time
    monkeypatch.setenv("OMP_NUM_THREADS", "1")  # a dask worker of a fleet
    assert axis_workers(100_000, 6) == 1
