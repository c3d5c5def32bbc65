"""Plots: Allan deviation curves, confidence bands, cluster-structure diagrams. The only module using matplotlib."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Rectangle
from matplotlib.ticker import Formatter, LogFormatterMathtext

from .avar import AllanResult

# Deterministic SVG output: fixed id salt, no dates in metadata (so regenerated figures diff cleanly).
_SAVE_RC = {"svg.hashsalt": "imuavar", "svg.fonttype": "none"}


def _freeze_limits(fig: plt.Figure) -> None:
    """Fix each axis' limits at their autoscaled values rounded to `imuavar.report.SIGNIFICANT_DIGITS`.

    Autoscaled limits follow the data to the last bit, and the layout, the ticks and the SVG clip-path ids follow the
    limits: rounded, a last-bit difference in the data (another CPU's SIMD kernels) no longer moves the whole figure.
    """
    from .report import round_significant

    for ax in fig.axes:
        for get, put in ((ax.get_xlim, ax.set_xlim), (ax.get_ylim, ax.set_ylim)):
            put(*(round_significant(float(v)) for v in get()))


def _round_drawn_data(fig: plt.Figure) -> None:
    """Round the coordinates of lines, markers and filled areas to `SIGNIFICANT_DIGITS` (far below a pixel).

    Last-bit differences in the data otherwise shift antialiased pixels and SVG coordinates from one CPU to another.
    """
    from matplotlib.collections import Collection
    from matplotlib.lines import Line2D

    from .report import SIGNIFICANT_DIGITS

    def rounded(values):
        v = np.asarray(values, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = 10.0 ** (SIGNIFICANT_DIGITS - 1 - np.floor(np.log10(np.abs(v))))
            out = np.round(v * scale) / scale
        return np.where(np.isfinite(out) & (v != 0), out, v)

    for ax in fig.axes:
        for line in ax.findobj(Line2D):
            try:
                line.set_data(rounded(line.get_xdata()), rounded(line.get_ydata()))
            except (TypeError, ValueError):  # dates, units: left as they are
                continue
        for coll in ax.findobj(Collection):
            for path in coll.get_paths():
                if path.vertices.size and path.vertices.flags.writeable:
                    path.vertices = rounded(path.vertices)
            offsets = coll.get_offsets()
            if np.size(offsets):
                coll.set_offsets(rounded(offsets))


_SVG_ID = re.compile(r"\b([pmh][0-9a-f]{10})\b")
_SVG_GEOMETRY = re.compile(r'\b(d|x|y|width|height|viewBox|transform)="([^"]*)"')
_LONG_DECIMAL = re.compile(r"-?\d+\.\d{4,}")


def _stable_svg(path: Path) -> None:
    """Make an SVG independent of last-bit differences in the layout: ids numbered in document order instead of
    matplotlib's hashes of full-precision coordinates, and geometry to 1/1000 pt instead of 1/10^6 pt."""
    text = path.read_text(encoding="utf-8")
    ids: dict[str, str] = {}
    for found in re.findall(r'id="([pmh][0-9a-f]{10})"', text):
        ids.setdefault(found, f"{found[0]}{len(ids):010d}")
    text = _SVG_ID.sub(lambda m: ids.get(m.group(1), m.group(1)), text)

    def coarse(attr):
        value = _LONG_DECIMAL.sub(lambda n: f"{float(n.group(0)):.3f}", attr.group(2))
        return f'{attr.group(1)}="{value}"'

    path.write_text(_SVG_GEOMETRY.sub(coarse, text), encoding="utf-8")


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
_MATHTEXT_LABEL = re.compile(r"^\$\\mathdefault\{(.*)\}\$$")
_POWER = re.compile(r"\^\{(-?\d+)\}")


def _plain_label(label: str) -> str:
    """``$\\mathdefault{10^{-3}}$`` (matplotlib's log-axis label) as the plain text ``10⁻³``;
    other labels unchanged."""
    found = _MATHTEXT_LABEL.match(label)
    if found is None:
        return label
    body = _POWER.sub(lambda p: p.group(1).translate(_SUPERSCRIPT), found.group(1))
    return body.replace("\\times", "×").replace("-", "−")


class _PlainLogLabels(Formatter):
    """A log axis' tick labels in the text font with Unicode superscripts (10⁻³), the same text as
    matplotlib's `~matplotlib.ticker.LogFormatterMathtext` labels without its TeX parser (a third of the
    time of drawing a figure); which ticks are labelled is still that formatter's choice."""

    def __init__(self, inner: Formatter):
        self.inner = inner

    def set_axis(self, axis) -> None:
        self.inner.set_axis(axis)

    def set_locs(self, locs) -> None:
        self.inner.set_locs(locs)

    def __call__(self, x, pos=None) -> str:
        return _plain_label(self.inner(x, pos))

    def format_ticks(self, values) -> list[str]:
        return [_plain_label(label) for label in self.inner.format_ticks(values)]

    def format_data_short(self, value) -> str:
        return self.inner.format_data_short(value)


def _plain_tick_labels(fig: plt.Figure) -> None:
    """Give every log axis of ``fig`` that uses matplotlib's mathtext labels plain ones (`_PlainLogLabels`)."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for get, put in ((axis.get_major_formatter, axis.set_major_formatter),
                             (axis.get_minor_formatter, axis.set_minor_formatter)):
                current = get()
                if isinstance(current, LogFormatterMathtext):
                    put(_PlainLogLabels(current))


def freeze_layout(fig: plt.Figure, dpi: float = 150):
    """Lay ``fig`` out once at ``dpi`` and fix that layout; return its tight bounding box (inches).

    The layout engine's positions stay as they are (the engine is switched off), so a save with this box
    (`savefig`'s ``layout``) draws the figure once, instead of laying it out and measuring the tight box again
    as ``bbox_inches="tight"`` does on every save: every format gets the same layout. Laid out at the dpi it is
    saved at, its text is measured once for the layout and the PNG. Log axes get plain-text tick labels
    (``10⁻³``, `_PlainLogLabels`) first.
    """
    _plain_tick_labels(fig)
    screen_dpi = fig.dpi
    fig.set_dpi(dpi)
    try:
        with plt.rc_context(_SAVE_RC):
            fig.draw_without_rendering()
            bbox = fig.get_tightbbox(fig.canvas.get_renderer()).padded(plt.rcParams["savefig.pad_inches"])
    finally:
        fig.set_dpi(screen_dpi)
    # no engine at all (not "none", a placeholder): a save with a fixed box then draws the figure once, where
    # with any engine it draws it twice (once with drawing disabled, for the engine)
    with plt.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
        fig.set_layout_engine(None)
    return bbox


def savefig(fig: plt.Figure, directory: str | Path, name: str, *, formats: Sequence[str] = ("png", "svg"),
            dpi: int = 150, layout=None) -> list[Path]:
    """Write ``fig`` as ``directory/name.<fmt>`` for each format, without timestamps; return the paths.

    First the drawn coordinates and the axes' autoscaled limits are rounded to 6 significant digits; SVG ids are
    numbered in document order and SVG geometry kept to 1/1000 pt; so the files do not change with last-bit
    differences in the data. The figure is laid out once for all ``formats`` (`freeze_layout`) and its layout
    engine restored afterwards; ``layout``, a box `freeze_layout` returned, saves with that layout instead (a
    figure written one format at a time).
    """
    _round_drawn_data(fig)
    _freeze_limits(fig)
    engine = fig.get_layout_engine()
    bbox = freeze_layout(fig, dpi) if layout is None else layout
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    try:
        for fmt in formats:
            path = directory / f"{name}.{fmt}"
            metadata = {"Date": None} if fmt == "svg" else ({"Software": None} if fmt == "png" else None)
            with plt.rc_context(_SAVE_RC):
                fig.savefig(path, format=fmt, dpi=dpi, metadata=metadata, bbox_inches=bbox)
            if fmt == "svg":
                _stable_svg(path)
            paths.append(path)
    finally:
        if layout is None and engine is not None:  # (None: freeze_layout had no engine to switch off)
            fig.set_layout_engine(engine)
    return paths


def plot_adev(result: AllanResult, *, ax: plt.Axes | None = None, labels: Sequence[str] | None = None,
              low: np.ndarray | None = None, high: np.ndarray | None = None, unit: str = "",
              style: str = "-o", **line_kwargs) -> plt.Axes:
    """Log-log Allan deviation against tau, one line per axis, with an optional confidence band.

    Parameters
    ----------
    result : AllanResult
        What `imuavar.allan_variance` returned.
    labels : sequence of str, optional
        One label per axis.
    low, high : ndarray, optional
        Lower and upper ADEV bounds (shaped like ``result.adev``), drawn as a shaded band.
    unit : str
        Unit of the deviation, for the y label (e.g. ``"deg/s"``).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4.2))
    adev = result.adev.reshape(result.m.size, -1)
    lows = None if low is None else np.asarray(low).reshape(adev.shape)
    highs = None if high is None else np.asarray(high).reshape(adev.shape)
    for j in range(adev.shape[1]):
        label = labels[j] if labels is not None else None
        (line,) = ax.loglog(result.tau, adev[:, j], style, ms=3, label=label, **line_kwargs)
        if lows is not None and highs is not None:
            ax.fill_between(result.tau, lows[:, j], highs[:, j], color=line.get_color(), alpha=0.2, lw=0)
    ax.set_xlabel("averaging time τ (s)")
    ax.set_ylabel(f"Allan deviation ({unit})" if unit else "Allan deviation")
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    if labels is not None:
        ax.legend(fontsize=8)
    return ax


