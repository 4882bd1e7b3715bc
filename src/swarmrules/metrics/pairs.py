"""The pairwise pass of the metrics for big swarms, one frame at a time (numba).

``pair_pass`` fills what the brute-force pass over all pairs of ``trajectory_metrics``
fills, with the same bits: every agent's nearest squared distance, its packed mode
counts and each frame's packed neighbour / close-pair counts. Each pair that matters
still gets the brute-force arithmetic, in the same direction (``_image`` of the later
agent's coordinate less the earlier's, in canonical order); the searches only skip
pairs that cannot matter:

* nearest neighbour and neighbours within sensing distance: rings of cells of a grid
  (``swarmrules.grid``) around the agent's cell, until the next ring is farther than
  the nearest agent found;
* mode counts (others within the open window ``w`` along one axis): the agents sorted
  by that coordinate; those clearly inside the window are counted by their ranks, those
  within a rounding margin of its edges get the exact test;
* mode counts: the sorted order is kept from frame to frame (the previous frame's
  order dealt into buckets of equal width, then an insertion sort; counts do not depend
  on how ties are ordered);
* close pairs (closer than the first frame's mean pair distance, about half the swarm's
  size): below ``GROUPS_MIN`` agents a pass over all pairs, vectorised over frames
  (``close_pairs``), from there by groups and blocks of frames (``metrics.close``);
* a frame that repeats the previous one exactly (a swarm at rest) copies its counts.

"Clearly" means beyond a margin of 1e-9 relative to the coordinates, some million times
the rounding error of the exact tests (docs/model.md, "Big swarms").
"""

from __future__ import annotations

import math

import numba
import numpy as np

from swarmrules import grid as cells

__all__ = ["MODE_SHIFT", "PAIR_SHIFT", "close_pairs", "image", "pair_pass"]

MODE_SHIFT = 1048576.0  # 2**20 > any per-agent count
PAIR_SHIFT = 67108864.0  # 2**26 > any per-frame pair count
_MARGIN = 1e-9


@numba.njit(cache=True, inline="always")
def image(d, period, axis):
    """The minimum image of a displacement component along ``axis`` (any size)."""
    if period is None:
        return d
    length = period[axis]
    return d - length * np.floor(d / length + 0.5)


@numba.njit(cache=True, inline="always")
def _pair_d2(xr, yr, i, j, period):
    """The squared distance of agents i and j as the brute-force pass computes it."""
    a = min(i, j)
    b = max(i, j)
    ex = image(xr[b] - xr[a], period, 0)
    ey = image(yr[b] - yr[a], period, 1)
    return ex * ex + ey * ey


@numba.njit(cache=True)
def _frame_positions(X, Y, t, n, period, xr, yr, xs, ys):
    """Column t of the rows into xr, yr, and the binning coordinates xs, ys (wrapped
    onto the torus); returns the largest coordinate magnitude."""
    big = 0.0
    for i in range(n):
        x = X[i, t]
        y = Y[i, t]
        xr[i] = x
        yr[i] = y
        big = max(big, abs(x), abs(y))
        if period is None:
            xs[i] = x
            ys[i] = y
        else:
            xs[i] = x - period[0] * np.floor(x / period[0])
            ys[i] = y - period[1] * np.floor(y / period[1])
    return big


@numba.njit(cache=True)
def _frame_box(xs, ys, n, period):
    """The rectangle (x0, y0, width, height) the grids cover."""
    if period is not None:
        return 0.0, 0.0, period[0], period[1]
    x0 = xs[0]
    x1 = xs[0]
    y0 = ys[0]
    y1 = ys[0]
    for i in range(n):
        x0 = min(x0, xs[i])
        x1 = max(x1, xs[i])
        y0 = min(y0, ys[i])
        y1 = max(y1, ys[i])
    return x0, y0, max(x1 - x0, 1e-9), max(y1 - y0, 1e-9)


