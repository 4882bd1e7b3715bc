"""Numba kernels for the nine swarm metrics (SPEC §3).

Pure functions of their arguments: no module state, no exceptions. Validation is the job
of :mod:`swarmrules.metrics.metrics`; these kernels assume float64, finite positions with
at least one frame and one agent, at most ``MAX_AGENTS`` agents, ``mode_window > 0`` and
``sensing_distance >= 0``.

``trajectory_metrics`` is a plain ``njit`` function so that other compiled code (e.g. a
fused simulate-and-measure kernel) can call it directly, with scratch from
``make_scratch``; ``batch_metrics`` runs it over a batch with ``prange``.

Channel order (the columns of ``out``)::

    0 com_x  1 com_y  2 max_shift  3 mode_index  4 longest_path
    5 max_radius  6 local_density  7 nn_distance  8 beta_index

How it is made fast. A trajectory is transposed into ``X[i, t]``, ``Y[i, t]`` (agents ×
frames, frames padded to a multiple of ``LANES`` by repeating the last frame) and every
loop runs over frames innermost, so LLVM vectorises it over frames without fastmath:
maxima and minima are element-wise selects, not reductions. The pairwise work is one
pass over the pairs i < j (for all frames at once) that updates, per frame, the
neighbour count, the beta count, both agents' nearest squared distance and both agents'
mode counts. To cut the memory traffic of that pass (five accumulator rows, not eight),
counts that are small integers share one float64 accumulator (exact: every value stays
below 2**53):

* the mode counts of agent i: ``count_x + MODE_SHIFT * count_y``;
* the pair counts of a frame: ``neighbours + PAIR_SHIFT * close_pairs``.

Order invariance. Agents are first put in a canonical order (lexicographic by their
frame-0 position, ties by their index), and all sums run in that order, so every channel
is bit-identical under any permutation of the agents (when two agents start at exactly
the same point, the means may differ in the last bit). On top of that, a pair's squared
distance ``dx*dx + dy*dy`` is the same bits whichever agent comes first, thresholds are
compared on squared distances against bounds chosen so that the answer is exactly that
of comparing the rounded distance ``sqrt(d2)`` (see ``sq_bound_le``), maxima / minima
are taken on squared distances and square-rooted once (a correctly rounded sqrt is
monotone, so this equals the max / min of the distances), and mode ties are broken by
the coordinate value, never by an index.
"""

from __future__ import annotations

import numba
import numpy as np

from swarmrules.metrics.close import close_pairs as grouped_close_pairs
from swarmrules.metrics.pairs import MODE_SHIFT, PAIR_SHIFT, close_pairs, image, pair_pass

__all__ = [
    "LANES",
    "MAX_AGENTS",
    "N_CHANNELS",
    "batch_metrics",
    "batch_metrics_periodic",
    "make_scratch",
    "padded_frames",
    "sq_bound_le",
    "sq_bound_lt",
    "trajectory_metrics",
]

N_CHANNELS = 9
LANES = 8  # frames are padded to a multiple of this (one AVX-512 vector of float64)
# n (n - 1) / 2 < PAIR_SHIFT (2**26), so the packed pair counts stay exact.
MAX_AGENTS = 10_000
PAIRS_MIN = 500  # from this many agents the pairwise pass goes frame by frame (pairs.py)
GROUPS_MIN = 2000  # ... and the close pairs by groups and blocks of frames (close.py)
CHUNK = 16  # trajectories per prange task (one scratch allocation each) ...
CHUNK_AGENTS = 100  # ... of fewer agents; bigger ones one per task, so that a small
# batch (the verdict's 20 runs) is shared evenly between the cores
_N_ROWS = 4  # scratch rows per agent: X, Y, nearest squared distance, packed mode counts
_N_VECS = 11  # scratch rows per frame (see trajectory_metrics)


@numba.njit(cache=True)
def padded_frames(frames):
    return (frames + LANES - 1) // LANES * LANES