def plot_slope_guides(ax: plt.Axes, tau: np.ndarray, anchor: float, *, slopes=(-1, -0.5, 0, 0.5, 1),
                      tau0: float | None = None) -> None:
    """Dashed guide lines of the IEEE Std 952 slopes through ``(tau0, anchor)``, labelled."""
    tau = np.asarray(tau, dtype=float)
    tau0 = float(np.sqrt(tau.min() * tau.max())) if tau0 is None else tau0
    for s in slopes:
        ax.loglog(tau, anchor * (tau / tau0) ** s, "--", lw=0.7, color="0.5")
        ax.annotate(f"{s:+g}", (tau[-1], anchor * (tau[-1] / tau0) ** s), fontsize=7, color="0.4")


def plot_cluster_structure(n: int, m: int, *, overlapping: bool = False, ax: plt.Axes | None = None,
                           max_clusters: int = 8, title: str | None = None) -> plt.Axes:
    """Diagram of how ``n`` samples form clusters of ``m`` (paper Figures 1-2).

    Standard clusters tile the record (``K = floor(n/m)`` clusters, ``K - 1`` differences); overlapping
    clusters start at every sample (``n - m + 1`` clusters, ``n - 2m + 1`` differences of adjacent pairs).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 2.6))
    ax.scatter(np.arange(n), np.zeros(n), s=12, color="k", zorder=3)
    starts = np.arange(0, n - m + 1, 1 if overlapping else m)
    shown = starts[:max_clusters]
    for row, s in enumerate(shown):
        level = 0.5 + row * (0.45 if overlapping else 0.0)
        ax.add_patch(Rectangle((s - 0.4, level), m - 0.2, 0.35, color=f"C{row % 10}", alpha=0.6))
        ax.text(s + m / 2 - 0.5, level + 0.17, f"{row + 1}", ha="center", va="center", fontsize=7)
    k = n // m
    diffs = n - 2 * m + 1 if overlapping else k - 1
    clusters = n - m + 1 if overlapping else k
    ax.set_title(title or (f"{'overlapping' if overlapping else 'standard'} clusters: n = {n}, m = {m}, "
                           f"{clusters} clusters, {diffs} differences"), fontsize=9)
    ax.set_xlim(-1, n)
    ax.set_ylim(-0.5, 0.5 + (len(shown) * 0.45 + 0.5 if overlapping else 1.0))
    ax.set_yticks([])
    ax.set_xlabel("sample index")
    return ax


_LINE_POINTS = 400  # a model line needs no more points than this; a curve at every m has up to n/2


def _line_tau(tau: np.ndarray) -> np.ndarray:
    """``tau``, or about `_LINE_POINTS` log-spaced of them for a dense curve (grid="all")."""
    if tau.size <= _LINE_POINTS:
        return tau
    pick = np.unique(np.round(np.geomspace(1, tau.size, _LINE_POINTS)).astype(np.int64) - 1)
    return tau[pick]


def plot_adev_fit(results: dict, fits: dict, *, bands: dict | None = None, unit: str = "",
                  ax: plt.Axes | None = None) -> plt.Figure:
    """Measured ADEV per axis with its confidence band, the fitted model, and each fitted term alone.

    Parameters
    ----------
    results : dict of str -> AllanResult
        One 1-D result per axis, keyed by axis name.
    fits : dict of str -> NoiseFit
        `imuavar.fit_noise` of each result, same keys. A fit with a `imuavar.fit.FitWindow` is drawn over the
        tau range it fitted (shaded), as fitted (filter term and spectral lines included), dashed and labelled
        "MISFIT, intervals x<Birge ratio>" where they were widened by the Birge ratio (the chi-squared test
        fails), else "MISFIT, not a result" (the model leaves the data's band: intervals withheld). A term
        the data do not resolve (`imuavar.fit.Term.resolved`) is drawn alone dash-dotted, labelled with its
        `imuavar.fit.Term.doubt`; the others dotted.
    bands : dict of str -> (low, high), optional
        ADEV confidence bounds per axis (e.g. from `imuavar.confidence_intervals`).
    unit : str
        Unit of the deviation.
    """
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 4.8), constrained_layout=True)
    else:
        fig = ax.figure
    for i, (name, res) in enumerate(results.items()):
        color = f"C{i}"
        ax.loglog(res.tau, res.adev, "o", ms=3, color=color, label=f"{name} measured")
        if bands and name in bands:
            low, high = bands[name]
            ax.fill_between(res.tau, low, high, color=color, alpha=0.2, lw=0)
        fit = fits[name]
        tau = _line_tau(res.tau)
        window = getattr(fit, "window", None)
        if window is None:
            ax.loglog(tau, np.sqrt(fit.predict(tau)), "-", color=color, lw=1.2, label=f"{name} fit")
        else:
            # the model as fitted (with a filter term and spectral lines) over the tau range fitted, shaded;
            # dashed and labelled when the model does not describe the curve: never drawn as a result
            model = fit.predict(fit.tau)
            label = f"{name} fit" + _misfit_legend(window)
            ax.loglog(fit.tau, np.sqrt(model), "--" if window.misfit else "-", color=color, lw=1.2, label=label)
            ax.axvspan(window.tau_min, window.tau_max, color=color, alpha=0.06, lw=0,
                       label=f"{name} tau range fitted")
        for term, alone in fit.predict_terms(tau).items():  # the model the fit used, term by term
            doubt = fit.terms[term].doubt  # a term the data do not resolve is drawn and labelled as such
            ax.loglog(tau, np.sqrt(alone), "-." if doubt else ":", color=color, lw=0.8,
                      label=f"{name} {term} alone: {doubt}" if doubt else None)
    lowest = min(float(np.nanmin(r.adev[r.adev > 0])) for r in results.values() if np.any(r.adev > 0))
    ax.set_ylim(bottom=lowest / 20)  # term lines far below the data only clutter the plot
    ax.set_xlabel("averaging time τ (s)")
    ax.set_ylabel(f"Allan deviation ({unit})" if unit else "Allan deviation")
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("measured (points, 68 % band), fitted model (line over the shaded tau range fitted; dashed: "
                 "misfit), fitted terms alone (dotted; dash-dot: not resolved)", fontsize=8)
    return fig


def _misfit_legend(window) -> str:
    """The legend's word on a fit the model does not describe: its intervals widened by the Birge ratio, as its
    table rows say, or else not a result (withheld, or a misfit whose intervals nothing widened)."""
    if not window.misfit:
        return ""
    if window.birge_widened:
        return f" - MISFIT, intervals ×{window.birge_factor:.3g} (Birge)"
    return " - MISFIT, not a result"


_DEV_LABELS = {"avar": "Allan deviation", "hvar": "Hadamard deviation", "ohvar": "overlapping Hadamard deviation",
               "mvar": "modified Allan deviation", "tvar": "time deviation", "totvar": "total deviation"}


def plot_deviation(result, *, ax: plt.Axes | None = None, labels: Sequence[str] | None = None,
                   low: np.ndarray | None = None, high: np.ndarray | None = None, unit: str = "",
                   style: str = "-o", **line_kwargs) -> plt.Axes:
    """Log-log deviation of any statistic (ADEV, HDEV, MDEV, TDEV, TOTDEV) against tau, one line per axis.

    Parameters
    ----------
    result : AllanResult or DeviationResult
        Uses ``tau``, ``dev`` and ``statistic`` (an AllanResult is the Allan deviation).
    labels : sequence of str, optional
        One label per axis.
    low, high : ndarray, optional
        Deviation bounds shaped like ``result.dev`` (e.g. ``dev_low``, ``dev_high`` of
        `imuavar.confidence_intervals`), drawn as a shaded band.
    unit : str
        Unit of the input rate (e.g. ``"deg/s"``); the time deviation is labelled in unit*s.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6, 4.2))
    statistic = getattr(result, "statistic", "avar")
    dev = np.asarray(result.dev).reshape(np.size(result.tau), -1)
    lows = None if low is None else np.asarray(low).reshape(dev.shape)
    highs = None if high is None else np.asarray(high).reshape(dev.shape)
    for j in range(dev.shape[1]):
        label = labels[j] if labels is not None else None
        (line,) = ax.loglog(result.tau, dev[:, j], style, ms=3, label=label, **line_kwargs)
        if lows is not None and highs is not None:
            ax.fill_between(result.tau, lows[:, j], highs[:, j], color=line.get_color(), alpha=0.2, lw=0)
    shown = f"{unit}*s" if statistic == "tvar" and unit else unit
    name = _DEV_LABELS.get(statistic, statistic)
    ax.set_xlabel("averaging time τ (s)")
    ax.set_ylabel(f"{name} ({shown})" if shown else name)
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    if labels is not None:
        ax.legend(fontsize=8)
    return ax


