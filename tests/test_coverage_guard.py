"""The default fit's 68 % intervals cover the truth about 68 % of the time (slow: `pytest -m slow`).

A smaller run of the real-effects validation (`scripts/validate_real_effects.py`, the same record fit): 40
records per scenario of 400,000 samples at 100 Hz. A calibrated interval covers a record's truth with probability
0.68, so the count over n independent records is binomial, standard error ``sqrt(0.68 * 0.32 / n)`` (7.4 % for 40).
The test fails outside 3 standard errors of 68 % (46-90 % for 40 records): a correct method fails it with
probability 0.3 %, and intervals half as wide as they should be (covering 38 %) cannot pass. The full validation
(1,000,000 samples, 40 records per effect and 80 random combinations, `make validate-real`) is what the
issue's 60-76 % target is judged on; this guards the rule against a change that breaks it.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from validate_real_effects import one  # noqa: E402

RECORDS = 40
SAMPLES = 400_000
TARGET = 0.68
SE = math.sqrt(TARGET * (1.0 - TARGET) / RECORDS)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["ideal", "bartlett filter", "resonance 20 Hz"])
def test_68_percent_intervals_of_n_and_b_cover_the_truth_within_three_standard_errors(scenario):
    rows = [row for seed in range(RECORDS) for row in one((scenario, 1000 + seed, SAMPLES))]
    for term in ("N", "B"):
        covered = [row["covered"] for row in rows if row["term"] == term]
        coverage = sum(covered) / len(covered)
        assert abs(coverage - TARGET) <= 3.0 * SE, (scenario, term, coverage)
