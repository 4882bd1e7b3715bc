"""The close pairs of ``beta_index`` for big swarms: groups of agents, blocks of frames.

``close_pairs`` counts, at every frame, the pairs closer than the beta threshold (frame
0's mean pair distance, about half the swarm's size), exactly as the brute-force pass
counts them: the same squared distance ``ex * ex + ey * ey`` in the same direction
(``image`` of the later agent's coordinate less the earlier's, in canonical order), the
same strict test ``d2 < beta2``. A threshold that large cannot be searched agent by
agent. Instead the agents are put in groups of about ``GROUP`` neighbours (cells of a
grid at frame 0) and the frames in blocks of ``FRAMES``; each group's bounding box over
a block bounds the distances of its agents to another group's at every frame of it:

* two groups surely within the threshold count all their pairs at once;
* two groups surely beyond it count none;
* failing that, each frame of the block is bounded on its own, from the offset between
  the two groups' anchors (their first agents) at that frame and each group's box of
  offsets from its anchor over the block: groups that move together stay as tight as
  at rest, so a pair surely within, or surely beyond, at every frame is counted whole
  frame by frame;
* the others have each pair tested at each frame of the block, vectorised over the
  frames, as the brute-force pass does.

"Surely" is with a margin of 1e-9 of the coordinates' size, some million times the
rounding error of the tests, so the counts are the brute force's, exact integers. The
groups only decide which pairs are tested, never a count, so they may spread as the
swarm moves. On a torus the boxes are in coordinates unwrapped in time and their bounds
are minimum images (docs/model.md, "Big swarms").
"""

from __future__ import annotations

import math

import numba
import numpy as np

from swarmrules.metrics.pairs import PAIR_SHIFT, image

__all__ = ["FRAMES", "GROUP", "close_pairs"]

FRAMES = 8  # frames per block, vectorised over; must divide kernels.LANES (fp its multiple)
GROUP = 8  # agents per group, on average (16: 1.2-2 times slower at 3,000-10,000)
_MARGIN = 1e-9
_REL = 1e-12  # relative slack of the squared bounds


@numba.njit(cache=True, inline="always")
def _image(d, length):
    """The minimum image of d on a period ``length`` (0: walls, d itself)."""
    if length == 0.0:
        return d
    return d - length * np.floor(d / length + 0.5)


