"""Command line: ``imuavar analyze FILE`` characterises an IMU log (also ``python -m imuavar``)."""

from __future__ import annotations

import argparse
import difflib
import os
import sys
from pathlib import Path
from typing import Sequence

EXAMPLES = """\
examples:
  imuavar analyze mpu6050-static                      a registered data set (see: imuavar datasets)
  imuavar analyze log.csv --fs 200 --out results/     your own CSV log, columns named ax ay az gx gy gz
  imuavar analyze raw.csv --scale mpu6050             raw MPU-6050 counts at the chip's default ranges
  imuavar analyze log.csv --columns AccX=ax,GyrZ=gz --units gyro=rad/s,accel=g
  imuavar analyze log.csv --json | jq .axes.gz        machine-readable summary on stdout
  imuavar analyze adis16405 --tau-min 0.5             fit above a sensor's internal low-pass filter
  imuavar analyze recording.bag --topic /imu/data     a ROS 1 bag (or a ROS 2 bag folder, sqlite3 or mcap)
  imuavar analyze host.csv --on-gap segments          a log with real gaps: AVAR of the gap-free stretches
  imuavar analyze log.csv --deviation ohdev           also the Hadamard deviation (a drifting sensor)
  imuavar analyze log.csv --gauss-markov on           fit a Gauss-Markov hump the record is too short to show
  imuavar analyze unit*.csv --workers 4 --out fleet/  one analysis per file on 4 processes, plus the fleet's spread
  imuavar convert long.csv long.zarr                  a chunked zarr store, then: imuavar analyze long.zarr

Each run writes into --out (default ./imuavar-out/<input name>/, which refuses another input's outputs of the
same name unless --force), replacing its earlier outputs as a whole:
adev_<sensor>.png/.svg (curve, confidence band, fitted terms), with --deviation ohdev|mdev also
ohdev_<sensor>/mdev_<sensor>.png/.svg, noise_terms.csv and .md, imu.yaml (Kalibr), summary.json. Warnings
come first on the console. Errors are one line; --debug shows the traceback.
"""

class CliError(Exception):
    """An error the user can fix; printed as one line without a traceback."""


