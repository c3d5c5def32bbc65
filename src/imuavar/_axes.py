"""The axes of one log analysed side by side (`imuavar.characterize`): in forked processes where it can fork,
else on threads.

An axis' analysis is mostly Python at its end (the noise identification's cluster loop, the tau window's
search, the fits): on threads the two axes take turns holding the GIL, and a 2-core machine runs at about 1.5
cores (measured on ``imuavar analyze mpu9250-sim``: 5.1-5.3 s on two threads against 3.7-4.0 s in two
processes, the covariance kernel built beforehand). Forked processes share the samples without copying them
and return only each axis' result. The covariance kernel's build, started before them in a process of its own
(`imuavar.accuracy._covariance.kernel_tasks`), reaches every process that needs it.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

from ._threads import can_fork, forked_map, thread_map

__all__ = ["AxisProgress", "run_axes"]


class AxisProgress:
    """A progress bar over the axes (tqdm, on stderr) that only the process which made it draws: an axis
    finished in a forked process is counted when its share comes back (`finish`)."""

    def __init__(self, total: int, enabled: bool):
        self._owner = os.getpid()
        self._bar = None
        if enabled:
            import sys

            from tqdm import tqdm

            self._bar = tqdm(total=total, desc="axes", unit="axis", file=sys.stderr)

    def update(self, n: int = 1) -> None:
        if self._bar is not None and os.getpid() == self._owner:
            self._bar.update(n)

    def close(self) -> None:
        """Count the axes finished elsewhere, then close the bar."""
        if self._bar is not None and os.getpid() == self._owner:
            self._bar.update(self._bar.total - self._bar.n)
            self._bar.close()


def run_axes(tasks: Sequence[Callable[[], Any]], workers: int, kernel: Sequence[Any] = ()) -> list:
    """Run every task on ``workers`` processes or threads; return their results in order.

    ``kernel`` holds the covariance kernel's tasks (`imuavar.accuracy._covariance.kernel_tasks`). On threads
    they run first, one thread building the kernel while the others begin their axes; in forked processes they
    are not run at all (each process' first fit receives the kernel's forked build). Either way one that never
    ran is cancelled at the end, so that no forked build is left waiting for a reader.

    Examples
    --------
    >>> run_axes([lambda: 1, lambda: 3], workers=2)
    [1, 3]
    """
    tasks = list(tasks)
    try:
        if workers > 1 and can_fork():
            return forked_map(_call, tasks, workers)
        return thread_map(_call, [*kernel, *tasks], workers)[len(kernel):]
    finally:
        for task in kernel:
            task.cancel()


def _call(task: Callable[[], Any]) -> Any:
    return task()