@numba.njit(cache=True)
def _groups(X, Y, n, t0, lx, ly, perm, start, xs, ys, cell):
    """Agents sorted by the cell of a grid (about GROUP agents a cell) that holds them
    at frame t0: ``perm`` the agents, ``start`` the cells' offsets; returns the cells."""
    for i in range(n):
        x = X[i, t0]
        y = Y[i, t0]
        xs[i] = x - lx * np.floor(x / lx) if lx > 0.0 else x
        ys[i] = y - ly * np.floor(y / ly) if ly > 0.0 else y
    x0, x1, y0, y1 = xs.min(), xs.max(), ys.min(), ys.max()
    w = max(x1 - x0, 1e-300)
    h = max(y1 - y0, 1e-300)
    cells = max(1, n // GROUP)
    side = math.sqrt(w) * math.sqrt(h / cells)
    nx = max(1, int(min(w / side, float(cells))))
    ny = max(1, int(min(h / side, float(cells // nx))))
    for c in range(nx * ny + 1):
        start[c] = 0
    for i in range(n):
        gx = min(max(int(math.floor((xs[i] - x0) / w * nx)), 0), nx - 1)
        gy = min(max(int(math.floor((ys[i] - y0) / h * ny)), 0), ny - 1)
        cell[i] = gx + nx * gy
        start[cell[i] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[: nx * ny].copy()
    for i in range(n):  # in index order within a cell
        perm[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return nx * ny


@numba.njit(cache=True, inline="always")
def _axis_bounds(lo, hi, length):
    """(lowest, highest) |image(d)| for d in [lo, hi] (walls: length 0)."""
    if length == 0.0:
        if lo > 0.0:
            return lo, hi
        if hi < 0.0:
            return -hi, -lo
        return 0.0, max(-lo, hi)
    if hi - lo >= length:
        return 0.0, 0.5 * length
    a = _image(lo, length)
    b = a + (hi - lo)  # [a, b] is the interval moved next to 0, a in [-L/2, L/2)
    holds_multiple = a <= 0.0 <= b or b >= length  # of L: distance 0
    low = 0.0 if holds_multiple else min(abs(a), abs(b), abs(b - length))
    high = 0.5 * length if b >= 0.5 * length else max(abs(a), abs(b))
    return low, high


@numba.njit(cache=True)
def _test(GX, GY, gi, p0, p1, q0, q1, same, beta2, period, hits):
    """hits[t] += pairs (p, q), p in [p0, p1), q in [q0, q1) (q > p within a group),
    closer than the threshold at frame t of the block: the brute-force test (on a torus
    in its direction: the minimum image's rounding depends on it)."""
    for p in range(p0, p1):
        xp = GX[p]
        yp = GY[p]
        for q in range(p + 1 if same else q0, q1):
            xa, ya, xb, yb = xp, yp, GX[q], GY[q]
            if period is not None and gi[q] < gi[p]:
                xa, ya, xb, yb = xb, yb, xp, yp
            for t in range(FRAMES):
                ex = image(xb[t] - xa[t], period, 0)
                ey = image(yb[t] - ya[t], period, 1)
                hits[t] += 1.0 if ex * ex + ey * ey < beta2 else 0.0


@numba.njit(cache=True)
def _boxes(GX, GY, start, groups, box, rel):
    """box[g] = (x0, x1, y0, y1) of group g over the block's frames, rel[g] the same of
    its agents' offsets from its first agent (its anchor) frame by frame; returns the
    largest coordinate magnitude."""
    big = 0.0
    for g in range(groups):
        x0 = y0 = u0 = v0 = np.inf
        x1 = y1 = u1 = v1 = -np.inf
        a = start[g]
        for p in range(start[g], start[g + 1]):
            for t in range(FRAMES):
                x0 = min(x0, GX[p, t])
                x1 = max(x1, GX[p, t])
                y0 = min(y0, GY[p, t])
                y1 = max(y1, GY[p, t])
                u = GX[p, t] - GX[a, t]
                v = GY[p, t] - GY[a, t]
                u0 = min(u0, u)
                u1 = max(u1, u)
                v0 = min(v0, v)
                v1 = max(v1, v)
        box[g, 0], box[g, 1], box[g, 2], box[g, 3] = x0, x1, y0, y1
        rel[g, 0], rel[g, 1], rel[g, 2], rel[g, 3] = u0, u1, v0, v1
        if start[g + 1] > start[g]:
            big = max(big, abs(x0), abs(x1), abs(y0), abs(y1))
    return big


@numba.njit(cache=True, inline="always")
def _classify(lo_x, hi_x, lo_y, hi_y, eps, lo2, hi2):
    """1 surely within the threshold, -1 surely beyond, 0 unsure, from the bounds of
    |image(d)| on each axis (widened by eps)."""
    lo_x, lo_y = max(lo_x - eps, 0.0), max(lo_y - eps, 0.0)
    hi_x, hi_y = hi_x + eps, hi_y + eps
    if lo_x * lo_x + lo_y * lo_y > lo2:
        return -1
    if hi_x * hi_x + hi_y * hi_y < hi2:
        return 1
    return 0


@numba.njit(cache=True)
def _by_frame(GX, GY, a, b, rel, g, h, eps, lo2, lo_hi2, lx, ly, within):
    """Whether groups g and h (anchors a, b) are surely within or surely beyond the
    threshold at each frame of the block, from the anchors' offset at that frame and
    the groups' boxes of offsets from their anchors (tight when the groups move
    together); within[t] = 1 where surely within. False when some frame is unsure."""
    for t in range(FRAMES):
        dx = GX[b, t] - GX[a, t]
        dy = GY[b, t] - GY[a, t]
        lo_x, hi_x = _axis_bounds(dx + rel[h, 0] - rel[g, 1], dx + rel[h, 1] - rel[g, 0], lx)
        lo_y, hi_y = _axis_bounds(dy + rel[h, 2] - rel[g, 3], dy + rel[h, 3] - rel[g, 2], ly)
        k = _classify(lo_x, hi_x, lo_y, hi_y, eps, lo2, lo_hi2)
        if k == 0:
            return False
        within[t] = 1.0 if k == 1 else 0.0
    return True


@numba.njit(cache=True)
def close_pairs(X, Y, n, fp, beta2, pairs, period=None):
    """``pairs[t] += PAIR_SHIFT * (pairs closer than beta2 at frame t)`` for t < fp (a
    multiple of FRAMES), from the rows X, Y (agents x frames, canonical order; on a
    torus unwrapped in time), as the brute-force pass counts them. The groups are made
    again at each block's first frame."""
    lx = 0.0 if period is None else period[0]
    ly = 0.0 if period is None else period[1]
    perm = np.empty(n, dtype=np.int64)
    start = np.empty(n + 2, dtype=np.int64)
    xs = np.empty(n)
    ys = np.empty(n)
    cell = np.empty(n, dtype=np.int64)
    GX = np.empty((n, FRAMES))
    GY = np.empty((n, FRAMES))
    box = np.empty((n // GROUP + 1, 4))
    rel = np.empty((n // GROUP + 1, 4))
    within = np.empty(FRAMES)
    hits = np.zeros(FRAMES)  # float: the select vectorises; exact below 2**53
    hi2 = beta2 * (1.0 - _REL)
    lo2 = beta2 * (1.0 + _REL)
    for t0 in range(0, fp, FRAMES):
        groups = _groups(X, Y, n, t0, lx, ly, perm, start, xs, ys, cell)
        for p in range(n):
            for t in range(FRAMES):
                GX[p, t] = X[perm[p], t0 + t]
                GY[p, t] = Y[perm[p], t0 + t]
        big = _boxes(GX, GY, start, groups, box, rel)
        eps = _MARGIN * (big + lx + ly)
        hits[:] = 0
        full = 0
        for g in range(groups):
            p0, p1 = start[g], start[g + 1]
            for h in range(g, groups):
                q0, q1 = start[h], start[h + 1]
                if p0 == p1 or q0 == q1:
                    continue
                lo_x, hi_x = _axis_bounds(box[h, 0] - box[g, 1], box[h, 1] - box[g, 0], lx)
                lo_y, hi_y = _axis_bounds(box[h, 2] - box[g, 3], box[h, 3] - box[g, 2], ly)
                k = _classify(lo_x, hi_x, lo_y, hi_y, eps, lo2, hi2)
                if k == -1:
                    continue  # surely beyond
                m = (p1 - p0) * (p1 - p0 - 1) // 2 if g == h else (p1 - p0) * (q1 - q0)
                if k == 1:  # surely within
                    full += m
                elif g != h and _by_frame(GX, GY, p0, q0, rel, g, h, eps, lo2, hi2, lx, ly, within):
                    for t in range(FRAMES):
                        hits[t] += m * within[t]
                else:
                    _test(GX, GY, perm, p0, p1, q0, q1, g == h, beta2, period, hits)
        for t in range(FRAMES):
            pairs[t0 + t] += PAIR_SHIFT * (full + hits[t])
