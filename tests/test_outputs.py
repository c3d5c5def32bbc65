"""Output safety of imuavar analyze: a run's outputs replace the folder's as a whole or not at all."""

from __future__ import annotations

import errno
import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from imuavar import _outdir
from imuavar.cli import main
from imuavar.report import SIGNIFICANT_DIGITS


def _write_log(path: Path, n: int = 3000, fs: float = 100.0, seed: int = 3, columns=("ax", "gx")) -> Path:
    """A log of white noise; one axis per sensor keeps each run short (every output, imu.yaml included)."""
    rng = np.random.default_rng(seed)
    scale = [0.02 if c[0] == "a" else 0.1 for c in columns]
    rows = np.column_stack([np.arange(n) / fs, rng.normal(size=(n, len(columns))) * scale])
    np.savetxt(path, rows, delimiter=",", header=",".join(("time_s", *columns)), comments="", fmt="%.9g")
    return path


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _consistent(folder: Path) -> dict:
    """The folder is one run's complete set: every listed file present, nothing else, SVGs valid, tables agree."""
    summary = json.loads((folder / "summary.json").read_text())
    present = {p.name for p in folder.iterdir()} - {_outdir.MANIFEST}
    assert present == set(summary["outputs"]), (present, summary["outputs"])
    for svg in folder.glob("*.svg"):
        ET.parse(svg)
    import pandas as pd

    table = pd.read_csv(folder / "noise_terms.csv")
    for axis, doc in summary["axes"].items():
        value = table[(table["axis"] == axis) & (table["term"] == "N")]["value"].iloc[0]
        # the CSV carries imuavar.report.SIGNIFICANT_DIGITS: equal to half a unit in its last digit
        assert value == pytest.approx(doc["quoted"]["N"][0]["value"], rel=0.5 * 10.0 ** (1 - SIGNIFICANT_DIGITS))
    return summary


def _leftovers(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if ".imuavar-tmp-" in p.name or ".imuavar-old-" in p.name)