def plot_dynamic_adev(result, *, axis: int = 0, ax: plt.Axes | None = None, unit: str = "",
                      time_unit: str = "h", relative: bool = False, cmap: str | None = None,
                      **mesh_kwargs) -> plt.Axes:
    """Heat map of a dynamic Allan deviation: window centre time (x) by tau (y, log), colour log10 ADEV.

    Parameters
    ----------
    result : DynamicAllanResult
        From `imuavar.dynamic_allan_variance`.
    axis : int
        Which input axis to show.
    unit : str
        Unit of the input rate, for the colour bar.
    time_unit : {"s", "min", "h"}
        Unit of the time axis.
    relative : bool
        Colour each window by its ADEV over the median window's at the same tau (log10): a stationary sensor
        is flat, and an event stands out at the taus it affects, whatever the curve's slope.
    cmap : str, optional
        Matplotlib colour map (default "viridis", or the diverging "RdBu_r" when ``relative``).
    **mesh_kwargs
        Passed to `matplotlib.axes.Axes.pcolormesh` (e.g. ``vmin``, ``vmax`` in log10 units, to share a
        colour scale between maps).

    Notes
    -----
    The title states the window, the step and each window's EDF at the shortest and longest tau (white rate
    noise assumed): windows overlap, so neighbouring columns are not independent estimates.
    """
    scale = {"s": 1.0, "min": 60.0, "h": 3600.0}[time_unit]
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4.2), constrained_layout=True)
    adev = result.adev if result.adev.ndim == 2 else result.adev[:, :, axis]
    if relative:
        adev = adev / np.median(adev, axis=0)
    with np.errstate(divide="ignore"):
        values = np.log10(adev.T)
    cmap = cmap or ("RdBu_r" if relative else "viridis")
    mesh_kwargs.setdefault("rasterized", True)  # thousands of cells: keeps the SVG small
    mesh = ax.pcolormesh(result.t / scale, result.tau, values, shading="nearest", cmap=cmap, **mesh_kwargs)
    ax.set_yscale("log")
    ax.set_xlabel(f"window centre ({time_unit})")
    ax.set_ylabel("averaging time τ (s)")
    bar = ax.figure.colorbar(mesh, ax=ax)
    if relative:
        bar.set_label("log10 (ADEV / median window ADEV)")
    else:
        bar.set_label(f"log10 Allan deviation ({unit})" if unit else "log10 Allan deviation")
    edf = result.edf(0)
    ax.set_title(f"window {result.window / result.fs / scale:.3g} {time_unit}, step "
                 f"{result.step / result.fs / scale:.3g} {time_unit}, {result.independent_windows:.1f} "
                 f"independent windows\nEDF per window (white FM) {edf[0]:.0f} at {result.tau[0]:.3g} s to "
                 f"{edf[-1]:.1f} at {result.tau[-1]:.3g} s", fontsize=8)
    return ax


