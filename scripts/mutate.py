"""Mutation testing of the core modules with mutmut, one module at a time, each against a focused test selection.

mutmut reads its settings from ``pyproject.toml`` in the directory it runs in and writes its mutated copy to
``mutants/`` there. So each module runs in its own scratch folder, ``build/mutate/<module>/``: a copy of
``src/``, ``tests/`` and ``pyproject.toml`` with a ``[tool.mutmut]`` section naming the files to mutate and the
tests to run. A second run of the same module reuses mutmut's cached verdicts; ``--rerun NAME...`` (or
``--rerun-survivors``) tests those mutants again after the tests changed, ``--fresh`` starts over.

Usage: ``python scripts/mutate.py [MODULE ...] [--fresh] [--rerun-survivors] [--jobs 2]``; with no module, all of
them; ``python scripts/mutate.py MODULE --files FILE ...`` mutates only those files against the module's tests;
``--functions NAME ...`` (with ``--files`` or alone) tests only the mutants of those functions (e.g. the ones changed
since the module's last run; ``_overlapping_sumsq``, ``_CovarianceKernel.build``, or a glob), in plain runs.
Prints, per module, killed / total and the score, and writes ``build/mutate/<module>/survivors.txt`` (each
survivor's diff). The survivors' explanations live in ``tests/MUTATION.md``.
"""

from __future__ import annotations

import argparse
import ast
import difflib
import fnmatch
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BUILD = REPO / "build" / "mutate"
MUTMUT = [sys.executable, "-m", "mutmut"]

# module -> (files to mutate, relative to the repository; test selection: files, nodes or -k/-m arguments)
MODULES: dict[str, tuple[list[str], list[str]]] = {
    "units": (["src/imuavar/units.py"], ["tests/test_units.py"]),
    # the gap and step search behind the timeline lives in _envelope.py
    "timeline": (["src/imuavar/timeline.py", "src/imuavar/_envelope.py"], ["tests/test_timeline.py"]),
    # test_fast_paths.py (5 s) checks the fast routes against their references: noise_id's detrending and
    # lag-1 autocorrelation, the kernel's terms at once, the overlapping sums' blocks formed together
    "accuracy": (["src/imuavar/accuracy/*.py"], ["tests/test_accuracy.py", "tests/test_covariance_kernel.py",
                                                 "tests/test_deviation_accuracy.py", "tests/test_fast_paths.py"]),
    "allm": (["src/imuavar/_allm.py"], ["tests/test_allm.py", "tests/test_properties.py"]),
    "avar": (["src/imuavar/avar.py"], ["tests/test_avar.py", "tests/test_avar_segments.py",
                                       "tests/test_properties.py", "tests/test_fast_paths.py"]),
    # the fit modules that hold formulas and decisions: the weights and the least squares, the slope read-off and
    # its regions, the minimum read-off; test_tau_window.py exercises the read-off regions on real-looking
    # curves. Left out, as each surviving mutant would run them: test_fit.py's 60 s random-curve sweep and its
    # result-container test (3 s, of _results.py, which is not mutated here)
    "fit": (["src/imuavar/fit/_wls.py", "src/imuavar/fit/_slopes.py", "src/imuavar/fit/_readoff.py",
             "src/imuavar/fit/_minimum.py"],
            ["tests/test_fit.py", "tests/test_tau_window.py", "tests/test_auto_fit.py", "tests/test_window_rule.py",
             "--deselect", "tests/test_fit.py::test_coefficients_never_negative_on_random_curves",
             "--deselect", "tests/test_fit.py::test_multi_axis_container_and_frames"]),
    # the chi-squared and gamma tails the fits and intervals use (scipy.special in place of scipy.stats)
    "distributions": (["src/imuavar/_distributions.py"], ["tests/test_distributions.py"]),
    # the automatic tau window (spectral lines, filter term, Gauss-Markov test, misfit rule, the stability step
    # and the start's bias: test_window_stability.py)
    "fit_window": (["src/imuavar/fit/_window.py", "src/imuavar/fit/_auto.py"],
                   ["tests/test_tau_window.py", "tests/test_auto_fit.py", "tests/test_window_rule.py",
                    "tests/test_window_stability.py", "tests/test_fit.py",
                    "--deselect", "tests/test_fit.py::test_coefficients_never_negative_on_random_curves"]),
}


