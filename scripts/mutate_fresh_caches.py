"""pytest plugin for the mutation runs (`scripts/mutate.py`): start each test session with the package's caches
empty and no thread pool inherited.

mutmut collects which tests cover which function in its main process and then forks one child per mutant. A
result cached in the main process (`functools.lru_cache`, a module's ``_CACHE`` dict) is inherited by every
child, so a mutant of a function behind a cache (the AVAR-covariance kernel, `noise_id`'s cluster means) is
never executed and survives. Within one session a cache also hides which tests cover a function: a test
that finds the kernel cached by an earlier one never calls the functions that build it, so mutmut does not
list it among their tests, and a mutant it would kill survives. So the caches are emptied before every test
(each child runs the tests listed for its mutant in one session). Likewise
dask's threaded scheduler keeps one thread pool per process: a child inherits the pool object but not its
threads, and its first dask computation waits forever (counted as a timeout, i.e. a false kill). The pool is
dropped so that the child makes its own.
"""

from __future__ import annotations

import sys


def _empty_caches():
    for name, module in list(sys.modules.items()):
        if name != "imuavar" and not name.startswith("imuavar."):
            continue
        for attr, value in list(vars(module).items()):
            if callable(getattr(value, "cache_clear", None)):
                value.cache_clear()
            elif attr.endswith("_CACHE") and isinstance(value, dict):
                value.clear()


def pytest_sessionstart(session):
    _empty_caches()
    threaded = sys.modules.get("dask.threaded")
    if threaded is not None:
        threaded.default_pool = None
        threaded.pools.clear()


def pytest_runtest_setup(item):
    _empty_caches()
