"""Cell lists (a uniform grid) for the neighbour searches of big swarms: pure numba.

A W x H rectangle from (x0, y0) is cut into nx x ny equal cells of at least a given side;
``build`` files the agents by cell (a linked list per cell: ``head`` per cell, ``links``
(3, N): next, previous and cell of every agent), ``relink`` refiles an agent that moved,
and ``gather`` lists the agents of the cells that meet an axis-aligned box. A search only
ever gets a superset of the agents it needs: the exact test on each candidate is the
brute-force kernel's own, so the results do not depend on the grid (docs/model.md, "Big
swarms"). Coordinates are binned with a rounding slack ``geo[_EPS]`` added to every box,
far above the rounding error of the binning.

On a torus (``periodic``) cell indices wrap; a box spanning all the cells of an axis
visits each of them once, so no agent is listed twice.

``geo`` (float64, GEO_SIZE): cell width, cell height, nx, ny, the binning slack and the
origin (x0, y0). Shared by the simulator and the metrics.
"""

from __future__ import annotations

import math

import numba

__all__ = [
    "GEO_SIZE",
    "make_geometry",
    "max_cells",
    "build",
    "relink",
    "gather",
    "cell_of",
    "cell_count",
]

_jit = numba.njit(cache=True, error_model="numpy", _nrt=False)
_inline = numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")

_CW, _CH, _NX, _NY, _EPS, _X0, _Y0 = range(7)
GEO_SIZE = 7
_NEXT, _PREV, _CELL = range(3)
_CELLS_PER_AGENT = 16.0  # at most about this many cells per agent: memory and build time


@_jit
def make_geometry(width, height, side, n, geo, x0=0.0, y0=0.0, eps=-1.0):
    """Fill ``geo`` for a W x H rectangle from (x0, y0) and cells of side >= ``side``,
    enlarged so that there are at most ``max_cells(n)`` cells.
    The binning slack is ``eps``, by default 1e-9 (W + H)."""
    side = max(side, math.sqrt(width * height / (_CELLS_PER_AGENT * n + 1.0)))
    nx = max(1, int(width / side))
    ny = max(1, int(height / side))
    geo[_CW] = width / nx
    geo[_CH] = height / ny
    geo[_NX] = nx
    geo[_NY] = ny
    geo[_EPS] = 1e-9 * (width + height) if eps < 0.0 else eps
    geo[_X0] = x0
    geo[_Y0] = y0


@_jit
def max_cells(n):
    """An upper bound of ``cell_count`` for n agents, whatever the rectangle."""
    return int(_CELLS_PER_AGENT * n) + 2


@_jit
def cell_count(geo):
    return int(geo[_NX]) * int(geo[_NY])


@_inline
def _bin(v, size, cells):
    """The cell index of coordinate v, clamped onto [0, cells)."""
    k = math.floor(v / size)
    return int(min(max(k, 0.0), cells - 1.0))


@_inline
def cell_of(x, y, geo):
    cx = _bin(x - geo[_X0], geo[_CW], geo[_NX])
    return cx + int(geo[_NX]) * _bin(y - geo[_Y0], geo[_CH], geo[_NY])


@_jit
def build(xs, ys, n, geo, head, links):
    """File agents 0..n-1 by cell, each cell's list in increasing index order."""
    for c in range(cell_count(geo)):
        head[c] = -1
    for i in range(n - 1, -1, -1):
        _push(i, cell_of(xs[i], ys[i], geo), head, links)


@_inline
def _push(i, c, head, links):
    """File agent i first in cell c's list."""
    links[_NEXT, i] = head[c]
    links[_PREV, i] = -1
    links[_CELL, i] = c
    if head[c] >= 0:
        links[_PREV, head[c]] = i
    head[c] = i


@_inline
def relink(i, x, y, geo, head, links):
    """Refile agent i, now at (x, y), if it changed cells (order within a cell is then
    no longer by index: no search depends on it)."""
    c = cell_of(x, y, geo)
    old = links[_CELL, i]
    if c == old:
        return
    nxt = links[_NEXT, i]
    prv = links[_PREV, i]
    if prv >= 0:
        links[_NEXT, prv] = nxt
    else:
        head[old] = nxt
    if nxt >= 0:
        links[_PREV, nxt] = prv
    _push(i, c, head, links)


@_inline
def _span(lo, hi, size, cells, periodic):
    """The first cell and the number of cells along one axis that meet [lo, hi]."""
    a = math.floor(lo / size)
    b = math.floor(hi / size)
    if periodic:
        if b - a + 1.0 >= cells:
            return 0, int(cells)
        return int(a - cells * math.floor(a / cells)), int(b - a) + 1
    a = min(max(a, 0.0), cells - 1.0)
    b = min(max(b, 0.0), cells - 1.0)
    return int(a), int(b - a) + 1


@_inline
def gather(lo_x, hi_x, lo_y, hi_y, geo, head, links, periodic, cand):
    """Write into ``cand`` every agent filed in a cell meeting the box (widened by the
    binning slack); return how many."""
    pad = geo[_EPS]
    nx = int(geo[_NX])
    ny = int(geo[_NY])
    x0 = geo[_X0]
    y0 = geo[_Y0]
    ax, kx = _span(lo_x - x0 - pad, hi_x - x0 + pad, geo[_CW], geo[_NX], periodic)
    ay, ky = _span(lo_y - y0 - pad, hi_y - y0 + pad, geo[_CH], geo[_NY], periodic)
    m = 0
    for oy in range(ky):
        cy = ay + oy
        if cy >= ny:
            cy -= ny
        for ox in range(kx):
            cx = ax + ox
            if cx >= nx:
                cx -= nx
            j = head[cx + nx * cy]
            while j >= 0:
                cand[m] = j
                m += 1
                j = links[_NEXT, j]
    return m