def _toml_list(items: list[str]) -> str:
    return "[" + ", ".join(f'"{item}"' for item in items) + "]"


def workdir(module: str, files: list[str] | None = None, functions: list[str] | None = None) -> Path:
    """``build/mutate/<module>/``, or for a run of only some files ``build/mutate/<module>--<file stems>/`` (its
    own mutmut cache: a narrower ``only_mutate`` in the module's folder would mix two runs' verdicts); a run of
    only some functions adds ``@<function names>`` (its other mutants are marked skipped there)."""
    name = module if not files else module + "--" + "-".join(Path(f).stem.lstrip("_") for f in files)
    if functions:
        name += "@" + "+".join(re.sub(r"[^A-Za-z0-9_.]", "_", f) for f in functions)
    return BUILD / name


def function_of(mutant: str) -> str:
    """The function a mutant name belongs to, as written in the source: ``imuavar.avar.x__sumsq__mutmut_3`` ->
    ``_sumsq``, ``imuavar.fit._wls.xǁ_WlsProblemǁse_at__mutmut_7`` -> ``_WlsProblem.se_at`` (mutmut's mangling)."""
    mangled = mutant.rsplit("__mutmut_", 1)[0].rsplit(".", 1)[-1]
    if mangled.startswith("x\u01c1"):
        return mangled[2:].replace("\u01c1", ".")
    return mangled[2:] if mangled.startswith("x_") else mangled


def _selected(mutant: str, functions: list[str]) -> bool:
    return not functions or any(fnmatch.fnmatchcase(function_of(mutant), f) for f in functions)