@numba.njit(cache=True)
def make_scratch(frames, agents):
    """Scratch for ``trajectory_metrics``: reuse it across trajectories of one shape."""
    fp = padded_frames(frames)
    return np.empty((_N_ROWS * agents + _N_VECS, fp)), np.empty(agents, dtype=np.int64)


@numba.njit(cache=True)
def sq_bound_le(s):
    """The largest S with sqrt(S) <= s: ``sqrt(d2) <= s`` exactly when ``d2 <= S``.

    sqrt is correctly rounded, hence monotone, so comparing squared distances against S
    gives the same answer as comparing the rounded distances against s, bit for bit.
    """
    S = s * s
    while np.sqrt(S) > s:
        S = np.nextafter(S, -np.inf)
    while True:
        up = np.nextafter(S, np.inf)
        if np.sqrt(up) <= s:
            S = up
        else:
            return S


@numba.njit(cache=True)
def sq_bound_lt(d):
    """The smallest T with sqrt(T) >= d: ``sqrt(d2) < d`` exactly when ``d2 < T``."""
    T = d * d
    while np.sqrt(T) < d:
        T = np.nextafter(T, np.inf)
    while T > 0.0:
        down = np.nextafter(T, -np.inf)
        if np.sqrt(down) >= d:
            T = down
        else:
            break
    return T


# ------------------------------------------------------------------------ boundaries
#
# ``period`` is None (walls, the plane) or (W, H) (a torus). numba compiles one version
# per type; in the walls version every ``period is None`` test is decided at compile
# time, so it is the walls arithmetic bit for bit. On a torus (docs/model.md, Periodic
# boundaries): positions are unwrapped in time (each step is its minimum image), every
# pair, radius and mode offset is a minimum image, and the centre of mass is the
# circular mean (Bai & Breen 2008), made continuous in time.


_image = image


@numba.njit(cache=True, inline="always")
def _before(val, best, com, period, axis):
    """Whether a mode candidate at ``val`` wins a tie against ``best``: the smaller
    coordinate with walls; on a torus, where "smaller" depends on the seam, the one
    nearer the centre of mass (then the smaller coordinate), which a translation keeps."""
    if period is None:
        return val < best
    near = abs(_image(val - com, period, axis))
    other = abs(_image(best - com, period, axis))
    return (near < other) | ((near == other) & (val < best))


@numba.njit(cache=True)
def _unwrap(row, frames, length):
    """One agent's coordinates (in place) made continuous: each step its minimum image."""
    prev_raw = row[0]
    for t in range(1, frames):
        raw = row[t]
        step = raw - prev_raw
        row[t] = row[t - 1] + (step - length * np.floor(step / length + 0.5))
        prev_raw = raw


@numba.njit(cache=True)
def _circular_com(rows, n, frames, length, com, cos_sum, sin_sum):
    """``com`` (frames,) the circular mean of the n rows (agents x frames), continuous in
    time: frame 0 on [0, L), each later frame the previous plus the minimum image of the
    change. Frames whose unit vectors cancel keep the previous centre."""
    scale = 2.0 * np.pi / length
    for t in range(frames):
        cos_sum[t] = 0.0
        sin_sum[t] = 0.0
    for i in range(n):
        row = rows[i]
        for t in range(frames):
            angle = row[t] * scale
            cos_sum[t] += np.cos(angle)
            sin_sum[t] += np.sin(angle)
    for t in range(frames):
        c = cos_sum[t]
        s = sin_sum[t]
        flat = c * c + s * s < 1e-24 * n * n
        centre = np.arctan2(s, c) / scale
        if t == 0:
            com[0] = 0.0 if flat else centre - length * np.floor(centre / length)
        else:
            d = centre - com[t - 1]
            com[t] = com[t - 1] if flat else com[t - 1] + d - length * np.floor(d / length + 0.5)


