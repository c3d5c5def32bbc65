"""Run every notebook with papermill, keep the executed notebooks as the record, gather the numbers.

Full run (``make reproduce``): each source ``notebooks/src/NN_*.py`` is executed with its default parameters (papermill
injects none) and written, sanitised, to ``notebooks/NN_*.ipynb``; its figures and tables go to ``figures/`` and its
numbers to ``build/results/NN_*.json``, merged into ``figures/results.json`` (sorted keys, floats rounded to
`imuavar.report.SIGNIFICANT_DIGITS`), so two runs write identical files. Wall-clock timings are not results: the
notebooks write them to ``figures/*_timings.*`` only.

Fast run (``make reproduce FAST=1``, a smoke test): papermill injects ``fast=True``; notebooks, figures and results
all go to ``build/fast/``, so a fast run never touches the committed record.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from notebook_record import REPO, execute, record_path, sources  # noqa: E402

#: Committed outputs in figures/ that another command writes.
OTHER_WRITERS = {"fit_validation.csv": "make validate", "real_effects_validation.csv": "make validate-real",
                 "real_effects_validation.md": "make validate-real",
                 "real_effects_validation_raw.csv": "make validate-real"}


def stale_outputs(figures: Path, since: float) -> list[Path]:
    """Files in ``figures`` that a complete run did not write (left over from a renamed or removed output)."""
    return sorted(p for p in figures.iterdir()
                  if p.is_file() and p.stat().st_mtime < since and p.name not in OTHER_WRITERS)


def merge_results(results_dir: Path, ran: list[str], names: list[str], out: Path) -> dict:
    """Update ``out`` with the numbers of the notebooks that ``ran``, keyed by notebook; keep the others'.

    Floats are rounded (`imuavar.report.write_results`) so that last-bit noise does not show; notebooks without a
    source any more are dropped.
    """
    from imuavar.report import write_results

    merged = json.loads(out.read_text()) if out.exists() else {}
    merged.update({name: json.loads((results_dir / f"{name}.json").read_text()) for name in ran})
    merged = {name: merged[name] for name in names if name in merged}
    write_results(merged, out, rounded=True)
    return merged


def run(fast: bool, only: list[str] | None) -> int:
    notebooks = sources()
    if only:
        notebooks = [nb for nb in notebooks if any(key in nb.stem for key in only)]
    if not notebooks:
        print("No notebook sources in notebooks/src/ match: nothing to reproduce.")
        return 0
    build = REPO / "build" / ("fast" if fast else "")
    results_dir = build / "results"
    figures = build / "figures" if fast else REPO / "figures"
    for folder in (results_dir, figures):
        folder.mkdir(parents=True, exist_ok=True)
    started, started_at = time.perf_counter(), time.time()
    for i, source in enumerate(notebooks, 1):
        output = build / "notebooks" / f"{source.stem}.ipynb" if fast else record_path(source)
        print(f"[{i}/{len(notebooks)}] {source.stem} (fast={fast}) -> {output.relative_to(REPO)} ...", flush=True)
        t0 = time.perf_counter()
        parameters = {"fast": True, "figures_dir": str(figures),
                      "results_path": str(results_dir / f"{source.stem}.json")} if fast else None
        execute(source, output, parameters)
        print(f"    done in {time.perf_counter() - t0:.1f} s", flush=True)
    out = figures / "results.json"
    merged = merge_results(results_dir, [s.stem for s in notebooks], [s.stem for s in sources()], out)
    print(f"Wrote {out.relative_to(REPO)} ({len(merged)} notebooks) in {time.perf_counter() - started:.0f} s.")
    if not fast and not only:
        for path in stale_outputs(figures, started_at - 1):
            print(f"warning: {path.relative_to(REPO)} was not written by this run: delete it if no notebook makes it")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="run with the notebooks' fast parameters into build/fast/")
    parser.add_argument("only", nargs="*", help="run only notebooks whose name contains one of these")
    args = parser.parse_args()
    try:
        return run(args.fast, args.only)
    except Exception as exc:  # papermill's PapermillExecutionError names the notebook and cell
        print(f"reproduce failed: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