def prepare(module: str, fresh: bool, only: list[str] | None = None, functions: list[str] | None = None) -> Path:
    """Lay out ``build/mutate/<module>/`` (sources, tests and a pyproject.toml with the module's mutmut section);
    with ``only``, the files to mutate instead of the module's (the module's test selection)."""
    files, selection = MODULES[module]
    files = list(only) if only else files
    work = workdir(module, only, functions)
    if fresh and work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    for folder in ("src", "tests"):
        shutil.rmtree(work / folder, ignore_errors=True)
        shutil.copytree(REPO / folder, work / folder, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    # tests find the shared reference material beside the repository (conftest.SHARED); mutmut runs them from
    # mutants/, so that folder's parent needs the same neighbour
    shared = REPO.parent / "shared"
    if shared.exists() and not (work / "shared").exists():
        (work / "shared").symlink_to(shared)
    pyproject = (REPO / "pyproject.toml").read_text()
    pyproject += (
        "\n[tool.mutmut]\n"
        'source_paths = ["src"]\n'
        f"only_mutate = {_toml_list(files)}\n"
        f"pytest_add_cli_args_test_selection = {_toml_list(selection)}\n"
        # no doctests of the mutated copy and no cache folder inside it; -x: one failure kills the mutant
        'pytest_add_cli_args = ["-p", "no:cacheprovider", "-x", "-q", "--no-header"]\n'
    )
    (work / "pyproject.toml").write_text(pyproject)
    return work


def _plugin_env() -> dict[str, str]:
    """The environment of a mutmut run: `mutate_fresh_caches` loaded into every pytest session (the children
    forked per mutant must not inherit the main process's caches). Given as PYTEST_PLUGINS, not in
    ``[tool.mutmut]``, so that the cached verdicts of earlier runs stay valid."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO / "scripts"), env.get("PYTHONPATH", "")]))
    env["PYTEST_PLUGINS"] = ",".join(filter(None, ["mutate_fresh_caches", env.get("PYTEST_PLUGINS", "")]))
    return env


def results(work: Path) -> dict[str, str]:
    """mutant name -> status, from ``mutmut results --all true``."""
    out = subprocess.run([*MUTMUT, "results", "--all", "true"], cwd=work, capture_output=True, text=True,
                         check=True).stdout
    found = {}
    for line in out.splitlines():
        match = re.match(r"\s*(\S+): (.+)$", line)
        if match:
            found[match.group(1)] = match.group(2).strip()
    return found


def mutant_diffs(work: Path) -> dict[str, list[str]]:
    """mutant name -> its changed lines ("-old", "+new"), read from the mutated sources in ``mutants/`` (each
    mutant is a copy of its function named ``<function>__mutmut_<k>`` beside ``<function>__mutmut_orig``);
    ``mutmut show`` gives the same, one process (about a second) per mutant."""
    diffs: dict[str, list[str]] = {}
    for meta in (work / "mutants" / "src").rglob("*.py.meta"):
        source = meta.with_suffix("")
        lines = source.read_text().splitlines()
        functions = {node.name: lines[node.lineno - 1: node.end_lineno]
                     for node in ast.walk(ast.parse("\n".join(lines)))
                     if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)}
        module = ".".join(source.relative_to(work / "mutants" / "src").with_suffix("").parts)
        for name in json.loads(meta.read_text())["exit_code_by_key"]:
            local = name[len(module) + 1:]
            original = functions.get(local.rsplit("__mutmut_", 1)[0] + "__mutmut_orig")
            mutant = functions.get(local)
            if original is None or mutant is None:
                continue
            # the def lines differ by the names; compare them with the names taken out
            suffix = "__mutmut_" + local.rsplit("__mutmut_", 1)[1]
            head = [original[0].replace("__mutmut_orig", ""), mutant[0].replace(suffix, "")]
            changed = [] if head[0] == head[1] else ["-" + head[0].strip(), "+" + head[1].strip()]
            changed += [line[0] + line[1:].strip()
                        for line in difflib.unified_diff(original[1:], mutant[1:], lineterm="", n=0)
                        if line[:1] in "+-" and not line.startswith(("---", "+++"))]
            diffs[name] = changed
    return diffs


def reset_verdicts(work: Path, exit_codes: tuple[int, ...], only: tuple[str, ...] = ()) -> int:
    """Forget mutmut's verdict (set it to untested) of every mutant whose exit code is in `exit_codes` (0:
    survived, 33: no tests), or only of those whose name contains one of `only`, so that a plain run tests them
    again. A plain run, unlike ``mutmut run NAME...``, gave trustworthy verdicts (tests/MUTATION.md)."""
    count = 0
    for meta in (work / "mutants" / "src").rglob("*.py.meta"):
        data = json.loads(meta.read_text())
        for name, code in data["exit_code_by_key"].items():
            if code in exit_codes and (not only or any(part in name for part in only)):
                data["exit_code_by_key"][name] = None
                count += 1
        meta.write_text(json.dumps(data, indent=4))
    return count


# mutmut's mutant generation alone (the first steps of `mutmut run`, mutmut 3.8.1), so that a run of some
# functions can mark the others skipped before the plain run that tests the rest
_GENERATE = """
import os
import mutmut.__main__ as m
m.set_mutant_under_test("mutant_generation")
os.makedirs("mutants", exist_ok=True)
m.copy_src_dir(); m.copy_also_copy_files(); m.setup_source_paths(); m.store_lines_covered_by_tests()
m.create_mutants(1)
"""


def skip_others(work: Path, functions: list[str]) -> tuple[int, int]:
    """Mark every untested mutant outside ``functions`` skipped (mutmut's exit code 34), which a plain run leaves
    alone; returns (mutants of the functions, mutants skipped). A plain run, not ``mutmut run NAME...``: the
    named runs recorded survivors that their tests kill (tests/MUTATION.md, faults of the set-up)."""
    subprocess.run([sys.executable, "-c", _GENERATE], cwd=work, check=True, capture_output=True, env=_plugin_env())
    selected = skipped = 0
    for meta in (work / "mutants" / "src").rglob("*.py.meta"):
        data = json.loads(meta.read_text())
        for name, code in data["exit_code_by_key"].items():
            if _selected(name, functions):
                selected += 1
            elif code is None:
                data["exit_code_by_key"][name] = 34
                skipped += 1
        meta.write_text(json.dumps(data, indent=4))
    return selected, skipped


def report(module: str, work: Path, functions: list[str] | None = None) -> tuple[int, int, list[str]]:
    status = {name: s for name, s in results(work).items() if _selected(name, functions or [])}
    killed = sum(1 for s in status.values() if s in ("killed", "timeout"))
    survivors = sorted(name for name, s in status.items() if s not in ("killed", "timeout"))
    diffs = mutant_diffs(work)
    with open(work / "survivors.txt", "w") as out:
        for name in survivors:
            out.write(f"{name}: {status[name]}\n" + "".join(f"    {line}\n" for line in diffs.get(name, [])))
    total = len(status)
    score = 100.0 * killed / total if total else float("nan")
    what = module + (f" ({', '.join(functions)})" if functions else "")
    print(f"{what}: {killed}/{total} killed ({score:.1f} %), {len(survivors)} not killed "
          f"(list and diffs in {work.relative_to(REPO)}/survivors.txt)")
    for name in survivors:
        print(f"    {name}: {status[name]}")
    return killed, total, survivors


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", default=[], metavar="MODULE",
                        help=f"modules to mutate (default: all of {', '.join(MODULES)})")
    parser.add_argument("--fresh", action="store_true", help="discard cached verdicts and start over")
    parser.add_argument("--rerun-survivors", action="store_true",
                        help="test the mutants that survived the last run again (after the tests changed)")
    parser.add_argument("--rerun", nargs="+", default=[], metavar="MUTANT", help="test these mutants again")
    parser.add_argument("--retest-survivors", action="store_true",
                        help="forget the verdicts of the survivors and of mutants without tests, then a plain run "
                             "(trustworthy, unlike --rerun); with --only, those whose name contains a PART")
    parser.add_argument("--only", nargs="+", default=[], metavar="PART", help="with --retest-survivors")
    parser.add_argument("--remap", action="store_true",
                        help="map every test to the functions it calls again (mutmut maps only new tests "
                             "incrementally, so a function added since has no tests: verdict 'no tests')")
    parser.add_argument("--report", action="store_true", help="only print the last run's results")
    parser.add_argument("--jobs", type=int, default=2, help="mutants tested at once (default 2)")
    parser.add_argument("--files", nargs="+", default=[], metavar="FILE",
                        help="mutate only these files (relative to the repository, e.g. the ones changed since the "
                             "module's last run) against the module's tests; one module only; its own folder "
                             "build/mutate/<module>--<stems>/")
    parser.add_argument("--functions", nargs="+", default=[], metavar="NAME",
                        help="test only the mutants of these functions (as in the source: _sumsq, "
                             "_CovarianceKernel.build; globs allowed), the others marked skipped, in plain runs; "
                             "its own folder build/mutate/<module>[--<stems>]@<names>/")
    args = parser.parse_args(argv)
    modules = args.modules or list(MODULES)
    unknown = [m for m in modules if m not in MODULES]
    if unknown:
        parser.error(f"unknown module {unknown[0]!r}; expected one of {', '.join(MODULES)}")
    if args.files:
        if len(modules) != 1:
            parser.error("--files needs exactly one module (whose tests run)")
        missing = [f for f in args.files if not (REPO / f).is_file()]
        if missing:
            parser.error(f"no such file {missing[0]!r} (paths relative to {REPO})")
    if args.functions and len(modules) != 1:
        parser.error("--functions needs exactly one module")
    for module in modules:
        work = workdir(module, args.files, args.functions)
        if not args.report:
            work = prepare(module, args.fresh, args.files, args.functions)
            if args.functions:
                selected, skipped = skip_others(work, args.functions)
                if not selected:
                    parser.error(f"no mutant of {', '.join(args.functions)} in {module}'s files")
                print(f"{module}: {selected} mutants of {', '.join(args.functions)}, {skipped} others skipped")
            if args.remap:
                (work / "mutants" / "mutmut-stats.json").unlink(missing_ok=True)
            if args.retest_survivors and (work / "mutants").exists():
                print(f"{module}: {reset_verdicts(work, (0, 33), tuple(args.only))} verdicts forgotten")
            names = list(args.rerun)
            if args.rerun_survivors and (work / "mutants").exists():
                names += [n for n, s in results(work).items()
                          if s not in ("killed", "timeout", "skipped") and _selected(n, args.functions)]
            if args.rerun_survivors and not names:
                print(f"{module}: no survivors to rerun")
            else:
                with open(work / "mutmut.log", "w") as log:  # mutmut's progress spinner, kept out of the console
                    run = subprocess.run([*MUTMUT, "run", "--max-children", str(args.jobs), *names], cwd=work,
                                         stdout=log, stderr=subprocess.STDOUT, env=_plugin_env())
                if run.returncode != 0:
                    print(f"{module}: mutmut failed (exit {run.returncode}); see {work / 'mutmut.log'}")
                    return run.returncode
        report(module, work, args.functions)
    return 0


if __name__ == "__main__":
    sys.exit(main())