def test_two_concurrent_runs_never_mix(tmp_path):
    logs = [_write_log(tmp_path / f"log{k}.csv", n=20_000, seed=k) for k in (1, 2)]
    out = tmp_path / "out"
    runs = [subprocess.Popen([sys.executable, "-m", "imuavar", "analyze", str(log), "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for log in logs]
    done = [(r.wait(timeout=600), r.stderr.read()) for r in runs]
    codes = [code for code, _ in done]
    assert 0 in codes, done
    for code, err in done:
        if code != 0:  # the loser is told, in one line, and did not touch the folder
            assert code == 1 and "another imuavar run is writing into" in err and "--out" in err, err
    summary = _consistent(out)
    winners = [str(log) for log, (code, _) in zip(logs, done, strict=True) if code == 0]
    assert summary["source"] in winners
    assert _leftovers(tmp_path) == []


def test_a_run_into_a_locked_folder_fails_at_once_and_changes_nothing(tmp_path, capsys):
    log = _write_log(tmp_path / "log.csv")
    out = tmp_path / "out"
    assert main(["analyze", str(log), "--out", str(out)]) == 0
    before = _snapshot(out)
    with _outdir.locked(out):  # held by this process; the second run is another process
        run = subprocess.run([sys.executable, "-m", "imuavar", "analyze", str(log), "--out", str(out)],
                             capture_output=True, text=True, timeout=600)
    assert run.returncode == 1 and run.stderr.count("\n") == 1
    assert "another imuavar run is writing into" in run.stderr
    assert _snapshot(out) == before


@pytest.mark.parametrize("sensor", ["gyro", "accel"])  # (drawn in this process and in a forked one)
def test_a_write_error_names_the_file_and_keeps_the_old_set(tmp_path, monkeypatch, capsys, sensor):
    from imuavar import _threads, characterization

    monkeypatch.setattr(characterization, "cores", lambda: 2)
    monkeypatch.setattr(_threads, "can_fork", lambda: True)  # (whatever threads earlier tests left)
    log = _write_log(tmp_path / "log.csv")
    out = tmp_path / "out"
    assert main(["analyze", str(log), "--out", str(out)]) == 0
    before = _snapshot(out)
    import imuavar.plotting

    real = imuavar.plotting.savefig

    def disk_full(fig, directory, name, *, formats=("png", "svg"), **kw):
        if formats == ("svg",) and name == f"adev_{sensor}":
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fig, directory, name, formats=formats, **kw)

    monkeypatch.setattr(imuavar.plotting, "savefig", disk_full)
    other = _write_log(tmp_path / "other.csv", seed=9)
    assert main(["analyze", str(other), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"could not write {out.resolve() / f'adev_{sensor}.svg'}: No space left on device" in err
    assert "\n" not in err.strip()
    assert _snapshot(out) == before and _leftovers(tmp_path) == []


def test_figures_drawn_side_by_side_in_processes_are_the_files_drawn_one_by_one(tmp_path, monkeypatch):
    from imuavar import _threads, characterization

    monkeypatch.setattr(_threads, "can_fork", lambda: True)  # (whatever threads earlier tests left)
    log = _write_log(tmp_path / "log.csv", columns=("ax", "ay", "gx", "gz"))
    folders = {}
    for workers in (1, 2):
        monkeypatch.setattr(characterization, "cores", lambda w=workers: w)
        folders[workers] = tmp_path / f"out{workers}"
        assert main(["analyze", str(log), "--out", str(folders[workers]), "--deviation", "ohdev"]) == 0
    one, two = _snapshot(folders[1]), _snapshot(folders[2])
    assert {"adev_gyro.svg", "ohdev_accel.png"} <= set(one) and one == two
    assert json.loads(one["summary.json"])["outputs"] == json.loads(two["summary.json"])["outputs"]


def test_interrupt_while_writing_leaves_the_old_set(tmp_path, monkeypatch, capsys):
    log = _write_log(tmp_path / "log.csv")
    out = tmp_path / "out"
    assert main(["analyze", str(log), "--out", str(out)]) == 0
    before = _snapshot(out)
    import imuavar.report

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(imuavar.report, "write_table", interrupted)
    assert main(["analyze", str(log), "--out", str(out)]) == 130
    assert _snapshot(out) == before and _leftovers(tmp_path) == []


def test_a_folder_with_foreign_files_is_refused_unless_forced(tmp_path, capsys):
    log = _write_log(tmp_path / "log.csv")
    out = tmp_path / "out"
    out.mkdir()
    (out / "noise_terms.csv").write_text("my own table\n")  # a user's file with one of our names
    (out / "notes.txt").write_text("keep me\n")
    assert main(["analyze", str(log), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "holds files imuavar did not write (noise_terms.csv, notes.txt)" in err and "--force" in err
    assert (out / "noise_terms.csv").read_text() == "my own table\n"
    assert main(["analyze", str(log), "--out", str(out), "--force"]) == 0
    assert (out / "notes.txt").read_text() == "keep me\n"
    assert (out / "noise_terms.csv").read_text().startswith("axis,term,")
    # the forced folder's manifest lists our files only; a later run replaces ours and keeps notes.txt
    assert main(["analyze", str(log), "--out", str(out), "--force"]) == 0
    assert (out / "notes.txt").exists() and "notes.txt" not in _outdir.our_files(out)


def test_a_second_run_with_fewer_sensors_replaces_the_whole_set(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["analyze", str(_write_log(tmp_path / "six.csv")), "--out", str(out)]) == 0
    assert {"imu.yaml", "adev_accel.png", "adev_gyro.svg"} <= {p.name for p in out.iterdir()}
    gyro_only = _write_log(tmp_path / "gyro.csv", columns=("gx", "gy"))
    assert main(["analyze", str(gyro_only), "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert not names & {"imu.yaml", "adev_accel.png", "adev_accel.svg"}
    summary = _consistent(out)
    assert sorted(summary["axes"]) == ["gx", "gy"] and _leftovers(tmp_path) == []


def test_out_must_be_a_folder(tmp_path, capsys):
    log = _write_log(tmp_path / "log.csv")
    (tmp_path / "file").write_text("x")
    assert main(["analyze", str(log), "--out", str(tmp_path / "file")]) == 1
    assert "exists and is not a folder" in capsys.readouterr().err


def test_a_folder_written_by_imuavar_0_1_is_ours(tmp_path, capsys):
    # imuavar 0.1 wrote no manifest; its summary.json listed its outputs, which are then replaced as ours
    out = tmp_path / "out"
    out.mkdir()
    (out / "adev_accel.png").write_bytes(b"old plot")
    (out / "summary.json").write_text(json.dumps({"outputs": ["adev_accel.png", "summary.json"], "axes": {},
                                                  "fs_hz": 100.0, "n_samples": 10, "notes": []}))
    gyro_only = _write_log(tmp_path / "gyro.csv", columns=("gx",))
    assert main(["analyze", str(gyro_only), "--out", str(out)]) == 0
    assert not (out / "adev_accel.png").exists() and _consistent(out)["schema_version"] == 5


def test_savefig_lays_out_each_call_and_gives_the_figure_back_its_layout_engine(tmp_path):
    import matplotlib.pyplot as plt
    from PIL import Image

    from imuavar.plotting import freeze_layout, savefig

    fig, ax = plt.subplots(figsize=(4, 3), constrained_layout=True)
    ax.plot([1, 2], [3, 4])
    engine = fig.get_layout_engine()
    savefig(fig, tmp_path, "first", formats=("png",))
    assert fig.get_layout_engine() is engine
    left = ax.get_position().x0
    ax.set_ylabel("a label added after the first save\nover two lines")
    savefig(fig, tmp_path, "second", formats=("png",))
    # the second save laid the figure out again: the axes moved right to make room for the new label
    assert ax.get_position().x0 > left + 0.02
    # with a box from freeze_layout every format is drawn with that one layout, and the engine stays off
    box = freeze_layout(fig)
    savefig(fig, tmp_path, "third", formats=("png",), layout=box)
    assert fig.get_layout_engine() is not engine
    assert Image.open(tmp_path / "third.png").size == Image.open(tmp_path / "second.png").size
    plt.close(fig)


def test_log_axes_are_labelled_in_plain_text_with_the_value_of_each_tick(tmp_path, monkeypatch):
    import matplotlib.pyplot as plt
    from matplotlib import mathtext

    from imuavar.plotting import savefig

    def no_tex(*args, **kwargs):
        raise AssertionError("a tick label went through matplotlib's mathtext parser")

    fig, ax = plt.subplots(figsize=(4, 3))
    ax.loglog([1e-3, 2e4], [3e-5, 0.2])
    ax.set_xlim(1e-3, 2e4)
    monkeypatch.setattr(mathtext.MathTextParser, "parse", no_tex)
    savefig(fig, tmp_path, "plain", formats=("png", "svg"))
    digits = str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789")
    for axis in (ax.xaxis, ax.yaxis):
        labelled = [(tick.get_loc(), tick.label1.get_text()) for tick in axis.get_major_ticks()
                    if tick.label1.get_visible() and tick.label1.get_text()]
        lo, hi = axis.get_view_interval()
        inside = [(loc, text) for loc, text in labelled if lo <= loc <= hi]
        assert len(inside) >= 3
        for loc, text in inside:  # "10⁻³" names the tick at 0.001
            assert text.startswith("10") and float("1e" + text[2:].translate(digits)) == pytest.approx(loc)
    plt.close(fig)


def test_the_lock_files_of_folders_written_inside_are_not_foreign(tmp_path):
    """A fleet writes each unit's folder inside its --out, each with a lock file beside it; a later run into
    that --out lists the unit folders as not imuavar's outputs, not the lock files."""
    def write(stage):
        with stage.file("a.txt") as path:
            path.write_text("1")

    out = tmp_path / "lot"
    for unit in ("unit1", "unit2"):
        _outdir.write_folder(out / unit, write)
    assert sorted(p.name for p in out.iterdir()) == [".unit1.imuavar-lock", ".unit2.imuavar-lock", "unit1", "unit2"]
    assert _outdir.foreign_files(out) == ["unit1", "unit2"]


@pytest.mark.parametrize("command", ["analyze", "convert"])
def test_an_unwritable_out_is_one_line_naming_it_before_the_input_is_read(tmp_path, capsys, command):
    """Bad input: --out /proc/x showed "[Errno 2] No such file or directory: '/proc/.x.imuavar-lock'" after the
    whole analysis (convert: its '.x.zarr.partial-PID' after the first pass)."""
    log = tmp_path / "bad.csv"
    log.write_text("time,gx\n0,1\n0.01,oops\n")  # read first, this would be the error
    (tmp_path / "file").write_text("x")
    before = sorted(p.name for p in tmp_path.iterdir())
    what = "--out" if command == "analyze" else "output store"
    targets = [tmp_path / "file" / "sub" / "out"] + [Path("/proc/imuavar-test")] * Path("/proc/self").exists()
    for out in targets:
        args = ["analyze", str(log), "--out", str(out)] if command == "analyze" else ["convert", str(log), str(out)]
        assert main(args) == 1
        err = capsys.readouterr().err.strip()
        where = tmp_path / "file" if out.parent.parent == tmp_path / "file" else Path("/proc")
        assert err.startswith(f"imuavar: error: {what} {out}: cannot create files in {where} (") and "\n" not in err
        assert err.endswith(f"); choose another {what}")
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_lock_or_staging_folder_that_cannot_be_made_names_out(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(_outdir.OutputNotWritableError) as err:
        with _outdir.locked(tmp_path / "file" / "out"):
            pass
    assert str(err.value).startswith(f"--out {tmp_path / 'file' / 'out'}: cannot create files in {tmp_path / 'file'}")
    with pytest.raises(_outdir.OutputNotWritableError, match=r"^--out .*: cannot create files in .*; choose another "
                                                             r"--out$"):
        _outdir.write_folder(tmp_path / "file" / "out", lambda stage: None)