@numba.njit(cache=True)
def _nearest_and_close(xr, yr, xs, ys, i, n, sense2, geo, head, links, period):
    """Agent i's nearest squared distance and its neighbours j > i within sensing
    distance: rings of cells (of side above the sensing distance) until the next ring is
    farther than the nearest agent found. On a torus whose rings would wrap onto
    themselves every agent is tested."""
    nx = int(geo[2])
    ny = int(geo[3])
    side = min(geo[0], geo[1])
    eps = geo[4]
    c = cells.cell_of(xs[i], ys[i], geo)
    cx = c % nx
    cy = c // nx
    best = np.inf
    close = 0
    k = 0
    while True:
        if period is not None and (2 * k + 1 > nx or 2 * k + 1 > ny):
            best = np.inf
            close = 0
            for j in range(n):
                if j != i:
                    d2 = _pair_d2(xr, yr, i, j, period)
                    best = min(best, d2)
                    if j > i and d2 <= sense2:
                        close += 1
            return best, close
        for oy in range(-k, k + 1):
            step = 1 if (oy == -k or oy == k) else 2 * k
            for ox in range(-k, k + 1, step):
                gx = cx + ox
                gy = cy + oy
                if period is not None:
                    gx = gx % nx
                    gy = gy % ny
                elif gx < 0 or gx >= nx or gy < 0 or gy >= ny:
                    continue
                j = head[gx + nx * gy]
                while j >= 0:
                    if j != i:
                        d2 = _pair_d2(xr, yr, i, j, period)
                        best = min(best, d2)
                        if j > i and d2 <= sense2:
                            close += 1
                    j = links[0, j]
        if period is None and k >= nx and k >= ny:
            return best, close
        bound = k * side * (1.0 - _MARGIN) - eps  # every agent beyond ring k is farther
        if bound > 0.0 and bound * bound > best:
            return best, close
        k += 1


@numba.njit(cache=True)
def _window_counts(raw, u, n, w, length, margin, counts, s_ext, p_ext, order):
    """counts[i]: how many agents j (i itself included) have |image(raw_j - raw_i)| < w,
    from the coordinates ``u`` (wrapped onto [0, length) on a torus, length 0 with walls)
    sorted: ranks count those clearly inside the window, the exact test decides those
    within ``margin`` of its edges. False (nothing written) when the window is too small
    or too wide for that (then the caller tests every pair). ``order`` holds the agents
    sorted by the previous frame's ``u`` (or -1 first): the counts do not depend on how
    ties are ordered, so it is sorted again from there."""
    if not w > 2.0 * margin or (length > 0.0 and not w + margin < 0.5 * length):
        return False
    _resort(u, order, n, p_ext)
    copies = 1 if length == 0.0 else 3
    for c in range(copies):
        shift = 0.0 if copies == 1 else (c - 1) * length
        for p in range(n):
            s_ext[c * n + p] = u[order[p]] + shift
            p_ext[c * n + p] = order[p]
    m = copies * n
    i1 = i2 = i3 = i4 = 0
    base = 0 if copies == 1 else n
    for p in range(n):
        v = s_ext[base + p]
        while i1 < m and s_ext[i1] < v - w - margin:
            i1 += 1
        while i2 < m and s_ext[i2] < v - w + margin:
            i2 += 1
        while i3 < m and s_ext[i3] < v + w - margin:
            i3 += 1
        while i4 < m and s_ext[i4] < v + w + margin:
            i4 += 1
        i = p_ext[base + p]
        count = i3 - i2  # clearly inside (i itself among them)
        for q in range(i1, i2):
            count += _in_window(raw, i, p_ext[q], w, length)
        for q in range(i3, i4):
            count += _in_window(raw, i, p_ext[q], w, length)
        counts[i] = count
    return True


@numba.njit(cache=True)
def _resort(u, order, n, work):
    """Sort ``order`` by u (ties in any order). The agents are first dealt, in the
    previous frame's order (index order on the first frame, ``order[0] < 0``), into n
    buckets of equal width by u (a counting sort, O(n)); the buckets keep u's order and
    each holds about one agent, or agents left nearly sorted by the previous frame, so
    an insertion sort finishes it. A full sort when it would shift more than 8n agents
    (or u's range is too small to be cut). ``work``: at least 2n + 1 integers."""
    lo = u[0]
    hi = u[0]
    for i in range(n):
        lo = min(lo, u[i])
        hi = max(hi, u[i])
    scale = (n - 1) / (hi - lo) if hi > lo else 0.0
    if not scale < 1e300:
        order[:n] = np.argsort(u[:n], kind="mergesort")
        return
    start = work[: n + 1]
    dealt = work[n + 1 : 2 * n + 1]
    start[:] = 0
    for i in range(n):
        start[int((u[i] - lo) * scale) + 1] += 1
    for k in range(n):
        start[k + 1] += start[k]
    previous = order[0] >= 0
    for p in range(n):
        a = order[p] if previous else p
        k = int((u[a] - lo) * scale)
        dealt[start[k]] = a
        start[k] += 1
    moved = 0
    order[0] = dealt[0]
    k = 1
    while k < n and moved <= 8 * n:
        a = dealt[k]
        v = u[a]
        j = k - 1
        while j >= 0 and u[order[j]] > v:
            order[j + 1] = order[j]
            j -= 1
        order[j + 1] = a
        moved += k - 1 - j
        k += 1
    if moved > 8 * n:
        order[:n] = np.argsort(u[:n], kind="mergesort")


