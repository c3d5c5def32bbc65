"""Monte Carlo validation of the default fit on records with real sensor effects (issue 11).

Each scenario is a `imuavar.sensor_effects.SensorEffects` with known truth: one effect at a time on a common
base sensor (an ADIS16405-like gyroscope: N = 0.035 deg/s/sqrt(Hz), B = 60 deg/h, K = 1.36e-3 deg/s/sqrt(s),
so that white noise meets the bias-instability floor at 10 s and that floor meets the rate random walk at
200 s: a record of 10,000 s resolves all three), and
random combinations of effects and coefficients across the consumer-to-tactical range (the white/flicker and
flicker/random-walk crossovers drawn log-uniformly, so the curve's shape varies as much as real sensors'). For
every record the default analysis runs (`imuavar.fit._auto.fit_real`: spectral features out, window by the
leave-out rule, Gauss-Markov by the likelihood-ratio test, misfit rule), and N, B, K are compared with the
truth (N the filtered and aliased white noise the output carries, `SensorEffects.white_noise`).

Per scenario and term: the median relative error (a term not found counts as 100 %), the fraction of fits that
found it, the coverage of the 68 % intervals (dropped term: [0, upper bound]) with its binomial standard error
at 68 % (``sqrt(0.68 * 0.32 / n)``), how often the misfit rule fired, and the z score of the truth, (truth - value)
over the interval's half on its side: its median (a bias) and robust spread (intervals too narrow when > 1).
The random combinations are also split by whether the record holds a Gauss-Markov hump (the truth's, not the
fit's): a hump the likelihood-ratio test cannot see is the one effect the curve does not identify.
Targets (issue 11): median N within 3 %, B within 15 %, K within 30 %, coverage 60-76 %. 320 records per row
(binomial standard error 2.6 %) make the coverage verdict of the whole table mean something: a calibrated 68 %
interval passes all 24 single-effect cells (8 scenarios x N, B, K) with probability 0.958 on 320 records, 0.52 on
160, 0.002 on 40 (exact binomial); 320 is the first multiple of 160 at which it reaches 95 % (docs/realfit-notes.md
section 5).

Usage: ``make validate-real`` or ``python scripts/validate_real_effects.py [--seeds 320] [--random 320]
[--first-seed 0] [--n 1000000] [--jobs 2] [--out figures/...] [--from-raw]``; ``--first-seed`` starts every
scenario's seeds there (fresh records for confirming a choice made on the committed seeds 0-319)
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from imuavar import allan_variance
from imuavar.checks import find_spikes, remove_spikes
from imuavar.fit._auto import fit_real
from imuavar.report import write_table
from imuavar.sensor_effects import DecimationFilter, Resonance, SensorEffects, Sinusoid, Spikes
from imuavar.simulate import NoiseModel

REPO = Path(__file__).resolve().parents[1]
FS = 100.0
TERMS = ("N", "B", "K")
TARGET = {"N": 0.03, "B": 0.15, "K": 0.30}
COVERAGE = (0.60, 0.76)
BASE = NoiseModel(N=0.035, B=0.035 / math.sqrt(10.0) / 0.6643, K=0.035 / math.sqrt(10.0) * math.sqrt(3.0 / 200.0))
ADIS_FILTER = DecimationFilter.bartlett(8, 8)


def scenarios() -> dict[str, SensorEffects]:
    """The single-effect scenarios on the base sensor."""
    sd = BASE.N * math.sqrt(FS)
    # a line whose AVAR peak (0.525 * amplitude**2 at tau = 0.66 s) is twice the white noise's there
    line_amp = math.sqrt(2.0 * BASE.N**2 / 0.66 / 0.525)
    return {
        "ideal": SensorEffects(BASE),
        "bartlett filter": SensorEffects(BASE, ADIS_FILTER),
        "butterworth filter": SensorEffects(BASE, DecimationFilter.lowpass(20.0, 1000.0, 10, order=2)),
        "filter + quantum": SensorEffects(BASE, ADIS_FILTER, quantum=0.8 * sd),
        "sinusoid 0.56 Hz": SensorEffects(BASE, lines=(Sinusoid(0.56, line_amp),)),
        "resonance 20 Hz": SensorEffects(BASE, resonances=(Resonance(20.0, 0.6 * sd, q=10.0),)),
        # a hump at 20 s, a decade before the rate random walk takes over (a hump at the B/K crossover is
        # indistinguishable from a larger K on the curve alone: see docs/realfit-notes.md)
        "gauss-markov hump": SensorEffects(NoiseModel(N=BASE.N, B=BASE.B, K=BASE.K, gm_sigma=1.5 * BASE.B,
                                                      gm_tau=20.0)),
        "spikes": SensorEffects(BASE, spikes=Spikes(10, 50.0 * sd, width=3)),
    }


def random_sensor(rng: np.random.Generator) -> SensorEffects:
    """Random coefficients (consumer to tactical shapes) and a random subset of effects."""
    n_coef = 10 ** rng.uniform(-3.5, -1.3)                 # 0.0003-0.05 u/sqrt(Hz)
    t_nb = 10 ** rng.uniform(0.0, 1.5)                     # white/flicker crossover 1-30 s
    b_coef = n_coef / math.sqrt(t_nb) / 0.664
    t_bk = t_nb * 10 ** rng.uniform(0.8, 1.3)              # flicker/random-walk crossover 6-20x later
    k_coef = 0.664 * b_coef * math.sqrt(3.0 / t_bk)
    sd = n_coef * math.sqrt(FS)
    gm = rng.random() < 0.3
    noise = NoiseModel(N=n_coef, B=b_coef, K=k_coef, gm_sigma=(rng.uniform(0.5, 2.0) * b_coef) if gm else 0.0,
                       gm_tau=10 ** rng.uniform(1.3, 2.7) if gm else 0.0)
    kind = rng.integers(4)
    filt = [None, DecimationFilter.bartlett(int(2 ** rng.integers(2, 5)), 8),
            DecimationFilter.lowpass(float(rng.uniform(10.0, 45.0)), 1000.0, 10, order=int(rng.integers(1, 3))),
            DecimationFilter.average(int(rng.integers(2, 9)))][kind]
    lines = ()
    if rng.random() < 0.4:
        f0 = 10 ** rng.uniform(-1.0, 1.0)
        tau_peak = 0.37 / f0
        amp = math.sqrt(rng.uniform(0.3, 3.0) * n_coef**2 / tau_peak / 0.525)
        lines = (Sinusoid(f0, amp),)
    res = (Resonance(float(rng.uniform(10.0, 40.0)), float(rng.uniform(0.2, 0.8)) * sd, q=10.0),) \
        if rng.random() < 0.3 else ()
    quantum = float(rng.uniform(0.2, 1.5)) * sd if rng.random() < 0.5 else 0.0
    spikes = Spikes(int(rng.integers(1, 20)), 50.0 * sd, width=int(rng.integers(1, 4))) if rng.random() < 0.3 \
        else None
    return SensorEffects(noise, filt, quantum=quantum, lines=lines, resonances=res, spikes=spikes)


def one(task: tuple[str, int, int]) -> list[dict]:
    """Simulate and fit one record; one row per term."""
    name, seed, n = task
    if name == "random":
        sensor = random_sensor(np.random.default_rng([seed, 11]))
        stream = [seed, 11]
    else:
        sensor = scenarios()[name]
        stream = [seed, list(scenarios()).index(name)]
    # every scenario draws its own realisations, so pooled rows are independent records
    rec = sensor.simulate(n, FS, np.random.SeedSequence(stream))
    y = rec.y
    spikes = find_spikes(y)
    if spikes.index.size:
        y = remove_spikes(y, spikes)
    res = allan_variance(y, FS, "log")
    fit = fit_real(res, y, None)
    truth = sensor.truth(FS)
    rows = []
    for term in TERMS:
        t = fit.fit.terms[term]
        true = truth[term]
        found = math.isfinite(t.value)
        rows.append({"scenario": name, "seed": seed, "term": term, "truth": true, "value": t.value, "low": t.low,
                     "high": t.high, "found": found, "rel_error": abs(t.value / true - 1.0) if found else 1.0,
                     "covered": bool(math.isfinite(t.high) and t.low <= true <= t.high),
                     "misfit": fit.misfit.misfit, "tau_min": fit.window.tau_min, "gm": fit.window.gauss_markov,
                     "n_features": len(fit.features.features), "spikes_found": int(spikes.index.size),
                     "spikes_true": int(rec.spike_index.size), "hump": bool(sensor.noise.gm_sigma > 0)})
    return rows


def _z_scores(g: pd.DataFrame) -> np.ndarray:
    """(truth - value) over the interval's half on the truth's side: standard normal if the 68 % intervals
    are right. Its median shows a bias, its robust spread (MAD x 1.4826) intervals too narrow (> 1) or wide."""
    value, truth = g["value"].to_numpy(float), g["truth"].to_numpy(float)
    half = np.where(truth > value, g["high"].to_numpy(float) - value, value - g["low"].to_numpy(float))
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (truth - value) / half
    return z[np.isfinite(z)]


def summarise(raw: pd.DataFrame) -> pd.DataFrame:
    """One row per scenario and term, the random combinations with and without a Gauss-Markov hump, and the
    pooled single-effect scenarios ("each effect")."""
    single = raw[~raw["scenario"].isin(["ideal", "random"])].assign(scenario="each effect (pooled)")
    rand = raw[raw["scenario"] == "random"]
    split = rand.assign(scenario=np.where(rand["hump"], "random, with a hump", "random, without a hump"))
    rows = []
    for (name, term), g in pd.concat([raw, split, single]).groupby(["scenario", "term"], sort=False):
        med = float(g["rel_error"].median())
        cov = float(g["covered"].mean())
        z = _z_scores(g)
        rows.append({"scenario": name, "term": term, "n_fits": len(g), "median_rel_error": med,
                     "target": TARGET[term], "found_fraction": float(g["found"].mean()), "coverage_68": cov,
                     "coverage_se": math.sqrt(0.68 * 0.32 / len(g)),
                     "z_median": float(np.median(z)) if z.size else math.nan,
                     "z_spread": float(1.4826 * np.median(np.abs(z - np.median(z)))) if z.size else math.nan,
                     "misfit_rate": float(g["misfit"].mean()), "median_tau_min": float(g["tau_min"].median()),
                     "meets_target": bool(med <= TARGET[term]),
                     "coverage_ok": bool(COVERAGE[0] <= cov <= COVERAGE[1])})
    return pd.DataFrame(rows)


def _single_thread() -> None:
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)  # small matrices: a threaded BLAS only waits for busy cores


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=320, help="records per single-effect scenario")
    parser.add_argument("--random", type=int, default=320, help="records of random combinations")
    parser.add_argument("--first-seed", type=int, default=0, help="first seed of every scenario")
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--only", default=None, help="comma-separated scenario names")
    parser.add_argument("--out", type=Path, default=REPO / "figures" / "real_effects_validation.csv")
    parser.add_argument("--from-raw", action="store_true",
                        help="only summarise the records of an earlier run (<out>_raw.csv) again")
    args = parser.parse_args(argv)
    raw_path = args.out.with_name(args.out.stem + "_raw.csv")
    if args.from_raw:
        _write(summarise(pd.read_csv(raw_path)), args.out)
        return 0
    names = list(scenarios()) if args.only is None else args.only.split(",")
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    tasks = [(name, seed, args.n) for name in names if name != "random" for seed in seeds]
    if args.only is None or "random" in names:
        tasks += [("random", seed, args.n) for seed in range(args.first_seed, args.first_seed + args.random)]
    t0 = time.time()
    rows: list[dict] = []
    with ProcessPoolExecutor(max_workers=args.jobs, initializer=_single_thread) as pool:
        for out in pool.map(one, tasks, chunksize=4):
            rows.extend(out)
            pd.DataFrame(rows).to_csv(args.out.with_name(args.out.stem + "_raw.csv"), index=False)
    raw = pd.DataFrame(rows)
    raw.to_csv(raw_path, index=False)
    _write(summarise(raw), args.out)
    print(f"{len(tasks)} records in {time.time() - t0:.0f} s")
    return 0


def _write(table: pd.DataFrame, out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    write_table(table, out.parent, out.stem)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    print(f"wrote {out} and {out.with_suffix('.md').name}")


if __name__ == "__main__":
    sys.exit(main())
