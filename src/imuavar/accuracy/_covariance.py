"""Covariance of Allan variance estimates at several cluster sizes, for Gaussian noise of known terms.

Its diagonal is ``2 avar**2 / edf``: the generalisation of the EDF (`imuavar.accuracy.edf_greenhall`) to pairs
of cluster sizes, which the weighted noise fit (`imuavar.fit`, method ``"wls"``) whitens with.
"""

from __future__ import annotations

import functools
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial.legendre import leggauss

# ------------------------------------------------------------------ covariance of the AVAR estimates
# For a Gaussian rate with phase x, the second differences d_k(m) = x_{k+2m} - 2 x_{k+m} + x_k have
# Cov(sum_p a_p x(r_p), sum_q b_q x(s_q)) = -1/2 sum_pq a_p b_q G(s_q - r_p) for any weights with sum a =
# sum b = 0 and sum a r = sum b s = 0, G being the phase's generalised structure function (Matheron's
# generalised covariance): N**2 |t| (white rate), -(B**2/pi) t**2 ln|t| (flicker rate), -(K**2/6) |t|**3
# (rate random walk), -2 Q**2 [t = 0] (white angle, i.e. quantization), and for a Gauss-Markov rate of
# variance s2 and correlation time T the ordinary structure function 2 s2 T**2 (x - 1 + e^-x), x = |t|/T.
# Each reproduces its term's AVAR, 4 G(tau) - G(2 tau) = 2 tau**2 sigma**2(tau). For Gaussian d,
# Cov(d**2, e**2) = 2 Cov(d, e)**2 (+ 4 mu_d mu_e Cov(d, e) with the rate ramp's constant mean mu = R tau**2).
_STRUCTURE_TERMS = ("Q", "N", "B", "K")
_WINDOW = 32          # lattice points summed exactly on each side of a breakpoint of Cov(d_k, d_l)
_TAIL = 64            # long-range terms (flicker, Gauss-Markov): lags summed to 64 (m_i + m_j) past the support
_GL_X, _GL_W = leggauss(8)  # 16 points change no covariance by more than rounding (tests/test_covariance_kernel.py)


def _structure(name: str, t: np.ndarray, gm_tau: float | None = None) -> np.ndarray:
    """Generalised structure function G(t) of a unit-coefficient term, t in s."""
    at = np.abs(t)
    if name == "N":
        return at
    if name == "K":
        return -(at**3) / 6.0
    if name == "B":
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(at > 0, -(t * t) * np.log(np.where(at > 0, at, 1.0)) / math.pi, 0.0)
    if name == "Q":
        return np.where(at == 0, -2.0, 0.0)
    if name == "GM":
        x = at / gm_tau
        return 2.0 * gm_tau**2 * (x + np.expm1(-x))
    raise ValueError(name)