@numba.njit(cache=True)
def _canonical_order(pos, order, by_frame=None):
    """Agent indices sorted by frame-0 (x, y), ties by index: an insertion sort for few
    agents, two stable sorts (by y, then by x) for many (``by_frame``; the same order)."""
    n = pos.shape[1]
    if by_frame is not None:
        by_y = np.argsort(pos[0, :, 1], kind="mergesort")
        by_x = np.argsort(pos[0, :, 0][by_y], kind="mergesort")
        for i in range(n):
            order[i] = by_y[by_x[i]]
        return
    for i in range(n):
        order[i] = i
    for i in range(1, n):
        k = order[i]
        xk = pos[0, k, 0]
        yk = pos[0, k, 1]
        j = i - 1
        while j >= 0:
            m = order[j]
            xm = pos[0, m, 0]
            if xm > xk or (xm == xk and (pos[0, m, 1] > yk or (pos[0, m, 1] == yk and m > k))):
                order[j + 1] = m
                j -= 1
            else:
                break
        order[j + 1] = k


@numba.njit(cache=True)
def trajectory_metrics(
    pos, sensing_distance, mode_window, out, scratch, order, period=None, by_frame=None
):
    """Fill ``out`` (frames, 9) with the metrics of one trajectory ``pos`` (frames, n, 2);
    ``period``: None (walls) or (W, H) of a torus. ``by_frame``: None the pairwise pass
    over all frames at once, True frame by frame (``pairs.pair_pass``; the same bits,
    faster from ``PAIRS_MIN`` agents on). Decided by the argument's type at compile time,
    so that small swarms never compile the frame-by-frame pass.

    ``scratch, order = make_scratch(frames, n)`` (contents on entry do not matter).
    With a single agent there is no other agent: nn_distance, local_density and
    beta_index are defined as 0 (max_radius and mode_index are 0 by construction).
    """
    frames = pos.shape[0]
    n = pos.shape[1]
    fp = padded_frames(frames)
    inv_n = 1.0 / n
    sense2 = sq_bound_le(sensing_distance)
    w = mode_window

    _canonical_order(pos, order, by_frame)
    X = scratch[0:n]
    Y = scratch[n : 2 * n]
    NN = scratch[2 * n : 3 * n]  # nearest squared distance of agent i at frame t
    MC = scratch[3 * n : 4 * n]  # packed mode counts of agent i at frame t
    v = 4 * n
    com_x = scratch[v]
    com_y = scratch[v + 1]
    shift2 = scratch[v + 2]
    path2 = scratch[v + 3]
    rad2 = scratch[v + 4]
    pairs = scratch[v + 5]  # packed neighbour / close-pair counts
    best_cx = scratch[v + 6]
    best_x = scratch[v + 7]
    best_cy = scratch[v + 8]
    best_y = scratch[v + 9]
    nn_sum = scratch[v + 10]

    # Transpose into canonical agent order; pad the frames with the last one.
    for t in range(frames):
        for i in range(n):
            k = order[i]
            X[i, t] = pos[t, k, 0]
            Y[i, t] = pos[t, k, 1]
    if period is not None:
        for i in range(n):
            _unwrap(X[i], frames, period[0])
            _unwrap(Y[i], frames, period[1])
    for i in range(n):
        for t in range(frames, fp):
            X[i, t] = X[i, frames - 1]
            Y[i, t] = Y[i, frames - 1]

    # d̄₀, the mean pair distance of frame 0, and the beta threshold on d².
    beta2 = 0.0
    if n > 1:
        total = 0.0
        first_x = X[:, 0].copy()  # contiguous: the rows are strided by the frames
        first_y = Y[:, 0].copy()
        for i in range(n):
            x0 = first_x[i]
            y0 = first_y[i]
            for j in range(i + 1, n):
                dx = _image(first_x[j] - x0, period, 0)
                dy = _image(first_y[j] - y0, period, 1)
                total += np.sqrt(dx * dx + dy * dy)
        dbar0 = total / (n * (n - 1) // 2)
        beta2 = sq_bound_lt(dbar0)

    # Centre of mass.
    if period is None:
        for t in range(fp):
            com_x[t] = 0.0
            com_y[t] = 0.0
        for i in range(n):
            xi = X[i]
            yi = Y[i]
            for t in range(fp):
                com_x[t] += xi[t]
                com_y[t] += yi[t]
        for t in range(fp):
            com_x[t] *= inv_n
            com_y[t] *= inv_n
    else:  # the rows of the mode search are free until then
        _circular_com(X, n, fp, period[0], com_x, best_cx, best_x)
        _circular_com(Y, n, fp, period[1], com_y, best_cx, best_x)

    # Per-agent maxima: shift from the previous frame, path from frame 0, radius.
    for t in range(fp):
        shift2[t] = 0.0
        path2[t] = 0.0
        rad2[t] = 0.0
    for i in range(n):
        xi = X[i]
        yi = Y[i]
        x0 = xi[0]
        y0 = yi[0]
        for t in range(1, fp):
            dx = xi[t] - xi[t - 1]
            dy = yi[t] - yi[t - 1]
            d2 = dx * dx + dy * dy
            s = shift2[t]
            shift2[t] = d2 if d2 > s else s
        for t in range(fp):
            dx = xi[t] - x0
            dy = yi[t] - y0
            d2 = dx * dx + dy * dy
            s = path2[t]
            path2[t] = d2 if d2 > s else s
            dx = _image(xi[t] - com_x[t], period, 0)
            dy = _image(yi[t] - com_y[t], period, 1)
            d2 = dx * dx + dy * dy
            s = rad2[t]
            rad2[t] = d2 if d2 > s else s

    # The pairwise pass, all frames at once. Each agent counts itself in its own mode
    # window (|x_k - x_k| = 0 < w) in both axes.
    self_counts = 1.0 + MODE_SHIFT
    for i in range(n):
        nni = NN[i]
        mci = MC[i]
        for t in range(fp):
            nni[t] = np.inf
            mci[t] = self_counts
    for t in range(fp):
        pairs[t] = 0.0
    if by_frame is not None:
        pair_pass(X, Y, n, frames, sense2, w, NN, MC, pairs, period)
        for t in range(frames, fp):  # the padding repeats the last frame
            pairs[t] = pairs[frames - 1]
            for i in range(n):
                NN[i, t] = NN[i, frames - 1]
                MC[i, t] = MC[i, frames - 1]
        if n >= GROUPS_MIN:
            grouped_close_pairs(X, Y, n, fp, beta2, pairs, period)
        else:
            close_pairs(X, Y, n, fp, beta2, pairs, period)
    for i in range(n if by_frame is None else 0):
        xi = X[i]
        yi = Y[i]
        nni = NN[i]
        mci = MC[i]
        for j in range(i + 1, n):
            xj = X[j]
            yj = Y[j]
            nnj = NN[j]
            mcj = MC[j]
            for t in range(fp):
                ex = _image(xj[t] - xi[t], period, 0)
                ey = _image(yj[t] - yi[t], period, 1)
                d2 = ex * ex + ey * ey
                pairs[t] += (1.0 if d2 <= sense2 else 0.0) + (PAIR_SHIFT if d2 < beta2 else 0.0)
                a = nni[t]
                nni[t] = d2 if d2 < a else a
                a = nnj[t]
                nnj[t] = d2 if d2 < a else a
                k = (1.0 if abs(ex) < w else 0.0) + (MODE_SHIFT if abs(ey) < w else 0.0)
                mci[t] += k
                mcj[t] += k

    # Mode of each axis: the largest count, ties to the smallest coordinate. Bitwise
    # & / | rather than and / or, so that the loop stays branch-free and vectorises.
    for t in range(fp):
        best_cx[t] = -1.0
        best_x[t] = 0.0
        best_cy[t] = -1.0
        best_y[t] = 0.0
    for i in range(n):
        xi = X[i]
        yi = Y[i]
        mci = MC[i]
        for t in range(fp):
            m = mci[t]
            cy = np.floor(m / MODE_SHIFT)  # exact: MODE_SHIFT is a power of two
            cx = m - cy * MODE_SHIFT
            b = best_cx[t]
            val = xi[t]
            better = (cx > b) | ((cx == b) & _before(val, best_x[t], com_x[t], period, 0))
            best_cx[t] = cx if better else b
            best_x[t] = val if better else best_x[t]
            b = best_cy[t]
            val = yi[t]
            better = (cy > b) | ((cy == b) & _before(val, best_y[t], com_y[t], period, 1))
            best_cy[t] = cy if better else b
            best_y[t] = val if better else best_y[t]

    # Finish every channel in vector loops (in place), then copy out.
    for t in range(fp):
        nn_sum[t] = 0.0
    if n > 1:
        for i in range(n):
            nni = NN[i]
            for t in range(fp):
                nn_sum[t] += np.sqrt(nni[t])
    for t in range(fp):
        dx = _image(best_x[t] - com_x[t], period, 0)
        dy = _image(best_y[t] - com_y[t], period, 1)
        best_x[t] = np.sqrt(dx * dx + dy * dy)  # mode_index
        shift2[t] = np.sqrt(shift2[t])
        path2[t] = np.sqrt(path2[t])
        rad2[t] = np.sqrt(rad2[t])
        close = np.floor(pairs[t] / PAIR_SHIFT)  # exact: PAIR_SHIFT is a power of two
        # Each neighbouring pair counts once for each of its two agents.
        best_y[t] = 2.0 * (pairs[t] - close * PAIR_SHIFT) * inv_n  # local_density
        pairs[t] = close * inv_n  # beta_index
        nn_sum[t] *= inv_n
    for t in range(frames):
        out[t, 0] = com_x[t]
        out[t, 1] = com_y[t]
        out[t, 2] = shift2[t]
        out[t, 3] = best_x[t]
        out[t, 4] = path2[t]
        out[t, 5] = rad2[t]
        out[t, 6] = best_y[t]
        out[t, 7] = nn_sum[t]
        out[t, 8] = pairs[t]


@numba.njit(cache=True, parallel=True)
def batch_metrics(pos, sensing_distance, mode_window, out, by_frame=None):
    """Fill ``out`` (batch, frames, 9) from ``pos`` (batch, frames, n, 2), in parallel.

    The batch is cut into chunks of ``CHUNK`` trajectories (one for big swarms), each
    with its own scratch.
    """
    batch = pos.shape[0]
    size = CHUNK if pos.shape[2] < CHUNK_AGENTS else 1
    chunks = (batch + size - 1) // size
    for c in numba.prange(chunks):
        scratch, order = make_scratch(pos.shape[1], pos.shape[2])
        for b in range(c * size, min(batch, (c + 1) * size)):
            trajectory_metrics(
                pos[b], sensing_distance, mode_window, out[b], scratch, order, None, by_frame
            )


@numba.njit(cache=True, parallel=True)
def batch_metrics_periodic(pos, sensing_distance, mode_window, out, width, height, by_frame=None):
    """``batch_metrics`` on a torus of periods (width, height)."""
    batch = pos.shape[0]
    size = CHUNK if pos.shape[2] < CHUNK_AGENTS else 1
    chunks = (batch + size - 1) // size
    for c in numba.prange(chunks):
        scratch, order = make_scratch(pos.shape[1], pos.shape[2])
        period = (width, height)  # built inside: parallel loops take no tuple from outside
        for b in range(c * size, min(batch, (c + 1) * size)):
            trajectory_metrics(
                pos[b], sensing_distance, mode_window, out[b], scratch, order, period, by_frame
            )