@numba.njit(cache=True, inline="always")
def _offset(raw, a, b, length):
    """``image(raw[b] - raw[a])`` along an axis of period ``length`` (0: walls)."""
    d = raw[b] - raw[a]
    return d if length == 0.0 else d - length * np.floor(d / length + 0.5)


@numba.njit(cache=True, inline="always")
def _in_window(raw, i, j, w, length):
    if j == i:
        return 0
    return 1 if abs(_offset(raw, min(i, j), max(i, j), length)) < w else 0


@numba.njit(cache=True)
def _window_counts_brute(raw, n, w, length, counts):
    for i in range(n):
        counts[i] = 1
    for i in range(n):
        for j in range(i + 1, n):
            if abs(_offset(raw, i, j, length)) < w:
                counts[i] += 1
                counts[j] += 1


_BLOCK = 32  # agents i per pass over the others: each row j is read once per block


@numba.njit(cache=True)
def close_pairs(X, Y, n, fp, beta2, pairs, period=None):
    """Add PAIR_SHIFT to pairs[t] for every pair with d2 < beta2 at frame t, over all
    fp frames at once (vectorised over frames, as the brute-force pass). The pairs are
    taken a block of agents i at a time, so that the rows j are read from memory once
    per block, not once per agent (at 10,000 agents the rows no longer fit in cache);
    the counts are whole numbers, exact in any order."""
    for lo in range(0, n, _BLOCK):
        hi = min(lo + _BLOCK, n)
        for j in range(lo + 1, n):
            xj = X[j]
            yj = Y[j]
            for i in range(lo, min(hi, j)):
                xi = X[i]
                yi = Y[i]
                for t in range(fp):
                    ex = image(xj[t] - xi[t], period, 0)
                    ey = image(yj[t] - yi[t], period, 1)
                    pairs[t] += PAIR_SHIFT if ex * ex + ey * ey < beta2 else 0.0


@numba.njit(cache=True)
def _same_frame(X, Y, t, n):
    """Whether frame t repeats frame t - 1 exactly (a swarm at a fixed point)."""
    i = 0
    while i < n and X[i, t] == X[i, t - 1] and Y[i, t] == Y[i, t - 1]:
        i += 1
    return i == n


@numba.njit(cache=True)
def pair_pass(X, Y, n, frames, sense2, w, NN, MC, pairs, period=None):
    """For frames 0..frames-1 of the rows X, Y (agents x frames, canonical order): NN
    (agents x frames) the nearest squared distance, MC the packed mode counts, pairs
    (frames,) the neighbour counts (the close pairs are ``close_pairs``'), as the
    brute-force pass."""
    xr = np.empty(n)
    yr = np.empty(n)
    xs = np.empty(n)
    ys = np.empty(n)
    cx = np.empty(n, dtype=np.int64)
    cy = np.empty(n, dtype=np.int64)
    s_ext = np.empty(3 * n)
    p_ext = np.empty(3 * n, dtype=np.int64)
    ox = np.full(n, -1, dtype=np.int64)  # agents by x, kept from frame to frame
    oy = np.full(n, -1, dtype=np.int64)
    geo = np.zeros(cells.GEO_SIZE)
    head = np.empty(cells.max_cells(n), dtype=np.int64)
    links = np.empty((3, n), dtype=np.int64)
    side = math.sqrt(sense2) * (1.0 + 1e-6)
    lx = 0.0 if period is None else period[0]
    ly = 0.0 if period is None else period[1]
    for t in range(frames):
        if t > 0 and _same_frame(X, Y, t, n):  # a swarm at rest: the same counts
            pairs[t] = pairs[t - 1]
            for i in range(n):
                NN[i, t] = NN[i, t - 1]
                MC[i, t] = MC[i, t - 1]
            continue
        big = _frame_positions(X, Y, t, n, period, xr, yr, xs, ys)
        box = _frame_box(xs, ys, n, period)
        x0, y0, width, height = box
        eps = _MARGIN * (big + width + height)
        cells.make_geometry(width, height, max(side, eps), n, geo, x0, y0, eps)
        cells.build(xs, ys, n, geo, head, links)
        close = 0
        for i in range(n):
            best, near = _nearest_and_close(xr, yr, xs, ys, i, n, sense2, geo, head, links, period)
            NN[i, t] = best
            close += near
        pairs[t] = close
        margin = _MARGIN * (big + lx + ly + w)
        if not _window_counts(xr, xs, n, w, lx, margin, cx, s_ext, p_ext, ox):
            _window_counts_brute(xr, n, w, lx, cx)
        if not _window_counts(yr, ys, n, w, ly, margin, cy, s_ext, p_ext, oy):
            _window_counts_brute(yr, n, w, ly, cy)
        for i in range(n):
            MC[i, t] = cx[i] + MODE_SHIFT * cy[i]
