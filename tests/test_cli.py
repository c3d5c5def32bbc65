"""The command line: outputs written, errors as one line naming the problem, no tracebacks."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import yaml

from imuavar.cli import main


def _write_log(path, n=6000, fs=100.0, seed=3):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    gyro = 0.01 * np.sqrt(fs) * rng.normal(size=(n, 3)) + np.cumsum(rng.normal(size=(n, 3)), axis=0) * 2e-4
    accel = 0.002 * np.sqrt(fs) * rng.normal(size=(n, 3)) + [0, 0, 9.80665]
    accel += np.cumsum(rng.normal(size=(n, 3)), axis=0) * 5e-5
    rows = np.column_stack([t, accel, gyro])
    np.savetxt(path, rows, delimiter=",", header="time_s,ax,ay,az,gx,gy,gz", comments="", fmt="%.9g")
    return path


def test_analyze_writes_every_output(tmp_path, capsys):
    log = _write_log(tmp_path / "log.csv")
    out = tmp_path / "out"
    assert main(["analyze", str(log), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["fs_hz"] == pytest.approx(100.0) and summary["n_samples"] == 6000
    for name in ("adev_gyro.png", "adev_accel.svg", "noise_terms.csv", "noise_terms.md", "summary.json"):
        assert (out / name).exists(), name
    # White-noise density 0.01 deg/s/sqrt(Hz) is 0.6 deg/sqrt(h) (x 60): within 4 half-widths of the fit's own
    # 68 % interval.
    n_quoted = summary["axes"]["gx"]["quoted"]["N"][0]
    assert n_quoted["unit"] == "deg/sqrt(h)"
    assert abs(n_quoted["value"] - 0.6) < 4 * (n_quoted["high"] - n_quoted["low"]) / 2
    doc = yaml.safe_load((out / "imu.yaml").read_text())
    assert doc["update_rate"] == pytest.approx(100.0)
    # Kalibr takes one density per sensor: the largest axis (deg/sqrt(h) / 60 = deg/s/sqrt(Hz), then to rad).
    largest = max(summary["axes"][c]["quoted"]["N"][0]["value"] for c in ("gx", "gy", "gz"))
    assert doc["gyroscope_noise_density"] == pytest.approx(np.deg2rad(largest / 60), rel=1e-12)
    assert "imu.yaml" in summary["outputs"]


def test_registered_data_set_runs(tmp_path, capsys):
    from imuavar import data

    if not any(s.name == "mpu6050-static-short" and s.found for s in data.available()):
        pytest.skip("the MPU-6050 recording is not available locally")
    assert main(["analyze", "mpu6050-static-short", "--out", str(tmp_path), "--method", "slopes"]) == 0
    printed = capsys.readouterr().out
    assert "9,986 samples at 100 Hz" in printed and "deg/sqrt(h)" in printed


@pytest.mark.parametrize("args, message", [
    (["analyze", "nope.csv"], "nope.csv: no such file, and not a registered data set"),
    (["analyze", "mpu6050-static", "--columns", "ax"], "--columns, --scale and --units apply to CSV files only"),
    (["analyze", "mpu6050-static", "--units", "gyro=rad/s"], "--columns, --scale and --units apply to CSV"),
    (["analyze", "DIR"], "is a folder but not a ROS 2 bag"),
    (["analyze", "CONSTLOG"], "column ax: constant: every sample is"),
    (["analyze", "LOG", "--units", "gyro=furlongs"], "unknown gyro unit 'furlongs'"),
    (["analyze", "LOG", "--units", "speed=m/s"], "unknown sensor group 'speed'"),
    (["analyze", "LOG", "--columns", "ax,bogus"], "bogus"),
    (["analyze", "BADLOG"], "line 4"),
    (["analyze", "LOG", "--tau-min", "5", "--tau-max", "1"], "--tau-min 5.0 must be below --tau-max 1.0"),
    (["analyze", "BADFIRST"], "line 2"),
    (["analyze", "LOG", "--gauss-markov", "on", "--method", "slopes"], "--gauss-markov on needs --method wls"),
])
def test_errors_are_one_line(tmp_path, capsys, args, message):
    log = _write_log(tmp_path / "log.csv", n=500)
    bad = tmp_path / "bad.csv"
    lines = log.read_text().splitlines()
    lines[3] = lines[3].replace(lines[3].split(",")[2], "oops", 1)
    bad.write_text("\n".join(lines) + "\n")
    first = tmp_path / "badfirst.csv"
    broken_first_row = lines[1].replace(lines[1].split(",")[1], "", 1)
    first.write_text("\n".join([lines[0], broken_first_row, *lines[2:]]) + "\n")
    const = tmp_path / "const.csv"
    const.write_text("time_s,ax,gx\n" + "".join(f"{k / 100:.2f},0.25,1.5\n" for k in range(400)))
    paths = {"LOG": log, "BADLOG": bad, "BADFIRST": first, "DIR": tmp_path, "CONSTLOG": const}
    args = [str(paths[a]) if a in paths else a for a in args]
    assert main(args + ["--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("imuavar: error:") and "\n" not in err and "Traceback" not in err
    assert message in err


def test_a_mistyped_flag_suggests_the_one_meant(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["analyze", "mpu6050-static", "--tau-mni", "1", "--on-gaps", "segments", "--zzz"])
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert exit_.value.code == 2
    assert err.endswith("(--tau-mni: did you mean --tau-min?; --on-gaps: did you mean --on-gap?)")


def test_module_entry_point_and_debug(tmp_path):
    ok = subprocess.run([sys.executable, "-m", "imuavar", "--help"], capture_output=True, text=True)
    assert ok.returncode == 0 and "examples:" in ok.stdout
    bad = subprocess.run([sys.executable, "-m", "imuavar", "--debug", "analyze", str(tmp_path / "missing.csv")],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "Traceback" in bad.stderr


def _no_constant(token):
    raise AssertionError(f"{token} is not JSON (jq and JavaScript reject it)")


def test_kalibr_yaml_uses_upper_bound_when_random_walk_is_not_resolved(tmp_path, capsys):
    # 60 s of pure white noise: no rate random walk to resolve, so K is NaN with a finite upper bound.
    rng = np.random.default_rng(11)
    n, fs = 6000, 100.0
    rows = np.column_stack([np.arange(n) / fs, 0.002 * np.sqrt(fs) * rng.normal(size=(n, 3)),
                            0.01 * np.sqrt(fs) * rng.normal(size=(n, 3))])
    log = tmp_path / "white.csv"
    np.savetxt(log, rows, delimiter=",", header="time_s,ax,ay,az,gx,gy,gz", comments="", fmt="%.9g")
    assert main(["analyze", str(log), "--out", str(tmp_path / "o")]) == 0
    text = (tmp_path / "o" / "imu.yaml").read_text()
    doc = yaml.safe_load(text)
    assert doc["gyroscope_random_walk"] > 0 and "upper bound is used" in text
    # summary.json is strict JSON (jq, JavaScript): the unresolved K is null, not a bare NaN token
    summary = json.loads((tmp_path / "o" / "summary.json").read_text(), parse_constant=_no_constant)
    (k,) = summary["axes"]["gx"]["quoted"]["K"]
    assert summary["axes"]["gx"]["si"]["K"]["value"] is k["value"] is None and k["high"] > 0
    # 6000 white samples: the ADEV at m = 1 has about 1 % standard error, so 5 % is over 4 standard errors.
    assert doc["gyroscope_noise_density"] == pytest.approx(np.deg2rad(0.01), rel=0.05)
    assert doc["accelerometer_noise_density"] == pytest.approx(0.002, rel=0.05)


def test_tau_range_limits_the_fit(tmp_path, capsys):
    log = _write_log(tmp_path / "log.csv")
    assert main(["analyze", str(log), "--out", str(tmp_path / "o"), "--json", "--tau-min", "0.5"]) == 0
    n_term = json.loads(capsys.readouterr().out)["axes"]["gx"]["quoted"]["N"][0]
    assert n_term["tau_range_s"][0] >= 0.5


def test_a_constant_axis_is_reported_and_the_others_analysed(tmp_path, capsys):
    log = _write_log(tmp_path / "log.csv", n=3000)
    lines = log.read_text().splitlines()
    fields = [line.split(",") for line in lines]
    for row in fields[1:]:
        row[6] = "0"  # gz dead: every sample 0
    log.write_text("\n".join(",".join(row) for row in fields) + "\n")
    out = tmp_path / "o"
    assert main(["analyze", str(log), "--out", str(out)]) == 0
    printed = capsys.readouterr().out.splitlines()
    warning = next(i for i, line in enumerate(printed) if line.startswith("warning: gz: not analysed"))
    assert warning < next(i for i, line in enumerate(printed) if line.startswith("| axis |"))  # before the table
    summary = json.loads((out / "summary.json").read_text())
    assert sorted(summary["axes"]) == ["ax", "ay", "az", "gx", "gy"]
    assert "constant" in summary["skipped_axes"]["gz"]
    assert any(f["axis"] == "gz" and f["level"] == "warning" for f in summary["findings"])
    table = (out / "noise_terms.csv").read_text()
    assert "gz,N,,,,,wls,,,axis not analysed: constant" in table
    # imu.yaml from the gyro axes that are left: the largest of their densities
    doc = yaml.safe_load((out / "imu.yaml").read_text())
    largest = max(summary["axes"][c]["si"]["N"]["value"] for c in ("gx", "gy"))
    assert doc["gyroscope_noise_density"] == pytest.approx(largest, rel=1e-12)
    assert "# LEFT OUT gz: not analysed (constant: every sample is 0 deg/s; there is no noise to characterise (a " \
           "dead or disconnected channel?)); the gyroscope values below come from gx, gy only.\n" \
           in (out / "imu.yaml").read_text()


@pytest.mark.parametrize("value", ["inf", "-inf"])
def test_an_infinite_sample_is_an_error_naming_file_line_and_column(tmp_path, capsys, value):
    log = _write_log(tmp_path / "log.csv", n=3000)
    lines = log.read_text().splitlines()
    lines[1001] = lines[1001].rsplit(",", 1)[0] + f",{value}"  # gz of file line 1002
    log.write_text("\n".join(lines) + "\n")
    assert main(["analyze", str(log), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert err == (f"imuavar: error: {log}: 1 row(s) with missing, NaN, infinite or unparsable values: line 1002: "
                   f"gz={float(value):+} (not finite). Fix or remove these rows (nothing is dropped silently).\n")
    assert not (tmp_path / "o" / "imu.yaml").exists()


def test_summary_keeps_its_schema_and_adds_versions(tmp_path, capsys):
    import imuavar

    log = _write_log(tmp_path / "log.csv", n=2000)
    assert main(["analyze", str(log), "--out", str(tmp_path / "o"), "--json", "--method", "slopes"]) == 0
    printed = json.loads(capsys.readouterr().out, parse_constant=_no_constant)
    summary = json.loads((tmp_path / "o" / "summary.json").read_text(), parse_constant=_no_constant)
    assert printed == summary and None in [v["value"] for v in summary["axes"]["gx"]["si"].values()]
    # schema 1, which users' scripts read: still there under the same names
    assert {"source", "fs_hz", "n_samples", "duration_s", "method", "grid", "outputs", "axes", "notes"} <= set(summary)
    assert set(summary["axes"]["gx"]) >= {"unit", "quoted", "si", "notes"}
    assert summary["axes"]["gx"]["si"]["N"]["unit"] == "rad/s/sqrt(Hz)"
    assert summary["schema_version"] == 5 and summary["imuavar_version"] == imuavar.__version__
    assert summary["outputs"][-1] == "summary.json" and summary["rostopic"] is None and summary["unit_doubts"] == []


def test_default_output_folder_is_named_after_the_input(tmp_path, monkeypatch, capsys):
    log = _write_log(tmp_path / "run 7.csv", n=2000)
    monkeypatch.chdir(tmp_path)
    assert main(["analyze", str(log), "--method", "slopes"]) == 0
    assert (tmp_path / "imuavar-out" / "run 7" / "summary.json").exists()
    from imuavar.cli import default_out

    assert default_out("logs/day1.csv.gz").as_posix() == "imuavar-out/day1"
    assert default_out("mpu6050-static").as_posix() == "imuavar-out/mpu6050-static"


def test_topic_flag_is_written_to_imu_yaml(tmp_path, capsys):
    log = _write_log(tmp_path / "log.csv", n=3000)
    assert main(["analyze", str(log), "--out", str(tmp_path / "o"), "--topic", "/imu/data"]) == 0
    text = (tmp_path / "o" / "imu.yaml").read_text()
    assert yaml.safe_load(text)["rostopic"] == "/imu/data" and "placeholder" not in text


@pytest.mark.parametrize("deviation", ["ohdev", "mdev"])
def test_deviation_flag_plots_the_one_asked_for(tmp_path, capsys, deviation):
    """--deviation writes <deviation>_<sensor>.png/.svg with that deviation of each axis (the plotted points are
    `hadamard_variance` / `modified_allan_variance` of the column on the same grid), and lists them. One axis per
    sensor keeps the fits few."""
    import matplotlib

    matplotlib.use("Agg")
    from imuavar import characterize, hadamard_variance, modified_allan_variance
    from imuavar.data import read_csv

    log = _write_log(tmp_path / "log.csv", n=4000)
    out = tmp_path / "out"
    assert main(["analyze", str(log), "--columns", "az,gz", "--out", str(out), "--json", "--deviation",
                 deviation]) == 0
    summary = json.loads(capsys.readouterr().out)
    for sensor in ("gyro", "accel"):
        for fmt in ("png", "svg"):
            name = f"{deviation}_{sensor}.{fmt}"
            assert name in summary["outputs"] and (out / name).exists(), name
        assert (out / f"adev_{sensor}.png").exists()  # the fitted Allan curve is always drawn
    frame = read_csv(log, columns=["gz"])
    result = characterize(frame, deviation=deviation, method="slopes")
    estimator = hadamard_variance if deviation == "ohdev" else modified_allan_variance
    expected = estimator(frame["gz"].to_numpy(), frame.attrs["fs"], "log")
    np.testing.assert_array_equal(result.deviations["gz"].dev, expected.dev)
    fig = result.deviation_figures()["gyro"]
    np.testing.assert_array_equal(fig.axes[0].lines[0].get_ydata(), expected.dev)
    label = {"ohdev": "overlapping Hadamard deviation", "mdev": "modified Allan deviation"}[deviation]
    assert fig.axes[0].get_ylabel() == f"{label} (deg/s)"


def test_deviation_flag_errors_and_mdev_on_every_size(tmp_path, capsys):
    from imuavar import characterize

    log = _write_log(tmp_path / "log.csv", n=600)
    with pytest.raises(SystemExit):
        main(["analyze", str(log), "--deviation", "tdev"])
    assert "invalid choice: 'tdev'" in capsys.readouterr().err
    y = np.random.default_rng(1).normal(size=(600, 1))
    with pytest.raises(ValueError, match="--deviation must be one of"):
        characterize(y, 100.0, columns=("gx",), deviation="hdev")
    result = characterize(y, 100.0, columns=("gx",), grid="all", deviation="mdev", method="slopes")
    assert result.deviations["gx"].grid == "log"
    assert any("mdev is plotted on the log grid" in str(f) for f in result.findings)
    assert characterize(y, 100.0, columns=("gx",), grid="all", deviation="ohdev").deviations["gx"].m.size == 199


def test_deviation_is_not_drawn_across_gap_free_segments():
    """A log analysed in gap-free segments (--on-gap segments): only the AVAR is combined over segments, so the
    asked deviation is left out with a note rather than computed across the gaps."""
    import pandas as pd

    from imuavar import characterize

    rng = np.random.default_rng(2)
    frame = pd.DataFrame({"gx": rng.normal(size=3000)})
    frame.attrs.update(fs=100.0, units={"gx": "deg/s"}, segments=((0, 1500), (1500, 3000)))
    result = characterize(frame, deviation="ohdev", method="slopes")
    assert result.deviation == "oadev" and not result.deviations and not result.deviation_figures()
    assert any("no ohdev plot" in str(f) for f in result.findings)


def test_a_misfit_is_printed_before_the_table_and_marked_in_it(tmp_path, capsys):
    log = _write_log(tmp_path / "log.csv", n=8000)
    data = np.loadtxt(log, delimiter=",", skiprows=1)
    t = data[:, 0]
    # gx: a vibration whose frequency wanders 0.3-0.7 Hz, a broad hump no term describes, forced into the fit
    data[:, 4] += 0.05 * np.sin(2 * np.pi * 0.5 * t + 20 * np.sin(2 * np.pi * 0.01 * t))
    np.savetxt(log, data, delimiter=",", header="time_s,ax,ay,az,gx,gy,gz", comments="", fmt="%.9g")
    assert main(["analyze", str(log), "--out", str(tmp_path / "o"), "--tau-min", "0.01"]) == 0
    printed = capsys.readouterr().out
    warning, table = printed.index("warning: gx: MISFIT"), printed.index("| axis | term |")
    assert warning < table
    gx_rows = [line for line in printed[table:].splitlines() if line.startswith("| gx ")]
    assert gx_rows and all("MISFIT" in line for line in gx_rows)
    assert "# MISFIT gx" in (tmp_path / "o" / "imu.yaml").read_text()
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["axes"]["gx"]["misfit"] and summary["axes"]["gx"]["window"]["chosen"] == "tau_range"


def test_gauss_markov_flag_forces_the_term_in_or_out(tmp_path, capsys):
    from imuavar.sensor_effects import SensorEffects
    from imuavar.simulate import NoiseModel

    fs, n = 100.0, 100_000
    # gx: a hump at 5 s that the likelihood-ratio test misses (a misfit, which says what would fix it); gy: white
    # noise only
    hump = SensorEffects(NoiseModel(N=0.01, gm_sigma=0.02, gm_tau=5.0)).simulate(n, fs, 1).y
    white = SensorEffects(NoiseModel(N=0.01)).simulate(n, fs, 2).y
    log = tmp_path / "log.csv"
    np.savetxt(log, np.column_stack([np.arange(n) / fs, hump, white]), delimiter=",", header="time_s,gx,gy",
               comments="", fmt="%.9g")

    def run(*flags):
        out = tmp_path / "-".join(flags or ("auto",))
        assert main(["analyze", str(log), "--out", str(out), *flags]) == 0
        printed = capsys.readouterr().out
        axes = json.loads((out / "summary.json").read_text())["axes"]
        return printed, {axis: axes[axis]["si"].get("GM_sigma", {"value": None})["value"] is not None
                         for axis in ("gx", "gy")}

    printed, fitted = run()
    hint = "the model holds: if the sensor has such a hump, --gauss-markov on fits it"
    assert fitted == {"gx": False, "gy": False} and hint in printed
    printed, fitted = run("--gauss-markov", "off")
    assert fitted == {"gx": False, "gy": False} and "--gauss-markov on fits it" not in printed
    assert printed.count("no Gauss-Markov term, as asked for (--gauss-markov off)") == 2
    printed, fitted = run("--gauss-markov", "on")
    assert fitted["gx"] and "gy: a first-order Gauss-Markov term fitted, as asked for (--gauss-markov on)" in printed
    assert "gx: MISFIT" not in printed


def test_units_a_file_states_are_applied_once_and_unknown_ones_refused(tmp_path, capsys):
    """A unit the file states (in a column name, or REP 103's rad/s in a bag) is converted by the reader:
    --units on top would convert twice (57x for rad/s), so it is refused; a unit in a name that imuavar does not
    know is refused unless --units says what it is (read as deg/s it would be silently 57x low)."""
    from test_read_bags import write_bag

    n, fs = 3000, 100.0
    rng = np.random.default_rng(4)
    rad = 1e-3 * np.sqrt(fs) * rng.normal(size=(n, 1))  # 1e-3 rad/s/sqrt(Hz)

    def log(name, unit):
        path = tmp_path / name
        np.savetxt(path, np.column_stack([np.arange(n) / fs, rad]), delimiter=",", header=f"time,gx [{unit}]",
                   comments="", fmt="%.9g")
        return str(path)

    def error(*args):
        assert main(["analyze", *args, "--out", str(tmp_path / "o"), "--force"]) == 1
        err = capsys.readouterr().err.split("\r")[-1].strip()  # after a bag reader's progress bar
        assert err.startswith("imuavar: error:") and "\n" not in err
        return err

    stated, unknown = log("stated.csv", "rad/s"), log("unknown.csv", "rad/sec")
    assert ("--units gyro=rad/s: the file already states gx's unit (rad/s, column 'gx [rad/s]'), read and "
            "converted to deg/s; drop --units") in error(stated, "--units", "gyro=rad/s")
    assert ("column 'gx [rad/sec]' states the unit 'rad/sec', which is not a gyro unit imuavar knows (rad/s, "
            "deg/s, deg/h); pass --units gyro=... to say what it is") in error(unknown)
    t_ns = 1_700_000_000_000_000_000 + np.arange(n, dtype=np.int64) * 10_000_000
    bag = write_bag(tmp_path / "rec.bag", "ros1", t_ns, np.tile(rad, 3), rng.normal(size=(n, 3)) * 0.02)
    assert "already states gx's unit (rad/s (REP 103), topic /imu/data" in error(str(bag), "--units", "gyro=rad/s")

    def density(path, *flags):
        assert main(["analyze", path, "--out", str(tmp_path / "ok"), "--force", "--json", *flags]) == 0
        return json.loads(capsys.readouterr().out)["axes"]["gx"]["si"]["N"]["value"]

    # the same samples either way: N in rad/s/sqrt(Hz), the package's SI unit
    assert density(stated) == pytest.approx(density(unknown, "--units", "gyro=rad/s"), rel=1e-12)
    assert density(stated) == pytest.approx(1e-3, rel=0.05)  # the 3,000-sample fit's N, 5 % ~ 3 se


def test_a_folder_holding_another_inputs_outputs_is_not_replaced_silently(tmp_path, capsys, monkeypatch):
    """Two logs of the same name land in the same default folder (imuavar-out/unit/): the second is refused
    unless --force, naming the first; the same log again replaces its own outputs, as before."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "A").mkdir()
    (tmp_path / "B").mkdir()
    first = _write_log(tmp_path / "A" / "unit.csv", n=1500, seed=1)
    second = _write_log(tmp_path / "B" / "unit.csv", n=1500, seed=2)
    assert main(["analyze", str(first), "--method", "slopes"]) == 0
    assert main(["analyze", "A/unit.csv", "--method", "slopes"]) == 0  # the same file, named another way
    capsys.readouterr()
    assert main(["analyze", str(second), "--method", "slopes"]) == 1
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.endswith(f"imuavar-out/unit holds the outputs of another input, {first}; "
                                            "choose another --out, or pass --force to replace them")
    manifest = tmp_path / "imuavar-out" / "unit" / ".imuavar-outputs.json"
    assert json.loads(manifest.read_text())["input"] == str(first)  # the first log's outputs, untouched
    assert main(["analyze", str(second), "--method", "slopes", "--force"]) == 0
    assert json.loads(manifest.read_text())["input"] == str(second)


def test_a_record_too_short_and_a_closed_pipe(tmp_path, capsys):
    tiny = tmp_path / "tiny.csv"
    tiny.write_text("time,ax,gx\n" + "".join(f"{k / 100:.2f},{0.1 * (k % 3)},{0.2 * (k % 2)}\n" for k in range(10)))
    assert main(["analyze", str(tiny), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err.strip()
    assert err == (f"imuavar: error: {tiny}: 10 samples; an Allan variance with its confidence band needs at least "
                   "30 (a record of minutes to hours, to reach the bias instability)")
    # stdout's reader gone before the summary is printed (| head): the exit code of SIGPIPE, no error message
    log = _write_log(tmp_path / "log.csv", n=3000)
    run = subprocess.Popen([sys.executable, "-m", "imuavar", "analyze", str(log), "--json", "--out",
                            str(tmp_path / "p")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    run.stdout.close()
    assert run.wait(timeout=300) == 141 and "Broken pipe" not in run.stderr.read()
    assert (tmp_path / "p" / "summary.json").exists()


def test_a_doubt_about_the_units_reaches_every_output(tmp_path, capsys):
    """An accelerometer log in g read as m/s^2, or raw counts read as units, makes every imu.yaml value wrong by
    a constant factor: the console's warning is also the first lines of imu.yaml and noise_terms.md, in the same
    words, marks every row of noise_terms.csv and is summary.json's unit_doubts."""
    log = _write_log(tmp_path / "log.csv")
    data = np.loadtxt(log, delimiter=",", skiprows=1)
    in_g = data.copy()
    in_g[:, 1:4] /= 9.80665
    counts = np.column_stack([data[:, 0], np.round(data[:, 1:4] / 9.80665 * 16384),
                              np.round(data[:, 4:] * 131 * 100)])
    for name, rows, fmt, doubt in (("g.csv", in_g, "%.9g", "# UNITS? static accelerometers: mean magnitude"),
                                   ("counts.csv", counts, ["%.6f"] + ["%d"] * 6, "raw sensor counts?")):
        path = tmp_path / name
        np.savetxt(path, rows, delimiter=",", header="time_s,ax,ay,az,gx,gy,gz", comments="", fmt=fmt)
        assert main(["analyze", str(path), "--out", str(tmp_path / f"o-{name}")]) == 0
        printed = capsys.readouterr().out
        out = tmp_path / f"o-{name}"
        first = (out / "imu.yaml").read_text().splitlines()[0]
        assert first.startswith("# UNITS? ") and doubt in first and first[len("# UNITS? "):] in printed
        assert (out / "noise_terms.md").read_text().startswith(f"{first[2:]}\n\n")
        table = pd.read_csv(out / "noise_terms.csv", keep_default_na=False)
        assert table["fit"].str.contains("UNITS?", regex=False).all()
        doubts = json.loads((out / "summary.json").read_text())["unit_doubts"]
        assert f"# UNITS? {doubts[0]}" == first


def _white_gyro(path, seed, n=6000, fs=100.0):
    """One gyro axis of white rate noise, 0.01 deg/s/sqrt(Hz): N is its only term."""
    rng = np.random.default_rng(seed)
    np.savetxt(path, np.column_stack([np.arange(n) / fs, 0.01 * np.sqrt(fs) * rng.normal(size=n)]), delimiter=",",
               header="time_s,gx", comments="", fmt="%.9g")
    return path


def test_a_term_not_resolved_is_marked_on_the_console_in_the_files_and_on_the_plot(tmp_path, capsys):
    from imuavar.fit._results import UNRESOLVED_MEANING

    # seed 1: besides N (30 standard errors from 0) the fit keeps Q and B at < 2 standard errors (none is in
    # the data); they must never be printed as plain results
    log = _white_gyro(tmp_path / "white.csv", seed=1)
    assert main(["analyze", str(log), "--out", str(tmp_path / "o")]) == 0
    printed = capsys.readouterr().out
    svg = (tmp_path / "o" / "adev_gyro.svg").read_text()  # the legend's text is in the file (svg.fonttype)
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    quoted = summary["axes"]["gx"]["quoted"]
    weak = [name for name, rows in quoted.items() if "not resolved: " in rows[0]["note"]]
    assert sorted(weak) == ["B", "Q"]
    rows = {line.split("|")[2].strip(): line for line in printed.splitlines() if line.startswith("| gx ")}
    for name in weak:
        doubt = quoted[name][0]["note"].split("; ")[-1]
        assert doubt.startswith("not resolved: ") and doubt.endswith(" standard errors from 0 (< 2)")
        assert rows[name].rstrip(" |").endswith(doubt)  # the console row, in its fit column
        md = [line for line in (tmp_path / "o" / "noise_terms.md").read_text().splitlines()
              if line.startswith(f"| gx | {name} |")]
        assert md and all(doubt in line for line in md)
        assert f"gx {name} alone: {doubt}".replace("<", "&lt;") in svg  # its line on the plot, labelled
    assert "not resolved" not in rows["N"] and "gx N alone" not in svg
    assert printed.count(f"({UNRESOLVED_MEANING})") == 1  # what the mark means, once, after the table
    assert "terms the data do not support" not in printed  # the printed ones are not all supported
    # seed 5: only N is kept, nothing to mark, no legend
    assert main(["analyze", str(_white_gyro(tmp_path / "w5.csv", seed=5)), "--out", str(tmp_path / "o5")]) == 0
    printed = capsys.readouterr().out
    assert "not resolved" not in printed and "| fit |" not in printed


def test_slope_read_off_intervals_say_they_omit_the_read_offs_bias(tmp_path, capsys):
    from imuavar.fit._results import READOFF_INTERVAL_NOTE

    log = _write_log(tmp_path / "log.csv")
    assert main(["analyze", str(log), "--out", str(tmp_path / "o"), "--method", "slopes"]) == 0
    printed = capsys.readouterr().out
    assert printed.count(f"(--method slopes, every term read: {READOFF_INTERVAL_NOTE})") == 1  # once, for the method
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    read = [rows[0] for axis in summary["axes"].values() for rows in axis["quoted"].values()
            if rows[0]["value"] is not None]  # strict JSON: a term not read is null
    assert read and all(row["note"].endswith(f"; {READOFF_INTERVAL_NOTE}") for row in read)
    # a term not read says why, not what an interval it does not have omits
    assert all(READOFF_INTERVAL_NOTE not in rows[0]["note"] for axis in summary["axes"].values()
               for rows in axis["quoted"].values() if rows[0]["value"] is None)
    # the default fit's intervals are not read-offs: no such line
    assert main(["analyze", str(log), "--out", str(tmp_path / "w")]) == 0
    assert "--method slopes" not in capsys.readouterr().out