def plot_fleet_adev(curves: dict, *, unit: str = "", max_labels: int = 12) -> plt.Figure:
    """Every unit's Allan deviation overlaid, one panel per axis, with the median curve where the taus agree.

    Parameters
    ----------
    curves : dict
        Unit name -> axis -> ``(tau in s, adev, unit)`` (`imuavar.fleet.Fleet`).
    unit : str
        The ADEV's unit, for the y label.
    max_labels : int
        Units named in the legend at most (beyond it, only the count is).
    """
    axes_names = sorted({a for per_unit in curves.values() for a in per_unit})
    fig, axs = plt.subplots(1, len(axes_names), figsize=(4.2 * len(axes_names), 3.8), squeeze=False, sharey=True)
    for ax, name in zip(axs[0], axes_names):
        lines = [(u, per_unit[name]) for u, per_unit in curves.items() if name in per_unit]
        for i, (u, (tau, adev, _)) in enumerate(lines):
            ax.loglog(tau, adev, lw=0.9, alpha=0.6, label=u if len(lines) <= max_labels else None, color=f"C{i % 10}")
        taus = [np.asarray(t) for _, (t, _, _) in lines]
        if len(lines) > 2 and all(t.shape == taus[0].shape and np.allclose(t, taus[0]) for t in taus):
            ax.loglog(taus[0], np.median([a for _, (_, a, _) in lines], axis=0), "k-", lw=2, label="median")
        ax.set_title(f"{name} ({len(lines)} units)")
        ax.set_xlabel("tau (s)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    axs[0][0].set_ylabel(f"Allan deviation ({unit})" if unit else "Allan deviation")
    fig.tight_layout()
    return fig
