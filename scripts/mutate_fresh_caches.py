"""pytest plugin for the mutation runs (`scripts/mutate.py`): start each test session with the package's caches empty.

mutmut collects which tests cover which function in its main process and then forks one child per mutant. A
result cached in the main process (`functools.lru_cache`, a module's ``_CACHE`` dict) is inherited by every
child, so a mutant of a function behind a cache (the AVAR-covariance kernel, `noise_id`'s cluster means) is
never executed and survives. Emptying the caches when each child's session starts makes it run.
"""

from __future__ import annotations

import sys


def pytest_sessionstart(session):
    for name, module in list(sys.modules.items()):
        if name != "imuavar" and not name.startswith("imuavar."):
            continue
        for attr, value in list(vars(module).items()):
            if callable(getattr(value, "cache_clear", None)):
                value.cache_clear()
            elif attr.endswith("_CACHE") and isinstance(value, dict):
                value.clear()
