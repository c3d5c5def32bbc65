"""Writing a notebook's outputs as files: tables as CSV and Markdown, numbers as JSON.

Committed outputs carry floats to `SIGNIFICANT_DIGITS` significant digits (CSV tables, the merged
``figures/results.json``) and Markdown tables to 4: enough for any result here (the most precise, a Monte Carlo
spread, is known to a few per cent), and few enough that last-bit differences between machines (another CPU's SIMD
kernels, another BLAS) do not change a committed file.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import _json

#: Significant digits of the floats in committed CSV tables and in ``figures/results.json``.
SIGNIFICANT_DIGITS = 6


def _format_cell(value: Any, digits: int) -> str:
    if isinstance(value, (float, np.floating)):
        if math.isnan(value):
            return "NaN"
        return f"{value:.{digits}g}"
    return str(value)


def to_markdown(table: pd.DataFrame, *, digits: int = 4, index: bool = False) -> str:
    """A GitHub-flavoured Markdown table of ``table``, floats to ``digits`` significant digits."""
    frame = table.reset_index() if index else table
    header = [str(c) for c in frame.columns]
    rows = [[_format_cell(v, digits) for v in row] for row in frame.itertuples(index=False)]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def write_table(table: pd.DataFrame, directory: str | Path, name: str, *, digits: int = 4,
                index: bool = False, formats: tuple[str, ...] = ("csv", "md"), preamble: str = "") -> tuple[Path, ...]:
    """Write ``table`` as ``directory/name.csv`` (`SIGNIFICANT_DIGITS`) and ``directory/name.md`` (``digits``);
    return the paths.

    ``formats`` chooses which of the two are written; ``preamble`` is Markdown written before the Markdown table.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for fmt in formats:
        path = directory / f"{name}.{fmt}"
        if fmt == "csv":
            table.to_csv(path, index=index, float_format=f"%.{SIGNIFICANT_DIGITS}g", lineterminator="\n")
        elif fmt == "md":
            path.write_text(preamble + to_markdown(table, digits=digits, index=index), encoding="utf-8")
        else:
            raise ValueError(f"formats must be 'csv' and/or 'md', got {fmt!r}")
        paths.append(path)
    return tuple(paths)


def round_significant(value: float, digits: int = SIGNIFICANT_DIGITS) -> float:
    """``value`` rounded to ``digits`` significant digits (NaN and infinities unchanged).

    Examples
    --------
    >>> round_significant(0.00039283716128221647)
    0.000392837
    >>> round_significant(43370.31, 2)
    43000.0
    """
    return float(f"{value:.{digits - 1}e}") if math.isfinite(value) else value


#: Rounding-level differences are reported as "at or below" this (`rounding_bound`).
ROUNDING_FLOOR = 1e-12


def rounding_bound(value, floor: float = ROUNDING_FLOOR):
    """An upper bound of a rounding-error magnitude that another machine reproduces: at least ``floor``, else the
    power of ten at or above ``value``.

    A relative difference made of rounding error (1e-16 to 1e-13, say) changes with the CPU's SIMD kernels in every
    digit and even in its order of magnitude (the same EDF comparison gave 1e-12 with AVX-512 and 1e-15 without):
    what is reproducible is that it is at or below ``floor``. Works elementwise on arrays.

    Examples
    --------
    >>> rounding_bound(3.14e-14)
    1e-12
    >>> rounding_bound(0.0)
    1e-12
    >>> rounding_bound(3.14e-9)
    1e-08
    """
    x = np.abs(np.asarray(value, dtype=float))
    with np.errstate(divide="ignore"):
        bound = np.where(x > floor, 10.0 ** np.ceil(np.log10(np.where(x > 0, x, 1.0))), floor)
    return float(bound) if bound.ndim == 0 else bound


def _jsonable(value: Any, digits: int | None = None) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v, digits) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v, digits) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist(), digits)
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if digits is not None:
            value = round_significant(value, digits)
        # NaN/inf are not JSON; keep them visible as strings rather than dropping them.
        return value if math.isfinite(value) else str(value)
    return value


def write_results(results: dict, path: str | Path, *, rounded: bool = False) -> Path:
    """Write numbers as JSON with sorted keys (deterministic for identical inputs).

    With ``rounded``, floats are rounded to `SIGNIFICANT_DIGITS` (the committed ``figures/results.json``); a
    notebook's own results file keeps full precision, which the tests check closed forms against.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # strict JSON as every imuavar writer (`imuavar._json`); a non-finite result stays visible as "nan"/"inf"
    # (the committed figures/results.json and its readers keep that convention; summary.json writes null)
    text = _json.dumps(_jsonable(results, SIGNIFICANT_DIGITS if rounded else None), indent=2, sort_keys=True)
    path.write_text(text + "\n", encoding="utf-8")
    return path


class Timings(list):
    """Wall times of a notebook's steps (a list of ``{"step", "seconds"}`` rows), kept out of its results.

    Examples
    --------
    >>> timings = Timings()
    >>> timings.timed("sum", sum, [1, 2, 3])
    6
    >>> [row["step"] for row in timings]
    ['sum']
    >>> timings.lap("since the start")
    >>> [row["step"] for row in timings]
    ['sum', 'since the start']
    """

    def __init__(self, *, verbose: bool = False) -> None:
        super().__init__()
        self.verbose = verbose
        self._last_lap = time.perf_counter()

    def timed(self, label: str, func: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        """``func(*args, **kwargs)``, its wall time recorded as step ``label`` (printed if ``verbose``)."""
        t0 = time.perf_counter()
        out = func(*args, **kwargs)
        self.add(label, time.perf_counter() - t0)
        return out

    def lap(self, label: str) -> None:
        """Record the wall time (s) since the previous lap (or since this object was made) as step ``label``."""
        now = time.perf_counter()
        self.add(label, now - self._last_lap)
        self._last_lap = now

    def add(self, label: str, seconds: float) -> None:
        """Record a step timed elsewhere."""
        self.append({"step": label, "seconds": seconds})
        if self.verbose:
            print(f"{label}: {seconds:.1f} s", flush=True)

