"""Process memory settings for the command line: keep freed memory for reuse instead of unmapping it.

glibc returns a freed block of more than its mmap threshold to the system at once, and trims the heap's top
beyond its trim threshold; an analysis that makes and drops many column-sized temporaries (prefix sums, the
periodogram, the running median) then page-faults every one of them afresh. On `imuavar analyze
mpu9250-sim` (3,240,000 x 6) that was 234,000 page faults and 3.6 s of system time for 15 s of user time;
with the settings below, 66,000 and 0.6 s, for 5 % more peak resident memory. Only the command line sets
them (a library should not change its host process); elsewhere than glibc they are left alone.
"""

from __future__ import annotations

import ctypes

_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_THRESHOLD = -1, -2, -3
_SETTINGS = {
    _M_MMAP_THRESHOLD: 32 * 2**20,  # glibc's largest: blocks up to 32 MiB (a 4-million-sample column) on the heap
    _M_TRIM_THRESHOLD: 512 * 2**20,  # keep up to 512 MiB of freed heap for the next temporaries
    _M_TOP_PAD: 64 * 2**20,  # grow the heap in 64 MiB steps
}


def retain_freed_memory() -> bool:
    """Ask glibc's allocator to keep freed memory for reuse (see the module docstring); False if not glibc.

    Examples
    --------
    >>> isinstance(retain_freed_memory(), bool)
    True
    """
    try:
        libc = ctypes.CDLL("libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    return all(mallopt(param, value) == 1 for param, value in _SETTINGS.items())
