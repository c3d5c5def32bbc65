"""pytest plugin for the mutation runs (`scripts/mutate.py`): start each test session with the package's caches
empty and no thread pool inherited.

mutmut collects which tests cover which function in its main process and then forks one child per mutant. A
result cached in the main process (`functools.lru_cache`, a module's ``_CACHE`` dict) is inherited by every
child, so a mutant of a function behind a cache (the AVAR-covariance kernel, `noise_id`'s cluster means) is
never executed and survives. Emptying the caches when each child's session starts makes it run. Likewise
dask's threaded scheduler keeps one thread pool per process: a child inherits the pool object but not its
threads, and its first dask computation waits forever (counted as a timeout, i.e. a false kill). The pool is
dropped so that the child makes its own.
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
    threaded = sys.modules.get("dask.threaded")
    if threaded is not None:
        threaded.default_pool = None
        threaded.pools.clear()