def _lag_nodes(mi: int, mj: int, ni: int, nj: int, si: int, sj: int, long_range: bool
               ) -> tuple[np.ndarray, np.ndarray]:
    """Lags h (samples) and weights so that sum_k sum_l f(l sj - k si) ~= sum(weight * f(h)).

    The double sum over difference positions is a sum over lags on the lattice g Z (g = gcd(si, sj)) with
    multiplicity count(h) = (g / (si sj)) * overlap length (exact for the overlapping estimator, si = sj = 1;
    to within edge effects of one cluster for the standard one). Lattice points within `_WINDOW` of a
    breakpoint of Cov(d_k, d_l) (where it is not smooth) are summed exactly; over the smooth stretches in
    between, the lattice sum is the integral divided by g (to within the midpoint rule's O(g**2 f'') error,
    negligible there), integrated by 8-point Gauss-Legendre on pieces graded geometrically away from the
    breakpoints (each piece at least as far from the nearest breakpoint as it is long, so the smooth flicker
    and Gauss-Markov covariances converge geometrically: 16 points change no entry by 1e-10). Between
    breakpoints Cov(d_k, d_l) is a cubic for Q, N and K, which Gauss-Legendre integrates exactly; the lattice sum
    differs from that integral by the midpoint rule's O(g**2 f''), about 1e-5 of an entry at most on the grids
    measured (tests/MUTATION.md, fifth round).
    """
    g = math.gcd(si, sj)
    bps = sorted({p * mi - q * mj for p in range(3) for q in range(3)})
    h_min, h_max = -(ni - 1) * si, (nj - 1) * sj
    tail = _TAIL * (mi + mj) if long_range else 0
    z_lo = -((-max(h_min, bps[0] - tail)) // g)
    z_hi = min(h_max, bps[-1] + tail) // g
    if z_hi < z_lo:
        return np.zeros(0), np.zeros(0)
    # the lattice indices summed exactly: the windows around the breakpoints, merged, within [z_lo, z_hi]
    runs: list[list[int]] = []
    for c in (b // g for b in bps):
        first, last = max(c - _WINDOW, z_lo), min(c + _WINDOW, z_hi)
        if first > last:
            continue
        if runs and first <= runs[-1][1] + 1:
            runs[-1][1] = max(runs[-1][1], last)
        else:
            runs.append([first, last])
    exact = np.concatenate([np.arange(first, last + 1) for first, last in runs])  # (lag 0's window is in range)
    # gaps: maximal runs of lattice indices in [z_lo, z_hi] not in `exact`, in order
    gaps, before = [], z_lo - 1
    for first, last in runs:
        if first > before + 1:
            gaps.append((before + 1, first - 1))
        before = last
    if z_hi > before:
        gaps.append((before + 1, z_hi))
    kinks = (0.0, float(nj * sj - ni * si), float(nj * sj), float(-ni * si))
    parts, pieces = [exact * float(g)], []  # a gap's nodes: its lattice points, or Gauss-Legendre pieces
    for za, zb in gaps:
        if zb - za < 2 * _WINDOW:
            parts.append(np.arange(za, zb + 1) * float(g))
            continue
        a, b = g * (za - 0.5), g * (zb + 0.5)
        step, cuts = float(_WINDOW * g), [a, b]
        while step < (b - a) / 2:
            cuts += [a + step, b - step]
            step *= 2.0
        cuts = sorted(set(cuts + [k for k in kinks if a < k < b]))
        parts.append(len(pieces))  # (filled in below, all pieces at once)
        pieces.append(cuts)
    weights = [np.ones(part.size) if isinstance(part, np.ndarray) else None for part in parts]
    if pieces:
        lo = np.array([c for cuts in pieces for c in cuts[:-1]])
        hi = np.array([c for cuts in pieces for c in cuts[1:]])
        half = (hi - lo) / 2.0
        nodes = (lo + half)[:, None] + half[:, None] * _GL_X[None, :]
        node_w = (half[:, None] * _GL_W[None, :]) / g
        bounds = np.cumsum([0] + [len(cuts) - 1 for cuts in pieces])
        for k, part in enumerate(parts):
            if not isinstance(part, np.ndarray):
                parts[k] = nodes[bounds[part]:bounds[part + 1]].ravel()
                weights[k] = node_w[bounds[part]:bounds[part + 1]].ravel()
    h = np.concatenate(parts)
    weight = np.concatenate(weights)
    overlap = np.clip(np.minimum(ni * si, nj * sj - h) - np.maximum(0.0, -h), 0.0, None)
    return h, weight * overlap * (g / (si * sj))


_D = np.array([1.0, -2.0, 1.0])  # the second difference's weights


def _second_difference_cov(h: np.ndarray, mi: np.ndarray, mj: np.ndarray, fs: float, name: str,
                                 gm_tau: float | None = None) -> np.ndarray:
    """Cov(d_0(mi), d_h(mj)) for unit coefficient of ``name`` at each node: lag ``h`` (samples, the start
    offset) and cluster sizes ``mi``, ``mj`` (arrays: every pair of a grid at once)."""
    out = np.zeros(h.size)
    for p in range(3):
        for q in range(3):
            out += _D[p] * _D[q] * _structure(name, (h + q * mj - p * mi) / fs, gm_tau)
    return -0.5 * out


_UNIT_BLOCK = 8192  # nodes per block in `_unit_covariances`


def _unit_covariances(h: np.ndarray, mi, mj, fs: float) -> np.ndarray:
    """`_second_difference_cov` of unit Q, N, B and K at once, shape (h.size, 4).

    ``|t|`` and its logarithm at the nine offsets ``h + q mj - p mi`` are formed once for the four terms;
    each value is the same sum of the same ``G(t)`` as term by term (`_structure`), in another order.
    """
    h = np.asarray(h, dtype=float)
    mi = np.broadcast_to(np.asarray(mi, dtype=float), h.shape)
    mj = np.broadcast_to(np.asarray(mj, dtype=float), h.shape)
    weights = -0.5 * np.outer(_D, _D).ravel()  # offset (p, q) at index 3 p + q
    steps = np.arange(3.0)
    out = np.empty((h.size, 4))
    buffers = np.empty((3, min(h.size, _UNIT_BLOCK), 3, 3))
    for lo in range(0, h.size, _UNIT_BLOCK):  # blocks that stay in cache: the (nodes, 9) temporaries are large
        sl = slice(lo, lo + _UNIT_BLOCK)
        at, square, work = buffers[:, :h[sl].size]  # (the products of `_structure`, formed in place)
        np.subtract(h[sl, None, None] + steps[None, None, :] * mj[sl, None, None],
                    steps[None, :, None] * mi[sl, None, None], out=at)
        np.abs(at, out=at)
        at /= fs
        at, square, work = (a.reshape(-1, 9) for a in (at, square, work))
        zero = at == 0
        np.multiply(at, at, out=square)
        out[sl, 0] = np.where(zero, -2.0, 0.0) @ weights  # Q
        out[sl, 1] = at @ weights  # N
        np.log(at, out=work, where=~zero)
        work[zero] = 0.0
        work *= square
        out[sl, 2] = work @ weights * (-1.0 / math.pi)  # B
        np.multiply(square, at, out=work)
        out[sl, 3] = work @ weights * (-1.0 / 6.0)  # K
    return out


@dataclass(frozen=True, eq=False)
class _CovarianceKernel:
    """Lag sums for the AVAR-estimate covariance on one cluster-size grid (see `avar_covariance`).

    Cov(d_k, d_l) is linear in the squared coefficients, so its squared lag sums are quadratic forms of them;
    the lag sums of products of the unit-coefficient covariances are computed once per grid (and, for the
    Gauss-Markov term, once per correlation time). The lag nodes of every pair of cluster sizes are laid end
    to end (pair ``k`` owns ``nodes[starts[k]:starts[k] + counts[k]]``), so each structure function is
    evaluated in one vectorised pass and summed per pair with `numpy.add.reduceat`.
    """

    m: np.ndarray
    n_terms: np.ndarray
    fs: float
    pair_i: np.ndarray
    pair_j: np.ndarray
    h: np.ndarray          # lag nodes of every pair, samples
    w: np.ndarray          # their weights
    mi: np.ndarray         # cluster sizes of each node's pair
    mj: np.ndarray
    unit: np.ndarray       # (n_nodes, 4): Cov(d_k, d_l) of unit Q, N, B, K at each node
    starts: np.ndarray     # first node of each pair
    counts: np.ndarray     # nodes of each pair
    cross: np.ndarray      # (n_pairs, 4, 4): sum w C_a C_b
    linear: np.ndarray     # (n_pairs, 4): sum w C_a (for the rate ramp's cross term)
    _gm_cache: dict = field(default_factory=dict, repr=False)

    @classmethod
    def build(cls, m: np.ndarray, n_terms: np.ndarray, n_samples: int, fs: float, overlapping: bool,
              long_range: bool = True) -> _CovarianceKernel:
        pair_i, pair_j, hs, ws, counts = [], [], [], [], []
        for i in range(m.size):
            for j in range(i, m.size):
                mi, mj = int(m[i]), int(m[j])
                si, sj = (1, 1) if overlapping else (mi, mj)
                h, w = _lag_nodes(mi, mj, int(n_terms[i]), int(n_terms[j]), si, sj, long_range)
                pair_i.append(i)
                pair_j.append(j)
                hs.append(h)
                ws.append(w)
                counts.append(h.size)
        pair_i, pair_j, counts = np.array(pair_i), np.array(pair_j), np.array(counts, dtype=np.int64)
        h_all, w_all = np.concatenate(hs), np.concatenate(ws)
        mi_all = np.repeat(m[pair_i].astype(float), counts)
        mj_all = np.repeat(m[pair_j].astype(float), counts)
        unit = _unit_covariances(h_all, mi_all, mj_all, fs)
        starts = np.concatenate(([0], np.cumsum(counts)[:-1])).astype(np.int64)
        kernel = cls(m=m, n_terms=n_terms, fs=fs, pair_i=pair_i, pair_j=pair_j, h=h_all, w=w_all, mi=mi_all,
                     mj=mj_all, unit=unit, starts=starts, counts=counts, cross=np.zeros((counts.size, 4, 4)),
                     linear=np.zeros((counts.size, 4)))
        kernel.linear[:] = kernel._pair_sums(unit * w_all[:, None])
        # sum w C_a C_b = R^T R per pair with R = sqrt(w) C (the weights are >= 0): one small product per pair
        # instead of ten passes over every node
        root = unit * np.sqrt(w_all)[:, None]
        for k, (start, count) in enumerate(zip(starts.tolist(), counts.tolist(), strict=True)):
            if count:
                block = root[start:start + count]
                kernel.cross[k] = block.T @ block
        return kernel

    def _pair_sums(self, values: np.ndarray) -> np.ndarray:
        """Sum of ``values`` (per node, optionally with trailing axes) over each pair's nodes."""
        out = np.zeros((self.counts.size, *values.shape[1:]))
        nonempty = self.counts > 0
        if nonempty.any():
            out[nonempty] = np.add.reduceat(values, self.starts[nonempty], axis=0)
        return out

    def _gm_sums(self, t_c: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Lag sums with a unit-variance Gauss-Markov term: sum w C_gm**2, sum w C_gm C_a, sum w C_gm."""
        sums = self._gm_cache.get(t_c)
        if sums is None:  # formed here and returned, not read back: another thread may clear the cache
            g = _second_difference_cov(self.h, self.mi, self.mj, self.fs, "GM", t_c)
            wg = self.w * g
            sums = (self._pair_sums(wg * g), self._pair_sums(wg[:, None] * self.unit), self._pair_sums(wg))
            if len(self._gm_cache) > 64:
                self._gm_cache.clear()
            self._gm_cache[t_c] = sums
        return sums

    def covariance(self, c: np.ndarray, ramp: float = 0.0, gm: tuple[float, float] | None = None
                   ) -> np.ndarray:
        """Covariance matrix (u**4) for squared coefficients ``c`` of (Q, N, B, K), ``ramp`` = R**2 and an
        optional Gauss-Markov ``(variance, correlation time)``."""
        tau = self.m / self.fs
        ti, tj = tau[self.pair_i], tau[self.pair_j]
        s = 2.0 * np.einsum("a,kab,b->k", c, self.cross, c)
        lin = self.linear @ c
        if gm:
            sq, mixed, gm_lin = self._gm_sums(float(gm[1]))
            s += 2.0 * (gm[0] ** 2 * sq + 2.0 * gm[0] * (mixed @ c))
            lin = lin + gm[0] * gm_lin
        if ramp:
            s += 4.0 * ramp * ti**2 * tj**2 * lin
        values = s / (4.0 * ti**2 * tj**2 * self.n_terms[self.pair_i] * self.n_terms[self.pair_j].astype(float))
        cov = np.empty((self.m.size, self.m.size))
        cov[self.pair_i, self.pair_j] = values
        cov[self.pair_j, self.pair_i] = values
        return cov

    def window(self, first: int, last: int) -> WindowKernel:
        """The kernel of the contiguous points ``first..last`` of this grid (`WindowKernel`)."""
        return WindowKernel(self, first, last)


class WindowKernel:
    """The covariance of points ``first..last`` of a grid's kernel: the sub-matrix of its covariance (each
    entry depends only on its pair of cluster sizes)."""

    def __init__(self, full: _CovarianceKernel, first: int, last: int):
        self.full, self.sl = full, slice(first, last + 1)

    def covariance(self, c: np.ndarray, ramp: float = 0.0, gm: tuple[float, float] | None = None) -> np.ndarray:
        return self.full.covariance(c, ramp=ramp, gm=gm)[self.sl, self.sl]


class _Build:
    """One kernel being built (`_KernelCache`): by its task or by the first fit to need it, whichever comes first
    (`claim`); ``forked``, when given, is its build in a forked process (`imuavar._threads.Forked`), which they
    then only receive."""

    def __init__(self, cache: _KernelCache, key: tuple, forked=None):
        self.cache, self.key, self.forked = cache, key, forked
        self.error: BaseException | None = None
        self.done = threading.Event()
        self._lock = threading.Lock()
        self._claimed = False

    def claim(self) -> bool:
        """True for the first caller only: that one runs the build."""
        with self._lock:
            claimed, self._claimed = self._claimed, True
        return not claimed

    def run(self) -> None:
        """Build the kernel and cache it; a failure is kept in `error` (and the kernel left out of the cache)."""
        m, n_terms, n_samples, fs, overlapping, long_range = self.key
        kernel = None
        try:
            if self.forked is not None:
                try:
                    kernel = self.forked.result()
                except Exception:  # noqa: BLE001  (the forked process failed: built here, where a fault is raised)
                    kernel = None
            if kernel is None:
                kernel = _CovarianceKernel.build(np.array(m, dtype=np.int64), np.array(n_terms, dtype=np.int64),
                                                 n_samples, fs, overlapping, long_range)
        except BaseException as exc:  # noqa: BLE001  (kept for the caller that waits for the kernel)
            self.error = exc
        finally:
            self.cache._finish(self, kernel)
            self.done.set()


class _KernelCache:
    """Kernels by grid (the last `size`), each built once: by a task on another thread (`tasks`), or by the
    first caller of `get`; a caller asking for a kernel being built waits for it."""

    def __init__(self, size: int = 8):
        self.size = size
        self.hits = self.misses = 0
        self._kernels: dict[tuple, _CovarianceKernel] = {}
        self._building: dict[tuple, _Build] = {}
        self._lock = threading.Lock()
        self.cache_clear = self.clear  # (the name functools' caches have, which the mutation runs' plugin empties)

    def clear(self) -> None:
        """Forget every kernel, and stop the builds no one has begun (their forked processes)."""
        with self._lock:
            self._kernels.clear()
            self.hits = self.misses = 0
            pending = list(self._building.values())
        for build in pending:
            self.cancel(build)

    def cancel(self, build: _Build) -> None:
        """Drop ``build`` if no one has begun it (its task never ran): its forked process is stopped."""
        if not build.claim():
            return
        if build.forked is not None:
            build.forked.cancel()
        self._finish(build, None)
        build.done.set()

    def tasks(self, key: tuple, fork: bool = False) -> list[Callable[[], None]]:
        """A call that builds the kernel of ``key`` unless a fit asking for it has begun to (none if it is built
        or being built). With ``fork`` the build, whose lag nodes are a Python loop that would hold the GIL
        for most of it, starts now in a forked copy of this process (`imuavar._threads.fork_call`), and the
        call, or the first fit to need the kernel, receives it."""
        with self._lock:
            if key in self._kernels or key in self._building:
                return []
            forked = None
            if fork:
                from .._threads import fork_call  # (imported here: the package's modules import this one)

                m, n_terms, n_samples, fs, overlapping, long_range = key
                try:
                    forked = fork_call(functools.partial(_CovarianceKernel.build, np.array(m, dtype=np.int64),
                                                         np.array(n_terms, dtype=np.int64), n_samples, fs,
                                                         overlapping, long_range), shared=True)
                except OSError:  # no process to be had (memory, a process limit): built here
                    forked = None
            build = self._building[key] = _Build(self, key, forked)
        return [_KernelTask(self, build)]

    def get(self, key: tuple) -> _CovarianceKernel:
        while True:
            with self._lock:
                kernel = self._kernels.get(key)
                if kernel is not None:
                    self.hits += 1
                    self._kernels[key] = self._kernels.pop(key)  # most recently used last
                    return kernel
                build = self._building.get(key)
                if build is None:
                    build = self._building[key] = _Build(self, key)
            if build.claim():  # a new build, or one its task has not begun (it may be on the way from a fork)
                build.run()
                if build.error is not None:
                    raise build.error
            else:
                build.done.wait()  # then found in the cache, or (a failed build) built here, which reports it

    def _finish(self, build: _Build, kernel: _CovarianceKernel | None) -> None:
        """``build`` is over: no longer pending, and its kernel (if any) cached."""
        with self._lock:
            if self._building.get(build.key) is build:
                del self._building[build.key]
            if kernel is not None:
                self.misses += 1
                self._kernels[build.key] = kernel
                while len(self._kernels) > self.size:
                    self._kernels.pop(next(iter(self._kernels)))


class _KernelTask:
    """The call `_KernelCache.tasks` returns: builds the kernel unless a fit has begun to; `cancel` drops a
    build that never ran (its task cancelled), so that no forked process waits for a reader."""

    def __init__(self, cache: _KernelCache, build: _Build):
        self.cache, self.build = cache, build

    def __call__(self) -> None:
        if self.build.claim():
            self.build.run()

    def cancel(self) -> None:
        self.cache.cancel(self.build)


_KERNELS = _KernelCache()


def _n_terms(n_samples: int, sizes: np.ndarray, overlapping: bool) -> np.ndarray:
    from ..avar import n_terms  # imported here: avar imports this package

    return n_terms(n_samples, sizes, overlapping)


def _kernel(m: tuple[int, ...], n_terms: tuple[int, ...], n_samples: int, fs: float, overlapping: bool,
            long_range: bool) -> _CovarianceKernel:
    """Cached `_CovarianceKernel` (it depends only on the grid, so every axis and seed can share it); a
    caller asking while other threads build it (`kernel_tasks`, `prefetch_kernel`) waits for that build."""
    return _KERNELS.get((m, n_terms, int(n_samples), float(fs), bool(overlapping), bool(long_range)))


def kernel_tasks(m: np.ndarray, n_samples: int, fs: float, overlapping: bool = True, fork: bool = False
                 ) -> list[Callable[[], None]]:
    """A call that builds (and caches) the kernel of cluster sizes ``m`` for a record of ``n_samples`` at
    ``fs`` Hz, for running beside other work: a task among the axes of `imuavar.characterize`, or on a thread
    of its own (`prefetch_kernel`); none if the kernel is already built or being built. With ``fork`` (where
    `imuavar._threads.can_fork`) its GIL-bound part starts now in a forked process (`_KernelCache.tasks`). A
    failure is left for the fit, which asks for the same kernel and reports it."""
    sizes = np.asarray(m, dtype=np.int64)
    n_terms = _n_terms(n_samples, sizes, overlapping)
    key = (tuple(sizes.tolist()), tuple(n_terms.tolist()), int(n_samples), float(fs), bool(overlapping), True)
    return _KERNELS.tasks(key, fork)


def prefetch_kernel(m: np.ndarray, n_samples: int, fs: float, overlapping: bool = True) -> threading.Thread:
    """Start building the kernel of cluster sizes ``m`` (a record of ``n_samples`` at ``fs`` Hz) on a thread.

    The kernel (1-2 s for a 60-point grid) depends only on the grid, which is known before any axis is read,
    so it can be built while the first axis' AVAR is computed.
    """
    tasks = kernel_tasks(m, n_samples, fs, overlapping)
    thread = threading.Thread(target=lambda: [task() for task in tasks], name="imuavar-covariance-kernel",
                              daemon=True)
    thread.start()
    return thread


def avar_covariance(m: np.ndarray, n_samples: int, fs: float, *, overlapping: bool = True, Q: float = 0.0,
                    N: float = 0.0, B: float = 0.0, K: float = 0.0, R: float = 0.0, gm_sigma: float = 0.0,
                    gm_tau: float | None = None) -> np.ndarray:
    """Covariance of Allan variance estimates at several cluster sizes, for Gaussian noise of known terms.

    ``Cov(avar(m_i), avar(m_j)) = sum_k sum_l [2 C_kl**2 + 4 mu_i mu_j C_kl] / (4 tau_i**2 tau_j**2 n_i n_j)``
    with ``C_kl = Cov(d_k(m_i), d_l(m_j))`` of the phase second differences (computed from each term's
    generalised structure function, see the comment above `_STRUCTURE_TERMS`), ``mu = R tau**2`` the rate
    ramp's mean second difference and ``n_i`` the number of differences averaged. This is the covariance
    Vaccaro & Zaki (IEEE TIM 61(3), 2012) use to weight their fit. The flicker term uses the continuous-time
    1/f structure function, so it is asymptotic at cluster sizes of a few samples; for the standard estimator
    the lag multiplicities are exact to within one cluster at the record's ends.

    Parameters
    ----------
    m : array_like of int
        Cluster sizes in samples.
    n_samples : int
        Number of rate samples of the record.
    fs : float
        Sampling frequency in Hz.
    overlapping : bool
        Overlapping (all positions) or standard (positions 0, m, 2m, ...) estimator.
    Q, N, B, K, R, gm_sigma, gm_tau
        Model coefficients as in `avar_model` (rate unit u).

    Returns
    -------
    ndarray, shape (n_m, n_m)
        Covariance in u**4. Its diagonal is ``2 avar**2 / edf`` (edf the equivalent degrees of freedom).

    Examples
    --------
    >>> import numpy as np
    >>> from imuavar.accuracy import edf_greenhall
    >>> cov = avar_covariance([1, 2], n_samples=1000, fs=1.0, N=1.0)  # white noise: AVAR = N**2 / tau
    >>> edf = 2 * np.array([1.0, 0.5]) ** 2 / np.diag(cov)
    >>> round(float(edf[0]), 1), round(edf_greenhall(0, 2, 1, 1001, phase_model="sampled"), 1)
    (666.2, 666.2)
    """
    from .._validation import check_bool, check_fs

    overlapping, fs = check_bool(overlapping, "overlapping"), check_fs(fs)
    sizes = np.asarray(m, dtype=np.int64)
    n_samples = int(n_samples)
    if sizes.ndim != 1 or sizes.size == 0 or sizes.min() < 1 or 2 * sizes.max() >= n_samples:
        raise ValueError(f"m must be 1-D cluster sizes in 1..floor((n_samples-1)/2), got {m!r}")
    n_terms = _n_terms(n_samples, sizes, overlapping)
    kernel = _kernel(tuple(sizes.tolist()), tuple(n_terms.tolist()), n_samples, float(fs), bool(overlapping),
                     bool(B or gm_sigma))
    gm = (gm_sigma**2, float(gm_tau)) if gm_sigma else None
    return kernel.covariance(np.array([Q, N, B, K], dtype=float) ** 2, ramp=R**2, gm=gm)
