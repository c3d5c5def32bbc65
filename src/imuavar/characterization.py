"""Characterising a whole IMU log: `characterize` runs the analysis, `Characterization` holds it and writes it.

What ``imuavar analyze`` does, as a library call the notebooks and fleets use too: per axis the Allan variance,
its 68 % confidence band, the noise-term fit, and a list of `Finding` (warnings and notes: the reader's own
warnings, axes that could not be analysed, fits the model does not explain, what the Kalibr file had to
assume) that every output carries and the console prints before the table. `Characterization.write` puts the
outputs (noise_terms.csv/.md, adev_<sensor>.png/.svg, with ``deviation`` ohdev or mdev also
<deviation>_<sensor>.png/.svg, imu.yaml, summary.json) into a folder as a whole
(`imuavar._outdir`): nothing half-written, nothing mixed with another run's, nothing foreign overwritten.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from . import _json
from . import units as _units
from ._axes import AxisProgress, run_axes
from ._columns import as_columns, rate, units_of
from ._threads import axis_workers, can_fork, cores, forked_map, with_single_blas_thread
from .accuracy import ConfidenceIntervals, confidence_intervals
from .accuracy._covariance import kernel_tasks, prefetch_kernel
from .accuracy._noise_id import MIN_AVERAGES
from .avar import AllanResult, allan_variance, cluster_sizes, segmented_avar
from .checks import check_column, check_gravity
from .deviations import DeviationResult, hadamard_variance, modified_allan_variance
from .export import _log_kalibr_yaml, nominal_rate, unit_doubt_lines
from .fit import NoiseFit, fit_noise
from .model import TERMS

__all__ = ["SCHEMA_VERSION", "Characterization", "Finding", "characterize"]

SCHEMA_VERSION = 5
"""Version of summary.json. Versions only add keys: 1 had no ``schema_version``; 2 adds it, ``imuavar_version``,
``findings``, ``skipped_axes``, ``rostopic`` and ``update_rate_hz``; 3 adds per axis ``window`` (the tau range
fitted, what was left out or modelled and why, the misfit verdict: `imuavar.fit.FitWindow.as_dict`),
``misfit``, and top-level ``spikes`` (per axis with spikes: count, first sample indices, whether excluded); 4 adds
``window.n_start_factor`` (N's interval widening for the window start's bias, 1 if none); 5 adds ``unit_doubts``
(the doubts about the data's units that open imu.yaml and noise_terms.md) and is strict JSON (`imuavar._json`): a
number the data do not determine is null (before: a bare NaN token, which jq and JavaScript reject)."""

SENSORS: tuple[str, ...] = ("gyro", "accel")

DEVIATIONS: dict[str, str] = {
    "oadev": "overlapping Allan deviation (the fitted curve)",
    "ohdev": "overlapping Hadamard deviation (blind to a rate ramp)",
    "mdev": "modified Allan deviation (tells white from flicker angle noise)",
}
"""The deviations `characterize` can plot (``imuavar analyze --deviation``); terms are always fitted to the AVAR."""


@dataclass(frozen=True)
class Finding:
    """Something the user must know about a result, printed before it and written with it.

    Attributes
    ----------
    level : {"warning", "note"}
        ``"warning"``: a result is doubtful or missing (an axis left out, a fit the model does not explain).
        ``"note"``: an assumption or a detail (an upper bound written to imu.yaml).
    axis : str or None
        The axis it is about, or None for the whole log.
    message : str
        One line.
    """

    level: Literal["warning", "note"]
    axis: str | None
    message: str

    def __str__(self) -> str:
        return f"{self.axis}: {self.message}" if self.axis else self.message

    def as_dict(self) -> dict[str, Any]:
        return {"level": self.level, "axis": self.axis, "message": self.message}


@dataclass(frozen=True, eq=False)
class Characterization:
    """Result of `characterize`: per-axis curves, bands and fits, findings, and the writers.

    Attributes
    ----------
    source : str
        Where the data came from (file or data set name).
    fs : float
        Sampling frequency, Hz.
    n_samples : int
        Samples per axis.
    columns : tuple of str
        Every input column, analysed or not.
    units : mapping of str to str
        Rate unit of each column (deg/s, m/s^2, ...).
    method, grid : str
        Fitting method (`imuavar.fit.METHODS`) and cluster-size grid.
    results : mapping of str to AllanResult
        Allan variance of each analysed axis.
    bands : mapping of str to ConfidenceIntervals
        68 % chi-squared intervals of each analysed axis (`imuavar.accuracy.confidence_intervals`).
    fits : mapping of str to NoiseFit
        Noise terms of each analysed axis, in its unit.
    skipped : mapping of str to str
        Axes that could not be analysed, with the reason (also a warning in `findings`).
    findings : tuple of Finding
        Warnings and notes, in the order the console prints them.
    rostopic : str or None
        The IMU's ROS topic for imu.yaml (None: a placeholder is written and said so).
    kalibr_yaml : str or None
        The imu.yaml text, or None when it cannot be written (a note says why).
    deviation : str
        The deviation plotted (`DEVIATIONS`): ``"oadev"`` is the fitted Allan curve itself.
    spikes : mapping of str to mapping
        Axes with spike samples: ``count``, ``index`` (the first 100 sample indices), ``excluded``
        (`imuavar.checks.check_column`).
    deviations, deviation_bands : mapping of str to DeviationResult and ConfidenceIntervals
        For ``"ohdev"`` or ``"mdev"``: that deviation of each analysed axis and its 68 % band (empty for
        ``"oadev"``).
    unit_doubts : tuple of str
        Doubts about the data's units (the reader's raw-count warning, the gravity check): each opens imu.yaml
        and noise_terms.md (`imuavar.export.unit_doubt_lines`) and marks noise_terms' rows.
    """

    source: str
    fs: float
    n_samples: int
    columns: tuple[str, ...]
    units: Mapping[str, str]
    method: str
    grid: str
    results: Mapping[str, AllanResult]
    bands: Mapping[str, ConfidenceIntervals]
    fits: Mapping[str, NoiseFit]
    skipped: Mapping[str, str]
    findings: tuple[Finding, ...]
    rostopic: str | None = None
    kalibr_yaml: str | None = field(default=None, repr=False)
    deviation: str = "oadev"
    deviations: Mapping[str, DeviationResult] = field(default_factory=dict, repr=False)
    deviation_bands: Mapping[str, ConfidenceIntervals] = field(default_factory=dict, repr=False)
    spikes: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    unit_doubts: tuple[str, ...] = ()

    @property
    def warnings(self) -> tuple[Finding, ...]:
        """The findings of level ``"warning"``."""
        return tuple(f for f in self.findings if f.level == "warning")

    def _spike_label(self, col: str) -> str:
        s = self.spikes.get(col)
        if not s:
            return ""
        return f"{s['count']} spike sample(s) " + ("replaced (--exclude-spikes)" if s["excluded"] else "kept")

    def sensors(self) -> dict[str, list[str]]:
        """Analysed axes by sensor kind, ``{"gyro": [...], "accel": [...]}`` (kinds without axes left out)."""
        out: dict[str, list[str]] = {}
        for col in self.fits:
            out.setdefault(_units.sensor_kind(self.units[col]), []).append(col)
        return {kind: out[kind] for kind in SENSORS if kind in out}

    def table(self, units: Literal["input", "si", "quoted"] = "quoted"):
        """Noise terms of every axis as one tidy DataFrame (axis first); a left-out axis has NaN rows.

        The last column, ``fit``, marks the rows of a fit the model does not describe (`misfit_label`), of a
        term the data do not resolve (`imuavar.fit.Term.doubt`), of an axis with spikes, and every row when the
        data's units are in doubt (`unit_doubts`).
        """
        import pandas as pd

        frames = []
        units_mark = "UNITS? (see noise_terms.md)" if self.unit_doubts else ""
        for col in self.columns:
            if col in self.fits:
                fit = self.fits[col]
                frame = fit.to_frame(units)
                marks = ["; ".join(x for x in (misfit_label(fit, term), fit.terms[term].doubt, self._spike_label(col),
                                               units_mark) if x) for term in frame["term"]]
                frames.append(frame.assign(axis=col, fit=marks))
            elif col in self.skipped:
                note = f"axis not analysed: {self.skipped[col]}"
                frames.append(pd.DataFrame([{"term": t, "value": math.nan, "low": math.nan, "high": math.nan,
                                             "unit": "", "method": self.method, "tau_min": math.nan,
                                             "tau_max": math.nan, "note": note, "axis": col,
                                             "fit": "not analysed"} for t in TERMS]))
        table = pd.concat(frames, ignore_index=True)
        return table[["axis"] + [c for c in table.columns if c != "axis"]]

    def summary(self, outputs: Sequence[str] = ()) -> dict[str, Any]:
        """The summary.json document (`SCHEMA_VERSION`): rates, per-axis terms in SI and quoted units, findings.

        ``axes`` -> axis -> ``si`` / ``quoted`` -> term -> ``value`` (and ``unit``, intervals), top-level
        ``fs_hz``, ``n_samples`` and ``notes`` (every finding as a line) keep the layout of schema 1.
        """
        from . import __version__

        return {
            "schema_version": SCHEMA_VERSION, "imuavar_version": __version__,
            "source": self.source, "fs_hz": self.fs, "n_samples": self.n_samples,
            "duration_s": self.n_samples / self.fs, "method": self.method, "grid": self.grid,
            "outputs": sorted(o for o in outputs if o != "summary.json") + (["summary.json"] if outputs else []),
            "axes": {col: _axis_summary(self.fits[col]) for col in self.columns if col in self.fits},
            "skipped_axes": dict(self.skipped),
            "notes": [str(f) for f in self.findings],
            "findings": [f.as_dict() for f in self.findings],
            "rostopic": self.rostopic,
            "spikes": {col: dict(v) for col, v in self.spikes.items()},
            "unit_doubts": list(self.unit_doubts),
            "update_rate_hz": None if self.kalibr_yaml is None else nominal_rate(self.fs),
        }

    def figures(self) -> dict[str, Any]:
        """One matplotlib figure per sensor kind (``"gyro"``, ``"accel"``): curves, bands, fitted model, terms."""
        from .plotting import plot_adev_fit

        figs = {}
        for kind, cols in self.sensors().items():
            label = {c: c + (f" ({self._spike_label(c)})" if c in self.spikes else "") for c in cols}
            figs[kind] = plot_adev_fit({label[c]: self.results[c] for c in cols},
                                       {label[c]: self.fits[c] for c in cols},
                                       bands={label[c]: (self.bands[c].adev_low, self.bands[c].adev_high)
                                              for c in cols}, unit=self.units[cols[0]])
        return figs

    def deviation_figures(self) -> dict[str, Any]:
        """For ``deviation`` ohdev or mdev, one figure per sensor kind: that deviation with its 68 % band, and
        the Allan deviation dashed for comparison; empty for oadev (`figures` draws the Allan curve)."""
        import matplotlib.pyplot as plt

        from .plotting import plot_deviation

        figs = {}
        for kind, cols in self.sensors().items():
            cols = [c for c in cols if c in self.deviations]
            if not cols:
                continue
            fig, ax = plt.subplots(figsize=(7, 4.8), constrained_layout=True)
            for i, col in enumerate(cols):
                band = self.deviation_bands[col]
                plot_deviation(self.deviations[col], ax=ax, labels=[col], low=band.dev_low, high=band.dev_high,
                               unit=self.units[col], style="o-", lw=1, color=f"C{i}")
                ax.loglog(self.results[col].tau, self.results[col].adev, "--", lw=0.8, color=f"C{i}",
                          label=f"{col} Allan deviation")
            ax.legend(fontsize=7, ncol=2)
            ax.set_title(f"{DEVIATIONS[self.deviation]} (points, 68 % band); Allan deviation dashed", fontsize=8)
            figs[kind] = fig
        return figs

    def write(self, out_dir: str | os.PathLike[str], force: bool = False) -> list[Path]:
        """Write every output into ``out_dir`` as a whole (`imuavar._outdir.write_folder`); return the paths.

        noise_terms.csv/.md, adev_<sensor>.png/.svg, <deviation>_<sensor>.png/.svg (for ``deviation`` ohdev
        or mdev), imu.yaml (when both sensors were analysed) and summary.json replace this folder's earlier
        imuavar outputs together. A folder holding other files is refused unless ``force``; another run writing
        into the same folder at the same time is refused.

        Examples
        --------
        >>> import tempfile
        >>> from imuavar.simulate import mpu9250
        >>> sim = mpu9250(2**13, 100.0, seed=2)
        >>> result = characterize(sim.data[:, [0, 3]], sim.fs, columns=("ax", "gx"), source="simulation")
        >>> [p.name for p in result.write(Path(tempfile.mkdtemp()) / "out")][-2:]
        ['imu.yaml', 'summary.json']
        """
        import matplotlib.pyplot as plt

        from ._outdir import Staging, write_folder
        from .plotting import freeze_layout, savefig
        from .report import write_table

        def write(stage) -> None:
            table = self.table("quoted")
            for fmt in ("csv", "md"):
                with stage.file(f"noise_terms.{fmt}"):
                    write_table(table, stage.root, "noise_terms", formats=(fmt,),
                                preamble="".join(f"{line}\n\n" for line in unit_doubt_lines(self.unit_doubts)))
            named = [(f"adev_{kind}", fig) for kind, fig in self.figures().items()]
            named += [(f"{self.deviation}_{kind}", fig) for kind, fig in self.deviation_figures().items()]
            files = [f"{name}.{fmt}" for name, _ in named for fmt in ("png", "svg")]

            def render(item) -> None:
                name, fig = item
                scratch = Staging(stage.root, stage.target)  # its error messages; the names are kept below
                layout = freeze_layout(fig)  # one layout for both formats, each written in its own stage file
                for fmt in ("png", "svg"):
                    with scratch.file(f"{name}.{fmt}"):
                        savefig(fig, stage.root, name, formats=(fmt,), layout=layout)

            try:  # drawing holds the GIL: the figures are drawn in processes side by side
                forked_map(render, named, cores())
            finally:
                for _, fig in named:
                    plt.close(fig)
            for name in files:
                with stage.file(name):
                    pass
            if self.kalibr_yaml is not None:
                with stage.file("imu.yaml") as path:
                    path.write_text(self.kalibr_yaml, encoding="utf-8")
            summary = self.summary([*stage.names, "summary.json"])
            with stage.file("summary.json") as path:
                path.write_text(_json.dumps(summary, indent=2, sort_keys=True) + "\n", encoding="utf-8")

        return write_folder(out_dir, write, force=force, source=self.source)


@with_single_blas_thread  # its matrices are tens of cluster sizes: threads only wait (`imuavar._threads`)
def characterize(data, fs: float | None = None, *, columns: Sequence[str] | None = None,
                 units: Mapping[str, str] | None = None, method: str = "wls", grid: str = "log",
                 per_decade: int = 10, tau_min: float | None = None, tau_max: float | None = None,
                 rostopic: str | None = None, source: str | None = None, progress: bool = False,
                 deviation: str = "oadev", exclude_spikes: bool = False,
                 gauss_markov: bool | None = None) -> Characterization:
    """Allan variance, confidence band and noise terms of every axis of an IMU log, with findings.

    Parameters
    ----------
    data : pandas.DataFrame or array_like, shape (n_samples, n_axes)
        Rate samples. A DataFrame from `imuavar.data` (columns among ``ax ay az gx gy gz``) brings its own
        ``attrs``: ``fs``, ``units``, ``source``, ``topic`` and the reader's ``warnings`` (list of str, each
        becomes a warning finding). An array needs ``columns``.
    fs : float, optional
        Sampling frequency in Hz; default ``data.attrs["fs"]``.
    columns : sequence of str, optional
        Column names of an array (e.g. ``("ax", "ay", "az", "gx", "gy", "gz")``).
    units : mapping of str to str, optional
        Rate unit of each column; default ``data.attrs["units"]``, else deg/s for ``g*`` and m/s^2 for ``a*``
        columns (`imuavar.data.UNITS`).
    method : {"wls", "slopes", "minimum"}
        Noise-term fitter (`imuavar.fit.fit_noise`).
    grid : str
        Cluster-size grid (`imuavar.avar.cluster_sizes`): ``"log"``, ``"octave"``, ``"all"``, ...
    per_decade : int
        Cluster sizes per decade of the ``"log"`` grid.
    tau_min, tau_max : float, optional
        Fit only tau within these bounds (s), e.g. above a sensor's internal filter.
    rostopic : str, optional
        The IMU's ROS topic for imu.yaml; default ``data.attrs.get("topic")``.
    source : str, optional
        A name for the data in the outputs; default ``data.attrs.get("source")`` or ``"data"``.
    progress : bool
        Show a progress bar over the axes (tqdm, on stderr).
    gauss_markov : bool, optional
        A first-order Gauss-Markov (exponentially correlated) term: None lets the likelihood-ratio test decide
        per axis, True fits it on every axis (a hump known to be there that a record shorter than about ten
        correlation times cannot show; ``--gauss-markov on``), False never (``method="wls"`` only).
    exclude_spikes : bool
        Replace spike samples (`imuavar.checks.find_spikes`) by their running median before the analysis
        (``--exclude-spikes``); either way they are reported with their sample indices, and a static
        accelerometer triad far from 1 g is a warning (`imuavar.checks.check_gravity`).
    deviation : {"oadev", "ohdev", "mdev"}
        Also compute and plot the overlapping Hadamard (``"ohdev"``, blind to a rate ramp) or the modified
        Allan deviation (``"mdev"``) of every axis, with its band, on the same grid (`DEVIATIONS`). The noise
        terms are fitted to the Allan variance either way. The modified variance costs O(n) per size, so with
        ``grid="all"`` it is computed on the log grid (a note says so).

    Returns
    -------
    Characterization

    Raises
    ------
    ValueError
        No axis could be analysed (each axis' reason is given), a bad ``fs``, ``columns`` or tau range.

    Examples
    --------
    >>> from imuavar.simulate import mpu9250
    >>> sim = mpu9250(2**13, 100.0, seed=2)
    >>> data = sim.data[:, [0, 3, 5]].copy()
    >>> data[:, 2] = 0.0  # a dead gz channel
    >>> result = characterize(data, sim.fs, columns=("ax", "gx", "gz"), method="slopes")
    >>> sorted(result.fits), result.skipped["gz"][:8]
    (['ax', 'gx'], 'constant')
    >>> result.findings[0].level, result.findings[0].axis
    ('warning', 'gz')
    """
    from .avar import GRIDS
    from .fit import METHODS

    if method not in METHODS:
        raise ValueError(f"--method must be one of {', '.join(METHODS)}, got {method!r}")
    if isinstance(grid, str) and grid not in GRIDS:
        raise ValueError(f"--grid must be one of {', '.join(GRIDS)}, got {grid!r}")
    if deviation not in DEVIATIONS:
        raise ValueError(f"--deviation must be one of {', '.join(DEVIATIONS)}, got {deviation!r}")
    if gauss_markov and method != "wls":
        raise ValueError(f"--gauss-markov on needs --method wls (a Gauss-Markov term has no {method} read-off)")
    dev_grid = "log" if (deviation == "mdev" and isinstance(grid, str) and grid == "all") else grid
    frame_attrs, values, cols, n_rows = as_columns(data, columns)
    lazy = hasattr(values[0], "__dask_graph__")  # a zarr store (imuavar.data.open_zarr): every step reads it in blocks
    fs = rate(fs, frame_attrs)
    unit_of = units_of(cols, units if units is not None else frame_attrs.get("units"))
    if rostopic is None:
        rostopic = frame_attrs.get("topic")
    source = source if source is not None else str(frame_attrs.get("source", "data"))
    if n_rows < MIN_AVERAGES:  # the band's noise identification needs them at the shortest tau
        raise ValueError(f"{source}: {n_rows} samples; an Allan variance with its confidence band needs at least "
                         f"{MIN_AVERAGES} (a record of minutes to hours, to reach the bias instability)")
    findings = [Finding("warning", None, str(w)) for w in frame_attrs.get("warnings", []) or []]
    segments = tuple(frame_attrs.get("segments", ()) or ())
    if len(segments) > 1:
        findings.append(Finding("note", None, f"AVAR of {len(segments)} gap-free segments combined with exact term "
                                              "counts (--on-gap segments)"))
        if deviation != "oadev":
            findings.append(Finding("note", None, f"no {deviation} plot: only the Allan variance is combined over "
                                                  "gap-free segments (--on-gap segments)"))
            deviation = "oadev"
    workers = 1 if lazy else axis_workers(n_rows, len(cols))
    kernel_task = []
    if method == "wls" and len(segments) <= 1 and grid in ("log", "octave", "decade") and n_rows >= 5:
        # the fits' covariance kernel depends only on the grid, so it is built beside the first axes' checks and
        # AVAR: in a forked process from now on (its Python loop would stall the axis threads), else as the
        # axis threads' first task, or on its own thread beside a single one
        sizes = cluster_sizes(n_rows, grid, per_decade=per_decade)
        if workers > 1:
            kernel_task = kernel_tasks(sizes, n_rows, fs, fork=can_fork())
        else:
            prefetch_kernel(sizes, n_rows, fs)
    if lazy:  # the spike search's running median and the spectral-line search need a column in memory
        findings.append(Finding("note", None, "a zarr store is analysed in blocks: no spike or gravity check, and "
                                              "the tau window is chosen without the spectral-line search (which "
                                              "needs the samples in memory)"))
        if exclude_spikes:
            raise ValueError("--exclude-spikes needs the samples in memory; it does not apply to a zarr store")
    results, bands, fits, skipped, spikes = {}, {}, {}, {}, {}
    devs, dev_bands = {}, {}
    bar = AxisProgress(len(cols), progress)

    # the spike checks that replace no sample are tasks of their own, after the axes: small pieces of work that
    # keep the cores busy to the end
    apart = not lazy and not exclude_spikes

    def analyse(j: int):
        """One axis: its spike check (unless `apart`), then its AVAR, fit, band and deviation, or the
        ValueError that leaves it out."""
        col, y, checked = cols[j], values[j], (None, None)
        if not lazy and not apart:
            y, *checked = check_column(y, col, exclude_spikes=exclude_spikes)
        return checked, _analysed(col, y)

    def check(j: int):
        return tuple(check_column(values[j], cols[j])[1:])

    def _analysed(col: str, y):
        try:
            first = float(y[0])
            if bool(np.all(y == first)):  # for a lazy (dask) column this is one pass over it
                raise ValueError(f"constant: every sample is {first:g} {unit_of[col]}; there is no noise to "
                                 "characterise (a dead or disconnected channel?)")
            if len(segments) > 1:
                res = segmented_avar(y, fs, segments, grid, per_decade=per_decade)
            else:
                res = allan_variance(y, fs, grid, per_decade=per_decade, progress=progress and lazy)
            fit = fit_noise(res, method=method, unit=unit_of[col], y=None if lazy else y,
                            tau_range=_fit_tau_range(res, tau_min, tau_max), gauss_markov=gauss_markov)
            dev = None
            if deviation != "oadev":
                estimator = hadamard_variance if deviation == "ohdev" else modified_allan_variance
                dev = estimator(y, fs, dev_grid, per_decade=per_decade)
                dev = (dev, confidence_intervals(dev, y=y))
            readoff = fit_noise(res, "slopes", unit=unit_of[col]) if method == "wls" else None
            return res, fit, confidence_intervals(res, y=y), dev, readoff
        except ValueError as exc:
            return exc
        finally:
            bar.update(1)

    tasks = [functools.partial(analyse, j) for j in range(len(cols))]
    tasks += [functools.partial(check, j) for j in range(len(cols))] if apart else []
    outcomes = run_axes(tasks, workers, kernel_task)
    if apart:  # each axis' check joined to its outcome
        axes, checks = outcomes[:len(cols)], outcomes[len(cols):]
        outcomes = [(checked, outcome) for checked, (_, outcome) in zip(checks, axes, strict=True)]
    for col, ((finding, spike), outcome) in zip(cols, outcomes, strict=True):
        if spike is not None:
            spikes[col] = spike
            if not isinstance(outcome, ValueError):  # not analysed: its own warning says so, not "kept in"
                findings.append(Finding(*finding))
    unit_doubts = [str(w) for w in frame_attrs.get("unit_warnings", [])]  # the reader's: raw counts?
    if not lazy:
        gravity = [Finding(*f) for f in check_gravity(values, cols, unit_of)]
        findings += gravity
        unit_doubts += [f.message for f in gravity]
    for col, (_, outcome) in zip(cols, outcomes, strict=True):
        if isinstance(outcome, ValueError):
            skipped[col] = str(outcome)
            findings.append(Finding("warning", col, f"not analysed, left out of the tables, plots and imu.yaml: "
                                                    f"{outcome}"))
            continue
        results[col], fits[col], bands[col], dev, readoff = outcome
        if dev is not None:
            devs[col], dev_bands[col] = dev
        findings += _fit_findings(col, fits[col])
        if readoff is not None:
            findings += _readoff_check(col, fits[col], readoff)
    bar.close()
    if dev_grid != grid and devs:
        findings.append(Finding("note", None, "mdev is plotted on the log grid: the modified variance costs O(n) "
                                              "per cluster size, O(n**2) on --grid all"))
    thinned = sorted({n for f in fits.values() for n in f.notes if n.startswith("fitted at ")})
    findings += [Finding("note", None, f"noise terms {n}") for n in thinned]
    if not fits:
        reasons = "; ".join(f"column {c}: {r}" for c, r in skipped.items())
        if len(set(skipped.values())) == 1:
            raise ValueError(f"column {next(iter(skipped))}: {next(iter(skipped.values()))}"
                             + (f" (and the same for {', '.join(list(skipped)[1:])})" if len(skipped) > 1 else ""))
        raise ValueError(f"no axis could be analysed: {reasons}")
    kalibr, kalibr_notes = _log_kalibr_yaml(fits, unit_of, fs, rostopic, skipped, spikes, unit_doubts)
    kalibr_findings = [Finding("note", None, note) for note in kalibr_notes]
    return Characterization(source=source, fs=fs, n_samples=int(n_rows), columns=tuple(cols),
                            units=dict(unit_of), method=method, grid=grid, results=results, bands=bands,
                            fits=fits, skipped=skipped, findings=tuple(findings + kalibr_findings),
                            rostopic=rostopic, kalibr_yaml=kalibr, deviation=deviation, deviations=devs,
                            deviation_bands=dev_bands, spikes=spikes, unit_doubts=tuple(unit_doubts))


# ------------------------------------------------------------------------------------------- pieces
def _fit_tau_range(result: AllanResult, tau_min: float | None, tau_max: float | None
                   ) -> tuple[float, float] | str:
    """The averaging times (s) the noise terms are fitted over: the user's ``--tau-min``/``--tau-max``, else
    ``"auto"`` (`imuavar.fit.fit_noise` finds the range where the model describes the curve)."""
    if tau_min is None and tau_max is None:
        return "auto"
    low = float(tau_min) if tau_min is not None else float(result.tau[0])
    high = float(tau_max) if tau_max is not None else float(result.tau[-1])
    if not low < high:
        raise ValueError(f"--tau-min {low} must be below --tau-max {high} (s)")
    return low, high


def _fit_findings(col: str, fit: NoiseFit) -> list[Finding]:
    """What the user must read before a fit's numbers: where the model does not explain the curve (warning),
    the tau range fitted and what was left out or modelled (notes)."""
    if fit.window is None:
        return [Finding("warning", col, f"the fitted terms do not explain this curve ({note})")
                for note in fit.notes if note.startswith("model misfit")]
    w = fit.window
    out = [Finding("warning", col, message) for level, message in w.findings if level == "warning"]
    out.append(Finding("note", col, f"fitted tau {w.tau_min:.3g}-{w.tau_max:.4g} s ({w.chosen})"
                       + "".join(f"; left out {x}" for x in w.left_out)))
    out += [Finding("note", col, message) for level, message in w.findings
            if level != "warning" and not message.startswith("fitted tau ")]
    return out


def _readoff_check(col: str, fit: NoiseFit, readoff: NoiseFit, factor: float = 2.0) -> list[Finding]:
    """A warning for each term the slope read-off puts more than ``factor`` away from the fit (both resolved)."""
    from .fit._readoff import contradictions

    def resolved(f: NoiseFit) -> dict[str, float]:
        return {t.name: t.value for t in f.term_list if t.name in TERMS and t.resolved}

    out = []
    for name in contradictions(resolved(fit), resolved(readoff), factor):
        t, r = fit.terms[name], readoff.terms[name]
        out.append(Finding("warning", col, f"{name}: the {fit.method} fit ({t.value:.3g} {t.unit}) and the slope "
                                           f"read-off ({r.value:.3g} {r.unit}, read at tau {r.tau_range[0]:.3g}-"
                                           f"{r.tau_range[1]:.3g} s) differ by more than {factor:g}x"))
    return out


def misfit_label(fit: NoiseFit, term: str | None = None) -> str:
    """The mark a fit's rows carry in noise_terms.md/.csv: ``""`` when the model describes the curve, else
    ``"MISFIT: not a result (intervals withheld)"`` or ``"MISFIT: intervals widened by the Birge ratio ..."``;
    the row of ``term`` says what was done to that term's interval (`imuavar.fit.FitWindow.intervals_of`: N's
    may also be widened for the window start's bias)."""
    w = fit.window
    if w is None or not w.misfit:
        return ""
    if w.outside_band:
        return "MISFIT: not a result (intervals withheld)"
    return f"MISFIT: intervals {w.intervals if term is None else w.intervals_of(term)}"


def _axis_summary(fit: NoiseFit) -> dict:
    terms: dict[str, list] = {}
    for t in fit.terms_in("quoted"):
        terms.setdefault(t.name, []).append({"value": t.value, "low": t.low, "high": t.high, "unit": t.unit,
                                             "tau_range_s": list(t.tau_range), "note": t.note})
    si = {t.name: {"value": t.value, "unit": t.unit} for t in fit.terms_in("si")}
    out = {"unit": fit.unit, "quoted": terms, "si": si, "notes": list(fit.notes)}
    if fit.window is not None:
        out["window"] = fit.window.as_dict()
        out["misfit"] = fit.window.misfit
    return out
