"""`imuavar analyze mpu9250-sim` as a user runs it, against allantools' bare octave oadev of the same six axes.

The command runs in a fresh interpreter (start-up, imports, loading, six axes of log-grid AVAR, noise
identification, fit, band, plots, files); allantools runs in this process on the already loaded samples.
The two alternate, twice each, and the best of each is compared, so a change in the machine's load between
them shows in neither alone. Peak memory is the command's peak resident set (``ru_maxrss`` of the child).
The command analyses the axes on one thread per core (`imuavar._threads.axis_workers`), allantools on one:
the CPU time of each (user + system, the child's from ``getrusage``) is printed beside the wall-clock ratio.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time

import allantools
import numpy as np

from imuavar.data import load

FS = 100.0
REPEAT = 2


def _child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _command(out: str) -> tuple[float, float]:
    c0, t0 = _child_cpu(), time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "imuavar", "analyze", "mpu9250-sim", "--out", out, "--force"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"imuavar analyze mpu9250-sim failed: {done.stderr.strip()[-2000:]}")
    return time.perf_counter() - t0, _child_cpu() - c0


def _bare(columns: list[np.ndarray]) -> tuple[float, float]:
    c0, t0 = time.process_time(), time.perf_counter()
    for y in columns:
        allantools.oadev(y, rate=FS, data_type="freq", taus="octave")
    return time.perf_counter() - t0, time.process_time() - c0


def run() -> list[dict]:
    frame = load("mpu9250-sim")  # builds the cached series once, so the command only reads it
    columns = [np.ascontiguousarray(frame[c].to_numpy()) for c in frame.columns]
    ours, theirs = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(REPEAT):
            theirs.append(_bare(columns))
            ours.append(_command(os.path.join(tmp, "out")))
    peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    data_mib = sum(c.nbytes for c in columns) / 2**20
    (ours_s, ours_cpu), (theirs_s, theirs_cpu) = min(ours), min(theirs)
    return [{
        "case": f"imuavar analyze mpu9250-sim ({len(frame):,} x {len(columns)}), command vs allantools octave oadev",
        "imuavar_s": ours_s, "allantools_s": theirs_s,
        "ratio": ours_s / theirs_s, "target": "<= 4x",
        "imuavar_cpu_s": ours_cpu, "allantools_cpu_s": theirs_cpu, "cpu_ratio": ours_cpu / theirs_cpu,
        "imuavar_peak_RSS_MiB": peak_mib, "data_MiB": data_mib,
        "load_average_1min": os.getloadavg()[0],
    }]
