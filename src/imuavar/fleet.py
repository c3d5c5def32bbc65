"""Many logs at once: one `imuavar.characterize` per file on a ``dask.distributed`` cluster, and the fleet's spread.

``imuavar analyze a.csv b.csv ... --workers N`` (a local cluster of N processes) or ``--scheduler ADDRESS`` (an
existing cluster) runs `analyze_fleet`: each file is read, analysed and written into ``--out/<file stem>/`` on a
worker, by the same function a single ``imuavar analyze FILE --out DIR`` runs, so each folder is what a single
run writes. A file that fails is reported with its error and does not stop the others. The fleet's own outputs go
into ``--out/fleet/``: ``fleet_terms.csv``/``.md`` (every unit's noise terms), ``fleet_spread.csv``/``.md`` (per
axis and term: the number of units, the median, the 5th-95th percentile interval and the range; units whose fit
of that axis is a misfit are counted, not pooled) and
``fleet_adev_<sensor>.png``/``.svg`` (every unit's ADEV curves overlaid), plus ``fleet_summary.json``.

A unit whose input unit is in doubt (`imuavar.Characterization.unit_doubts`: raw counts, accelerometers that look
like g) may be off by a constant factor on every axis: its rows in ``fleet_terms`` say ``UNITS?`` in the ``doubt``
column, it is left out of every axis' spread and counted in ``n_unit_doubt``, ``fleet_spread.md`` names it with
its doubts, and ``fleet_summary.json`` holds each unit's ``unit_doubts``, ``misfit_axes`` and ``warnings``.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _json

FLEET_FOLDER = "fleet"
SPREAD_PERCENTILES = (5.0, 95.0)


@dataclass(frozen=True)
class UnitResult:
    """One file of a fleet: what its analysis gave, or why it failed.

    Attributes
    ----------
    source : str
        The file (as given).
    name : str
        Its output folder's name under ``--out`` (the file's stem).
    error : str or None
        One line: why the analysis failed, or None.
    table : pandas.DataFrame or None
        Its noise terms in quoted units (`imuavar.Characterization.table`).
    curves : dict
        Axis -> (tau in s, ADEV in the axis' unit).
    units : dict
        Axis -> unit.
    findings : tuple of str
        Its warnings and notes, as the console prints them.
    unit_doubts : tuple of str
        The findings that doubt its input's unit (`imuavar.Characterization.unit_doubts`).
    """

    source: str
    name: str
    error: str | None = None
    table: Any = None
    curves: Mapping[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    units: Mapping[str, str] = field(default_factory=dict)
    findings: tuple[str, ...] = ()
    unit_doubts: tuple[str, ...] = ()

    @property
    def misfit_axes(self) -> list[str]:
        """The axes whose fit is a misfit (their rows' ``fit`` column says MISFIT)."""
        if self.table is None or "fit" not in self.table:
            return []
        marked = self.table["fit"].fillna("").astype(str).str.contains("MISFIT")
        return list(dict.fromkeys(self.table.loc[marked, "axis"]))


@dataclass(frozen=True)
class Fleet:
    """Every unit's result, in the order the files were given."""

    units: tuple[UnitResult, ...]

    @property
    def failed(self) -> tuple[UnitResult, ...]:
        return tuple(u for u in self.units if u.error is not None)

    def table(self):
        """Noise terms of every analysed unit (one row per unit, axis and term), unit name first; the last column,
        ``doubt``, says ``UNITS?`` on the rows of a unit whose input unit is in doubt."""
        import pandas as pd

        frames = [u.table.assign(unit_name=u.name, doubt="UNITS?" if u.unit_doubts else "")
                  for u in self.units if u.error is None]
        if not frames:
            return pd.DataFrame(columns=["unit_name", "axis", "term", "value", "low", "high", "unit", "doubt"])
        table = pd.concat(frames, ignore_index=True)
        return table[["unit_name"] + [c for c in table.columns if c != "unit_name"]]

    def spread(self):
        """Per axis and term: units with a value, their median, 5th-95th percentile interval and range.

        A unit whose fit of that axis is a misfit (its row's ``fit`` column says MISFIT) is not a result: it is
        left out of the statistics and counted in ``n_misfit``. A unit whose input unit is in doubt (``doubt``
        says ``UNITS?``) may be off by a constant factor: it is left out too and counted in ``n_unit_doubt``
        (a misfit with a unit doubt counts as a unit doubt).
        """
        import pandas as pd

        table = self.table()
        columns = ["axis", "term", "unit", "n_units", "n_misfit", "n_unit_doubt", "median", "p05", "p95", "min",
                   "max"]
        rows = []
        for (axis, term, unit), group in table.groupby(["axis", "term", "unit"], sort=False):
            values = group["value"].to_numpy(dtype=float)
            misfit = (group["fit"].fillna("").astype(str).str.contains("MISFIT").to_numpy()
                      if "fit" in group else np.zeros(values.size, dtype=bool))
            doubt = group["doubt"].to_numpy() != ""
            n_doubt = int((doubt & np.isfinite(values)).sum())
            n_misfit = int((misfit & ~doubt & np.isfinite(values)).sum())
            values = values[np.isfinite(values) & ~misfit & ~doubt]
            if values.size == 0 and n_misfit == 0 and n_doubt == 0:
                continue
            low, high = np.percentile(values, SPREAD_PERCENTILES) if values.size else (np.nan, np.nan)
            rows.append({"axis": axis, "term": term, "unit": unit, "n_units": int(values.size), "n_misfit": n_misfit,
                         "n_unit_doubt": n_doubt, "median": float(np.median(values)) if values.size else np.nan,
                         "p05": float(low), "p95": float(high), "min": float(values.min()) if values.size else np.nan,
                         "max": float(values.max()) if values.size else np.nan})
        return pd.DataFrame(rows, columns=columns)

    def summary(self) -> dict:
        """The fleet_summary.json document: units analysed, failed ones with their errors, each file, and per
        analysed unit its ``unit_doubts``, ``misfit_axes`` and ``warnings`` (as the console prints them)."""
        done = [u for u in self.units if u.error is None]
        return {"units": [u.name for u in done],
                "failed": {u.name: {"source": u.source, "error": u.error} for u in self.failed},
                "sources": {u.name: u.source for u in self.units},
                "doubts": {u.name: {"unit_doubts": list(u.unit_doubts), "misfit_axes": u.misfit_axes,
                                    "warnings": [f for f in u.findings if f.startswith("warning: ")]}
                           for u in done}}

    def doubt_lines(self) -> list[str]:
        """What fleet_spread.md (and the console) say under the spread: each unit left out for a unit doubt,
        with its doubts, and each unit's misfit axes."""
        lines = [f"{u.name}: left out of the spread (n_unit_doubt): UNITS? {' '.join(d.split())}"
                 for u in self.units if u.error is None for d in u.unit_doubts]
        lines += [f"{u.name}: misfit on {', '.join(u.misfit_axes)}, left out of those axes' spread (n_misfit)"
                  for u in self.units if u.error is None and u.misfit_axes and not u.unit_doubts]
        return lines

    def write(self, out_dir: str | os.PathLike[str], force: bool = False) -> list[Path]:
        """Write the fleet table, spread, overlay plots and summary into ``out_dir`` as a whole."""
        import matplotlib.pyplot as plt

        from ._outdir import write_folder
        from .plotting import plot_fleet_adev, savefig
        from .report import write_table

        def write(stage) -> None:
            for name, table in (("fleet_terms", self.table()), ("fleet_spread", self.spread())):
                for fmt in ("csv", "md"):
                    with stage.file(f"{name}.{fmt}") as path:
                        write_table(table, stage.root, name, formats=(fmt,))
                        if name == "fleet_spread" and fmt == "md" and self.doubt_lines():
                            with open(path, "a", encoding="utf-8") as fh:
                                fh.write("\n" + "".join(f"- {line}\n" for line in self.doubt_lines()))
            for kind, curves in self._curves_by_sensor().items():
                fig = plot_fleet_adev(curves, unit=next(iter(next(iter(curves.values())).values()))[2])
                try:
                    for fmt in ("png", "svg"):
                        with stage.file(f"fleet_adev_{kind}.{fmt}"):
                            savefig(fig, stage.root, f"fleet_adev_{kind}", formats=(fmt,))
                finally:
                    plt.close(fig)
            with stage.file("fleet_summary.json") as path:
                path.write_text(_json.dumps(self.summary(), indent=2, sort_keys=True) + "\n", encoding="utf-8")

        return write_folder(out_dir, write, force=force)

    def _curves_by_sensor(self) -> dict[str, dict[str, dict[str, tuple]]]:
        """Sensor kind -> unit name -> axis -> (tau, adev, unit)."""
        from .units import sensor_kind

        out: dict[str, dict[str, dict[str, tuple]]] = {}
        for u in self.units:
            if u.error is None:
                for axis, (tau, adev) in u.curves.items():
                    kind = sensor_kind(u.units[axis])
                    out.setdefault(kind, {}).setdefault(u.name, {})[axis] = (tau, adev, u.units[axis])
        return out


def unit_names(sources: Sequence[str]) -> list[str]:
    """Each file's output folder name (its stem); ValueError if two files share one or one is `FLEET_FOLDER`.

    Examples
    --------
    >>> unit_names(["lot42/unit07.csv", "lot42/unit08.csv.gz", "bags/unit09.bag"])
    ['unit07', 'unit08', 'unit09']
    """
    from .cli import default_out

    names = [default_out(s).name for s in sources]
    seen: dict[str, str] = {}
    for source, name in zip(sources, names):
        if name == FLEET_FOLDER:
            raise ValueError(f"{source}: its output folder would be {FLEET_FOLDER}/, which holds the fleet's own "
                             "outputs; rename the file")
        if name in seen:
            raise ValueError(f"{seen[name]} and {source} would both write into {name}/; rename one, or analyse "
                             "them in separate runs with --out")
        seen[name] = source
    return names


def analyze_fleet(sources: Sequence[str], analyze_one: Callable[[str, Path], Any], out: str | os.PathLike[str], *,
                  workers: int | None = None, scheduler: str | None = None, progress: bool = False) -> Fleet:
    """Run ``analyze_one(source, out / name)`` for every file on a dask.distributed cluster; collect the results.

    Parameters
    ----------
    sources : sequence of str
        The files.
    analyze_one : callable
        Reads, analyses and writes one file into the given folder; returns its `imuavar.Characterization`.
        It runs on the workers, so it must be picklable (a module-level function or a partial of one).
    out : path-like
        The folder holding one subfolder per file.
    workers : int, optional
        Worker processes of a local cluster (one thread each).
    scheduler : str, optional
        Address of an existing cluster's scheduler (``tcp://host:8786``); the workers must see the files and
        ``out`` at the same paths.
    progress : bool
        A progress bar over the files (stderr).

    Returns
    -------
    Fleet
        Every unit in the order given; failed ones carry their error.

    Examples
    --------
    What ``imuavar analyze a.csv b.csv --workers 2 --out lot/`` runs (skipped in the doctests: it starts a
    cluster; tests/test_fleet.py runs it):

    >>> import functools
    >>> from imuavar.cli import _fleet_one, _options, build_parser
    >>> args = build_parser().parse_args(["analyze", "a.csv", "b.csv"])
    >>> fleet = analyze_fleet(["a.csv", "b.csv"], functools.partial(_fleet_one, options=_options(args)), "lot",
    ...                       workers=2)  # doctest: +SKIP
    >>> fleet.spread()[["axis", "term", "n_units", "median", "p05", "p95"]]  # doctest: +SKIP
    """
    from distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    names = unit_names(sources)
    out = Path(out)
    if scheduler is not None:
        client, cluster = Client(scheduler), None
    else:
        cluster = LocalCluster(n_workers=workers or 1, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    results: dict[str, UnitResult] = {}
    try:
        futures = {client.submit(_unit, analyze_one, s, name, str(out / name), pure=False): (s, name)
                   for s, name in zip(sources, names)}
        with tqdm(total=len(futures), desc="files", unit="file", disable=not progress, file=sys.stderr) as bar:
            for future in as_completed(futures):
                source, name = futures[future]
                try:
                    results[name] = future.result()
                except Exception as exc:  # the worker died (out of memory, killed): the other files go on
                    results[name] = UnitResult(source, name, error=_one_line(exc))
                bar.update(1)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return Fleet(tuple(results[name] for name in names))


def _unit(analyze_one: Callable[[str, Path], Any], source: str, name: str, out_dir: str) -> UnitResult:
    """One file on a worker: its analysis and outputs, or its error (never raised: the fleet goes on)."""
    try:
        result = analyze_one(source, Path(out_dir))
    except Exception as exc:
        return UnitResult(source, name, error=_one_line(exc))
    curves = {axis: (np.asarray(res.tau), np.asarray(res.adev)) for axis, res in result.results.items()}
    return UnitResult(source, name, table=result.table("quoted"), curves=curves, units=dict(result.units),
                      findings=tuple(f"{f.level}: {f}" for f in result.findings), unit_doubts=result.unit_doubts)


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__