def _parse_mapping(text: str | None, what: str) -> dict[str, str]:
    if not text:
        return {}
    out = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise CliError(f"--{what}: expected name=value pairs separated by commas, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def _parse_columns(text: str | None) -> list[str] | dict[str, str] | None:
    if not text:
        return None
    if "=" in text:
        return _parse_mapping(text, "columns")
    return [c.strip() for c in text.split(",") if c.strip()]


def _parse_scale(text: str | None) -> str | dict[str, float] | None:
    if not text:
        return None
    if "=" not in text:
        return text
    scale = {}
    for key, value in _parse_mapping(text, "scale").items():
        try:
            scale[key] = float(value)
        except ValueError:
            raise CliError(f"--scale: {key}={value!r} is not a number") from None
    return scale


def _input_units(text: str | None) -> dict[str, str]:
    """The --units mapping, sensor group -> unit, checked against `imuavar.units.RATE_UNITS`."""
    from .units import RATE_UNITS

    out = {}
    for group, unit in _parse_mapping(text, "units").items():
        if group not in ("gyro", "accel"):
            raise CliError(f"--units: unknown sensor group {group!r}; use gyro=... or accel=...")
        known = [u for u, (kind, _) in RATE_UNITS.items() if kind == group]
        if unit not in known:
            raise CliError(f"--units: unknown {group} unit {unit!r}; known: {', '.join(known)}")
        out[group] = unit
    return out


def load_input(source: str, *, fs: float | None, columns, scale, units: dict[str, str], args=None,
               progress: bool | None = None):
    """A registered data set name, a zarr store (lazily) or a log (any format `imuavar.data.read` takes).

    The samples are in the package's units; ``progress`` (default: unless ``--json``) shows the reader's bar.
    """
    from . import data
    from .data import _cli as reader_flags
    from .data._common import unit_factors

    reader_flags.check_topic(source, getattr(args, "topic", None))
    if _is_zarr(source):
        if fs is not None or columns or scale or units:
            raise CliError(f"{source} is a zarr store, which carries its rate and units: --fs, --columns, --scale "
                           "and --units apply when converting (imuavar convert LOG OUT.zarr ...)")
        if args is not None and reader_flags.given(args):
            raise CliError(f"{source} is a zarr store: {', '.join(reader_flags.given(args))} apply when converting "
                           "(imuavar convert LOG OUT.zarr ...)")
        return data.open_zarr(source)
    if source in data.registry():
        if columns or scale or units:
            raise CliError(f"{source} is a registered data set, already in deg/s and m/s^2: --columns, --scale "
                           "and --units apply to CSV files only")
        if args is not None and reader_flags.given(args):
            raise CliError(f"{source} is a registered data set: {', '.join(reader_flags.given(args))} apply to "
                           f"files only")
        frame = data.load(source)
    else:
        path = Path(source)
        if not path.exists():
            names = ", ".join(data.registry())
            raise CliError(f"{source}: no such file, and not a registered data set ({names})")
        frame = reader_flags.read_input(path, args or reader_flags_defaults(), fs=fs, columns=columns, scale=scale,
                                        progress=not getattr(args, "json", False) if progress is None else progress)
    if fs is not None and source in data.registry() and abs(frame.attrs["fs"] - fs) > 1e-9 * fs:
        raise CliError(f"--fs {fs} contradicts the data set's registered rate {frame.attrs['fs']} Hz")
    try:
        factors = unit_factors(source, frame.attrs.get("stated_units", {}), frame.columns, units)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    for col, factor in factors.items():
        frame[col] = frame[col] * factor
    return frame


def _is_zarr(source: str) -> bool:
    path = Path(source)
    return path.is_dir() and ((path / "zarr.json").is_file() or (path / ".zgroup").is_file())


def default_out(source: str) -> Path:
    """``./imuavar-out/<input stem>/``: a log's file name without its suffixes, or a data set's (or folder's) name."""
    stem = Path(source).name
    if Path(source).suffix and not Path(source).is_dir():
        for suffix in (".gz", ".bz2", ".xz", ".zip"):
            stem = stem.removesuffix(suffix)
        stem = Path(stem).stem or stem
    return Path("imuavar-out") / (stem or "data")


def reader_flags_defaults() -> argparse.Namespace:
    """The reader flags at their defaults (for callers of `load_input` without a command line)."""
    parser = argparse.ArgumentParser()
    from .data import _cli as reader_flags

    reader_flags.add_arguments(parser)
    return parser.parse_args([])


def _options(args: argparse.Namespace) -> dict:
    """The flags of one analysis, as plain values (they travel to a fleet's workers)."""
    from .data._cli import READER_FLAGS

    reader = argparse.Namespace(**{attr: getattr(args, attr) for attr in (*READER_FLAGS, "topic", "json")})
    return {"fs": args.fs, "columns": _parse_columns(args.columns), "scale": _parse_scale(args.scale),
            "units": _input_units(args.units), "method": args.method, "grid": args.grid, "tau_min": args.tau_min,
            "tau_max": args.tau_max, "topic": args.topic, "force": args.force, "deviation": args.deviation,
            "exclude_spikes": args.exclude_spikes, "reader": reader,
            "gauss_markov": {"auto": None, "on": True, "off": False}[args.gauss_markov]}


def analyze_to(source: str, out: Path, options: dict, progress: bool = False, out_is_default: bool = False):
    """Read, analyse and write one log into ``out``: a single ``imuavar analyze`` and each file of a fleet.
    ``out_is_default``: ``out`` is the default folder, which another input's outputs there must not silently lose."""
    from . import _outdir
    from ._threads import import_in_background
    from .characterization import characterize

    mine = source if out_is_default else None
    _outdir.check_writable(out, options["force"], mine)
    _outdir.check_creatable(out)  # before the input is read: an unwritable --out fails at once
    import_in_background("imuavar.plotting", after_fork=True)  # matplotlib, for the plots at the end
    frame = load_input(source, fs=options["fs"], columns=options["columns"], scale=options["scale"],
                       units=options["units"], args=options["reader"], progress=progress)
    with _outdir.locked(out):  # another run into the same folder fails now, not after the analysis
        _outdir.check_writable(out, options["force"], mine)
        result = characterize(frame, method=options["method"], grid=options["grid"], tau_min=options["tau_min"],
                              tau_max=options["tau_max"], rostopic=options["topic"], source=source,
                              progress=progress and len(frame) > 200_000, deviation=options["deviation"],
                              exclude_spikes=options["exclude_spikes"], gauss_markov=options["gauss_markov"])
        written = result.write(out, force=options["force"])
    return result, written


def _fleet_one(source: str, out: Path, options: dict):
    return analyze_to(source, out, options)[0]


def analyze(args: argparse.Namespace) -> dict:
    from . import _json
    from .report import to_markdown

    if len(args.files) > 1 or args.workers is not None or args.scheduler is not None:
        return analyze_fleet(args)
    args.file = args.files[0]
    out = Path(args.out) if args.out else default_out(args.file)
    result, written = analyze_to(args.file, out, _options(args), progress=not args.json, out_is_default=not args.out)
    summary = result.summary([p.name for p in written])
    if args.json:  # stdout is the JSON; the findings still reach the console
        for finding in result.findings:
            print(f"{finding.level}: {finding}", file=sys.stderr)
        print(_json.dumps(summary, indent=2, sort_keys=True))
        return summary
    print(f"{args.file}: {result.n_samples:,} samples at {result.fs:g} Hz ({result.n_samples / result.fs:,.0f} s), "
          f"method {args.method}")
    for finding in result.findings:
        print(f"{finding.level}: {finding}")
    shown = ["axis", "term", "value", "low", "high", "unit", "tau_min", "tau_max"]
    table = result.table("quoted")
    printed = table.loc[table["value"].notna()]
    if (printed["fit"] != "").any():  # rows of a misfit or of a term not resolved are marked, never bare
        shown.append("fit")
    print(to_markdown(printed[shown], digits=3))
    for line in _table_legend(result, printed):
        print(f"({line})")
    print(f"(the terms not shown, with why and their upper bounds where fitted, and every term's notes: "
          f"{out / 'noise_terms.md'})")
    print(f"wrote {', '.join(summary['outputs'])} into {out}/")
    return summary


def _table_legend(result, printed) -> list[str]:
    """What the console table's marks mean, once each: a term not resolved (`imuavar.fit.Term.resolved`) and
    the slope read-off's intervals (``--method slopes``), whose every term says it in noise_terms.md."""
    from .fit._results import READOFF_INTERVAL_NOTE, UNRESOLVED_MEANING

    lines = []
    if any(not result.fits[axis].terms[term].resolved for axis, term in zip(printed["axis"], printed["term"])):
        lines.append(UNRESOLVED_MEANING)
    if any(fit.method == "slopes" for fit in result.fits.values()):
        lines.append(f"--method slopes, every term read: {READOFF_INTERVAL_NOTE}")
    return lines


def analyze_fleet(args: argparse.Namespace) -> dict:
    """Several files: one analysis each on a dask.distributed cluster (`imuavar.fleet`), then the fleet's outputs."""
    import functools

    from .fleet import FLEET_FOLDER
    from .fleet import analyze_fleet as run
    from .report import to_markdown

    if args.workers is not None and args.scheduler is not None:
        raise CliError("--workers starts a local cluster and --scheduler uses an existing one: give one of them")
    if args.workers is not None and args.workers < 1:
        raise CliError(f"--workers must be at least 1, got {args.workers}")
    if args.json:
        raise CliError("--json prints one file's summary; with several files read each --out/<name>/summary.json "
                       f"and --out/{FLEET_FOLDER}/fleet_summary.json")
    out = Path(args.out) if args.out else Path("imuavar-out")
    try:
        fleet = run(args.files, functools.partial(_fleet_one, options=_options(args)), out,
                    workers=args.workers if args.scheduler is None else None, scheduler=args.scheduler,
                    progress=True)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    written = fleet.write(out / FLEET_FOLDER, force=args.force) if len(fleet.failed) < len(fleet.units) else []
    def named(unit) -> str:  # the error, naming its file once
        return unit.error if unit.error.startswith(unit.source) else f"{unit.source}: {unit.error}"

    for unit in fleet.units:
        print(f"failed: {named(unit)}" if unit.error else f"{unit.source}: analysed, wrote {out / unit.name}/")
        for line in unit.findings:
            print(f"  {line}")
    if written:
        spread = fleet.spread()
        print(to_markdown(spread[["axis", "term", "unit", "n_units", "n_misfit", "n_unit_doubt", "median", "p05",
                                  "p95"]], digits=3))
        for line in fleet.doubt_lines():
            print(f"warning: {line}")
        print(f"wrote {', '.join(p.name for p in written)} into {out / FLEET_FOLDER}/")
    if fleet.failed:
        raise CliError(f"{len(fleet.failed)} of {len(fleet.units)} files failed: "
                       + "; ".join(named(u) for u in fleet.failed))
    return fleet.summary()


def convert(args: argparse.Namespace) -> dict:
    """A log into a chunked zarr store (`imuavar.data.convert_to_zarr`), for ``imuavar analyze OUT.zarr``."""
    from ._outdir import check_creatable
    from .data import convert_to_zarr
    from .data._cli import check_topic, delimiter_of, time_options
    from .data._read import detect_format

    if _is_zarr(args.log):
        raise CliError(f"{args.log} is already a zarr store (analyse it: imuavar analyze {args.log})")
    if not Path(args.log).exists():
        raise CliError(f"{args.log}: no such file (imuavar convert takes a log file, not a registered data set)")
    check_topic(args.log, args.topic)
    check_creatable(args.out, "output store")
    if args.topic is not None and detect_format(args.log) != "bag":
        raise CliError(f"{args.log}: --topic chooses a bag's IMU topic; a zarr store keeps no ROS topic: pass --topic "
                       f"to imuavar analyze {args.out} for imu.yaml's rostopic")
    store, info = convert_to_zarr(args.log, args.out, fs=args.fs, columns=_parse_columns(args.columns),
                                  scale=_parse_scale(args.scale), units=_input_units(args.units),
                                  time=time_options(args), delimiter=delimiter_of(args),
                                  decimal="," if args.decimal_comma else ".", topic=args.topic,
                                  overwrite=args.force)
    for warning in info["warnings"]:
        print(f"warning: {warning}")
    how = "streamed" if info["streamed"] else "read whole, then written (only CSV logs are streamed)"
    print(f"{args.log}: {info['n_samples']:,} samples of {', '.join(info['columns'])} at {info['fs']:g} Hz, {how} "
          f"-> {store} (analyse it with: imuavar analyze {store})")
    return {"store": str(store), **info}


def datasets(_: argparse.Namespace) -> dict:
    from . import data

    for status in data.available():
        print(f"{status.name:22} {status.kind:10} {status.status:10} {status.path or ''}")
    return {}


class _Parser(argparse.ArgumentParser):
    """An argument parser whose "unrecognized arguments" error suggests the flag that was probably meant."""

    def error(self, message: str):  # type: ignore[override]
        if message.startswith("unrecognized arguments:"):
            known = {flag for p in self._all_parsers() for flag in p._option_string_actions}
            hints = []
            for word in message.split(":", 1)[1].split():
                flag = word.split("=", 1)[0]
                close = difflib.get_close_matches(flag, sorted(known), n=1, cutoff=0.6) if flag.startswith("-") else []
                if close:
                    hints.append(f"{flag}: did you mean {close[0]}?")
            if hints:
                message = f"{message} ({'; '.join(hints)})"
        super().error(message)

    def _all_parsers(self) -> list[argparse.ArgumentParser]:
        found: list[argparse.ArgumentParser] = [self]
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                found.extend(action.choices.values())
        return found


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="imuavar", description="Allan variance characterisation of IMU noise.",
                                     epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--debug", action="store_true", help="show the full traceback on errors")
    sub = parser.add_subparsers(dest="command", required=True)
    a = sub.add_parser("analyze", help="AVAR, noise terms, plots, Kalibr imu.yaml for one log",
                       epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    a.add_argument("files", nargs="+", metavar="file",
                   help="a log (CSV, Parquet, HDF5, .mat, .npy/.npz, ROS 1 bag, ROS 2 bag folder), a zarr store "
                        "(imuavar convert) or the name of a registered data set; several for a fleet")
    a.add_argument("--fs", type=float, help="sampling frequency in Hz (default: from the file's time column/header)")
    a.add_argument("--columns", help="columns to use: ax,gz or renames FileName=ax,...")
    a.add_argument("--units", help="input units if not deg/s and m/s^2: gyro=rad/s|deg/h, accel=g|mg")
    a.add_argument("--scale", help="raw-count preset (mpu6050) or multipliers accel=...,gyro=...,gz=...")
    a.add_argument("--method", default="wls", choices=("wls", "slopes", "minimum"),
                   help="noise-term fitter (default wls; minimum: the paper's BI read-off, B only)")
    a.add_argument("--grid", default="log", choices=("octave", "decade", "log", "all", "variable-time"),
                   help="cluster-size grid (default log)")
    a.add_argument("--deviation", default="oadev", choices=("oadev", "ohdev", "mdev"),
                   help="also plot the overlapping Hadamard (ohdev: blind to a rate ramp) or modified Allan (mdev) "
                        "deviation, as <deviation>_<sensor>.png/.svg; terms are always fitted to the Allan variance")
    a.add_argument("--tau-min", type=float, help="fit only tau >= this (s), overriding the automatic choice of the "
                                                 "tau range the noise model describes")
    a.add_argument("--tau-max", type=float, help="fit only tau <= this (s), overriding the automatic choice")
    a.add_argument("--gauss-markov", choices=("auto", "on", "off"), default="auto",
                   help="first-order Gauss-Markov (exponentially correlated) term: auto lets a likelihood-ratio test "
                        "decide per axis; on fits it on every axis (a hump known to be there, which a record shorter "
                        "than about 10 correlation times cannot show); off never (default: auto)")
    a.add_argument("--exclude-spikes", action="store_true",
                   help="replace spike samples (reported with their sample indices either way) by the running "
                        "median before the analysis; said in every output")
    a.add_argument("--out", help="output folder (default ./imuavar-out/<input name>/); replaced as a whole")
    a.add_argument("--force", action="store_true",
                   help="write into an --out folder that holds files imuavar did not write (they are kept)")
    a.add_argument("--json", action="store_true", help="print the JSON summary to stdout instead of the table")
    from .data import _cli as reader_flags

    reader_flags.add_arguments(a)
    a.add_argument("--workers", type=int, help="analyse the files on a local dask.distributed cluster of this many "
                                               "processes, each into --out/<file stem>/, plus --out/fleet/")
    a.add_argument("--scheduler", help="analyse the files on an existing dask.distributed cluster at this address "
                                       "(tcp://host:8786); its workers must see the files and --out")
    a.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show the full traceback on errors")
    a.set_defaults(func=analyze)
    c = sub.add_parser("convert", help="a log into a chunked zarr store, for logs larger than memory (CSV is "
                                       "streamed; other formats are read whole first)")
    c.add_argument("log", help="the log to convert (as for analyze)")
    c.add_argument("out", help="the zarr store to create, e.g. long.zarr")
    c.add_argument("--fs", type=float, help="sampling frequency in Hz (default: from the file's time column/header)")
    c.add_argument("--columns", help="columns to use: ax,gz or renames FileName=ax,...")
    c.add_argument("--units", help="input units if not deg/s and m/s^2: gyro=rad/s|deg/h, accel=g|mg")
    c.add_argument("--scale", help="raw-count preset (mpu6050) or multipliers accel=...,gyro=...,gz=...")
    c.add_argument("--force", action="store_true", help="replace an existing store")
    reader_flags.add_arguments(c)
    c.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show the full traceback on errors")
    c.set_defaults(func=convert)
    d = sub.add_parser("datasets", help="list the registered data sets and whether a local copy is found")
    d.set_defaults(func=datasets)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from ._memory import retain_freed_memory

    retain_freed_memory()
    try:
        args.func(args)
    except KeyboardInterrupt:
        print("imuavar: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # stdout's reader left (| head): the outputs are written, nothing is left to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # so that the exit's flush is quiet too
        return 141
    except Exception as exc:
        if args.debug:
            raise
        text = str(exc).strip()
        message = " ".join(text.split()) if text else type(exc).__name__
        print(f"imuavar: error: {message}", file=sys.stderr)
        return 1
    return 0


def console() -> int:
    """The ``imuavar`` command and ``python -m imuavar``: `main`, then an exit without the collector's last walk
    over every object the run made (`gc.freeze`: nothing is left to collect in a process that is ending; that
    walk took 0.3-0.5 s after ``imuavar analyze mpu9250-sim``)."""
    import gc

    code = main()
    gc.freeze()
    return code


if __name__ == "__main__":
    sys.exit(console())
