"""Strict JSON, the one way imuavar writes it (summary.json, fleet_summary.json, ``--json``, manifests, results).

JSON has no NaN or infinity: Python's `json` writes them as bare ``NaN``/``Infinity`` tokens that jq, JavaScript
and strict parsers reject. A number the data do not determine (a noise term not resolved, an interval withheld)
is written as ``null`` instead.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np


def plain(value: Any) -> Any:
    """``value`` as JSON types: containers as dicts (string keys) and lists, NumPy scalars and arrays as Python
    numbers and lists, and every non-finite float as None (``null``).

    Examples
    --------
    >>> plain({"N": np.float64(0.5), "K": float("nan"), "tau": np.array([1.0, np.inf])})
    {'N': 0.5, 'K': None, 'tau': [1.0, None]}
    """
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


def dumps(value: Any, **kwargs: Any) -> str:
    """`json.dumps` of `plain` ``value``, strict (``allow_nan=False``: a NaN left anywhere is an error, not a
    bare token); ``kwargs`` as for `json.dumps` (``indent``, ``sort_keys``).

    Examples
    --------
    >>> dumps({"value": float("nan"), "unit": "deg/h"}, sort_keys=True)
    '{"unit": "deg/h", "value": null}'
    """
    return json.dumps(plain(value), allow_nan=False, **kwargs)
