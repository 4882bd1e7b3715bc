"""Numba kernels of the swarm simulator (SPEC §2): pure arithmetic, no randomness, no I/O.

Conventions shared by every kernel:

- positions are float64 arrays (agents, 2), x then y, north is +y;
- a tree row is an int64 array of leaf codes (see ``swarmrules.trees.actions``), padded
  with -1; ``FAILING_LEAF`` (9) returns FAILURE and stops the Sequence;
- distances are compared squared; ``d_sense2`` and ``perc2`` are squared centre distances
  (``perc2`` may be ``inf``);
- the random action reads unit vectors ``cos_h``, ``sin_h`` (one per agent and tick,
  from ``heading_units``).

Nothing here depends on threading: ``simulate_batch`` runs independent swarms in a
``prange`` and each swarm's arithmetic is exactly that of ``simulate_one``. No kernel uses
fastmath; loops that matter are written without branches so that LLVM vectorises them.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "AGGREGATION",
    "DISPERSION",
    "SEPARATION",
    "CLUSTERING",
    "RANDOM",
    "NORTH_EAST",
    "NORTH_WEST",
    "SOUTH_EAST",
    "SOUTH_WEST",
    "FAILING",
    "END",
    "N_ACTIONS",
    "MIN_NORM",
    "COINCIDENT",
    "totals",
    "WORK_COLUMNS",
    "tree_counts",
    "constant_part",
    "pair_sums",
    "nearest",
    "heading_units",
    "desired_into",
    "clamp",
    "relax",
    "sort_front_first",
    "collide",
    "inside",
    "max_overlap",
    "step",
    "simulate_one",
    "simulate_batch",
]

# Leaf codes: the order of swarmrules.trees.actions.ACTIONS (checked by the tests).
AGGREGATION = 0
DISPERSION = 1
SEPARATION = 2
CLUSTERING = 3
RANDOM = 4
NORTH_EAST = 5
NORTH_WEST = 6
SOUTH_EAST = 7
SOUTH_WEST = 8
FAILING = 9
END = -1
N_ACTIONS = 9

MIN_NORM = 1e-9  # below this the summed desired vector means "stand still"
COINCIDENT = 1e-12  # two centres closer than this have no direction between them
_COINCIDENT2 = COINCIDENT * COINCIDENT
_DIAG = 1.0 / math.sqrt(2.0)
_GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))
_SLIDE_CLEARANCE = 1e-9  # relative outward bias of a slide along a disc

# sin and cos of headings (see ``heading_units``): pi/2 in two parts, fdlibm coefficients
_TWO_OVER_PI = 2.0 / math.pi
_PIO2_HI = 1.57079632673412561417e00  # the first 33 bits of pi/2: k * _PIO2_HI is exact
_PIO2_LO = 6.07710050650619224932e-11  # pi/2 - _PIO2_HI
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11

# error_model="numpy": a division by zero gives inf/nan instead of a check per division
# (every division that matters is guarded); it lets the pair loops vectorise.
_jit = numba.njit(cache=True, error_model="numpy")
_inline = numba.njit(cache=True, error_model="numpy", inline="always")  # per-agent helpers


# --------------------------------------------------------------------------- actions
#
# A tree reaches the kernels as the counts of the actions its executed leaves hold (the
# leaves before the first FAILING leaf): the Sequence's output for agent i is
#
#     s_i = nA*A_i + nD*D_i + nS*S_i + nC*C_i + nR*R_i + (nNE*NE + nNW*NW + nSE*SE + nSW*SW)
#
# summed in this fixed order, so trees holding the same multiset of leaves move
# identically, bit for bit, whatever the order of their leaves. Pairwise quantities
# (separation, clustering, aggregation with a perception range) come from one loop over
# the pairs i < j, which visits every agent's neighbours in increasing index order.

# columns of the per-agent work array filled by ``pair_sums``
_SEP_X, _SEP_Y, _NEAR_D2, _NEAR_X, _NEAR_Y, _SEEN_X, _SEEN_Y, _SEEN_N = range(8)
WORK_COLUMNS = 8


@_jit
def tree_counts(leaves, counts):
    """Fill counts (N_ACTIONS,) with the actions of the leaves executed each tick; return
    the Sequence's status (False when a FAILING leaf stops it)."""
    counts[:] = 0
    for k in range(leaves.shape[0]):
        leaf = leaves[k]
        if leaf == END:
            break
        if leaf == FAILING:
            return False
        counts[leaf] += 1
    return True


@_jit
def constant_part(counts):
    """The summed vector of the compass actions, the same for every agent."""
    cx = counts[NORTH_EAST] * _DIAG - counts[NORTH_WEST] * _DIAG
    cy = counts[NORTH_EAST] * _DIAG + counts[NORTH_WEST] * _DIAG
    cx = cx + counts[SOUTH_EAST] * _DIAG - counts[SOUTH_WEST] * _DIAG
    cy = cy - counts[SOUTH_EAST] * _DIAG - counts[SOUTH_WEST] * _DIAG
    return cx, cy


@_inline
def _unit_or_zero(x, y, eps):
    n = math.sqrt(x * x + y * y)
    if n < eps:
        return 0.0, 0.0
    return x / n, y / n


@_jit
def totals(pos):
    """Sum of all x and of all y: the centroid of the others without a loop per agent."""
    tx = 0.0
    ty = 0.0
    for i in range(pos.shape[0]):
        tx += pos[i, 0]
        ty += pos[i, 1]
    return tx, ty


@_jit
def pair_sums(pos, d_sense2, perc2, do_sep, do_seen, work):
    """One pass over pairs i < j filling ``work`` (N, WORK_COLUMNS) with the separation
    sums and the sum and count of the agents within perception. Every agent's terms are
    added in increasing order of the other agent's index (agent i's running sums are
    held in registers while j runs over i + 1 .. N - 1)."""
    n = pos.shape[0]
    for i in range(n):
        for c in (_SEP_X, _SEP_Y, _SEEN_X, _SEEN_Y, _SEEN_N):
            work[i, c] = 0.0
    for i in range(n - 1):
        xi = pos[i, 0]
        yi = pos[i, 1]
        sep_x = work[i, _SEP_X]
        sep_y = work[i, _SEP_Y]
        seen_x = work[i, _SEEN_X]
        seen_y = work[i, _SEEN_Y]
        seen_n = work[i, _SEEN_N]
        for j in range(i + 1, n):
            dx = xi - pos[j, 0]
            dy = yi - pos[j, 1]
            d2 = dx * dx + dy * dy
            if do_sep and d2 <= d_sense2 and d2 >= _COINCIDENT2:
                d = math.sqrt(d2)
                ux = dx / d
                uy = dy / d
                sep_x += ux
                sep_y += uy
                work[j, _SEP_X] -= ux
                work[j, _SEP_Y] -= uy
            if do_seen and d2 <= perc2:
                seen_x += pos[j, 0]
                seen_y += pos[j, 1]
                seen_n += 1.0
                work[j, _SEEN_X] += xi
                work[j, _SEEN_Y] += yi
                work[j, _SEEN_N] += 1.0
        work[i, _SEP_X] = sep_x
        work[i, _SEP_Y] = sep_y
        work[i, _SEEN_X] = seen_x
        work[i, _SEEN_Y] = seen_y
        work[i, _SEEN_N] = seen_n


@_jit
def nearest(pos, perc2, work):
    """Every agent's nearest other agent within perception into ``work``: squared
    distance (inf if none) and offset; ties go to the lower index (pairs i < j are
    visited in order; agent i's best so far is held in registers while j runs)."""
    n = pos.shape[0]
    for i in range(n):
        work[i, _NEAR_D2] = np.inf
    for i in range(n - 1):
        xi = pos[i, 0]
        yi = pos[i, 1]
        best = work[i, _NEAR_D2]
        bx = work[i, _NEAR_X]
        by = work[i, _NEAR_Y]
        for j in range(i + 1, n):
            dx = xi - pos[j, 0]
            dy = yi - pos[j, 1]
            d2 = dx * dx + dy * dy
            if d2 <= perc2:
                if d2 < best:
                    best = d2
                    bx = -dx
                    by = -dy
                if d2 < work[j, _NEAR_D2]:
                    work[j, _NEAR_D2] = d2
                    work[j, _NEAR_X] = dx
                    work[j, _NEAR_Y] = dy
        work[i, _NEAR_D2] = best
        work[i, _NEAR_X] = bx
        work[i, _NEAR_Y] = by


@_inline
def _aggregation(pos, i, perc2, tx, ty, work):
    """Unit vector towards the centroid of the other agents within perception; with
    unlimited perception the centroid comes from the totals ``tx``, ``ty``."""
    n = pos.shape[0]
    xi = pos[i, 0]
    yi = pos[i, 1]
    if perc2 == np.inf:
        if n < 2:
            return 0.0, 0.0
        return _unit_or_zero((tx - xi) / (n - 1) - xi, (ty - yi) / (n - 1) - yi, COINCIDENT)
    count = work[i, _SEEN_N]
    if count == 0.0:
        return 0.0, 0.0
    cx = work[i, _SEEN_X] / count - xi
    cy = work[i, _SEEN_Y] / count - yi
    return _unit_or_zero(cx, cy, COINCIDENT)


@_inline
def _clustering(work, i):
    """Unit vector towards the nearest other agent within perception; zero if none or if
    it sits on the agent."""
    d2 = work[i, _NEAR_D2]
    if d2 < _COINCIDENT2 or d2 == np.inf:
        return 0.0, 0.0
    d = math.sqrt(d2)
    return work[i, _NEAR_X] / d, work[i, _NEAR_Y] / d


@_jit
def desired_into(counts, pos, cos_h, sin_h, d_sense2, perc2, work, vectors):
    """Every agent's summed leaf vector at this tick into vectors (N, 2), from the action
    counts of its tree (``tree_counts``); ``work`` is scratch (N, WORK_COLUMNS)."""
    n_a = counts[AGGREGATION]
    n_d = counts[DISPERSION]
    n_s = counts[SEPARATION]
    n_c = counts[CLUSTERING]
    n_r = counts[RANDOM]
    do_agg = n_a > 0 or n_d > 0
    do_seen = do_agg and perc2 != np.inf
    if n_s > 0 or do_seen:
        pair_sums(pos, d_sense2, perc2, n_s > 0, do_seen, work)
    if n_c > 0:
        nearest(pos, perc2, work)
    tx, ty = totals(pos)
    kx, ky = constant_part(counts)
    for i in range(pos.shape[0]):
        sx = 0.0
        sy = 0.0
        if do_agg:
            ax, ay = _aggregation(pos, i, perc2, tx, ty, work)
            sx += n_a * ax
            sy += n_a * ay
            sx += n_d * -ax
            sy += n_d * -ay
        if n_s > 0:
            ux, uy = _unit_or_zero(work[i, _SEP_X], work[i, _SEP_Y], COINCIDENT)
            sx += n_s * ux
            sy += n_s * uy
        if n_c > 0:
            ux, uy = _clustering(work, i)
            sx += n_c * ux
            sy += n_c * uy
        if n_r > 0:
            sx += n_r * cos_h[i]
            sy += n_r * sin_h[i]
        vectors[i, 0] = sx + kx
        vectors[i, 1] = sy + ky


@_jit
def heading_units(headings, cos_h, sin_h):
    """(cos h, sin h) of every heading, as a branch-free polynomial that vectorises
    (libm's cos and sin are called one at a time and cost ten times more).

    Cody-Waite reduction to r in [-pi/4, pi/4] with h = k pi/2 + r, then the fdlibm
    kernels for sin and cos of r (error below 1 ulp for |h| up to about 1e5; headings
    are in [0, 2 pi)), then the quadrant k mod 4 swaps and negates."""
    for i in range(headings.shape[0]):
        h = headings[i]
        k = math.floor(h * _TWO_OVER_PI + 0.5)
        r = (h - k * _PIO2_HI) - k * _PIO2_LO
        z = r * r
        s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
        hz = 0.5 * z
        w = 1.0 - hz
        tail = z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
        c = w + (((1.0 - w) - hz) + tail)
        q = int(k)
        odd = (q & 1) == 1
        high = (q & 2) == 2
        x = s if odd else c
        y = c if odd else s
        cos_h[i] = -x if odd != high else x
        sin_h[i] = -y if high else y


# ------------------------------------------------------------------------- collisions
#
# Agents are hard discs of radius r. Once every agent has its destination (from the
# positions of the previous tick, clamped inside the walls), the moves are carried out one
# agent at a time, front first: by decreasing key, the key of an agent being how far
# ahead it is along its own displacement, measured from the swarm's centroid (``step``);
# ties go to the lower index. The front of a pile therefore moves before those behind it,
# and a swarm moving as one block moves as one block. Each agent, the others standing
# where they are at that moment (moved or not yet):
#
# 1. goes to its destination if no disc overlaps it there (as a discrete-time
#    simulation allows, it may pass another disc on the way);
# 2. otherwise travels along its path until it first touches a disc, then slides along
#    the tangent of that disc for the rest of its displacement (clamped to the walls),
#    if no disc overlaps it at the end of the slide; otherwise it stays at the contact.
#
# Every move ends where the agent overlaps nobody, so a configuration without overlap
# stays without overlap, whatever the density: piles against walls and dense aggregates
# need no iteration (Gauss-Seidel relaxation alone cannot get a pile in a corner below
# 0.1 m of overlap within 50 passes, and costs 50 passes every tick).
#
# A configuration that starts with overlaps (positions given by the user) is repaired by
# relaxation: up to ``passes`` Gauss-Seidel passes over pairs i < j push both agents of an
# overlapping pair apart by half the overlap along the line of centres, each pass followed
# by clamping to the walls, stopping once a pass meets no overlap of ``tolerance`` or more.


@_jit
def clamp(pos, radius, width, height):
    """Keep every centre inside [r, W - r] x [r, H - r]."""
    hi_x = width - radius
    hi_y = height - radius
    for i in range(pos.shape[0]):
        pos[i, 0] = min(max(pos[i, 0], radius), hi_x)
        pos[i, 1] = min(max(pos[i, 1], radius), hi_y)


@_jit
def _pair_direction(i, j, n):
    """A fixed direction for two coincident centres, from their indices."""
    angle = (i * n + j) * _GOLDEN_ANGLE
    return math.cos(angle), math.sin(angle)


@_jit
def _relax_pass(pos, diameter):
    """One Gauss-Seidel pass over pairs i < j; returns the largest overlap it met."""
    n = pos.shape[0]
    diam2 = diameter * diameter
    worst = 0.0
    for i in range(n - 1):
        for j in range(i + 1, n):
            dx = pos[j, 0] - pos[i, 0]
            dy = pos[j, 1] - pos[i, 1]
            d2 = dx * dx + dy * dy
            if d2 >= diam2:
                continue
            d = math.sqrt(d2)
            overlap = diameter - d
            worst = max(worst, overlap)
            if d < COINCIDENT:
                ux, uy = _pair_direction(i, j, n)
            else:
                ux = dx / d
                uy = dy / d
            half = 0.5 * overlap
            pos[i, 0] -= ux * half
            pos[i, 1] -= uy * half
            pos[j, 0] += ux * half
            pos[j, 1] += uy * half
    return worst


@_jit
def relax(pos, radius, width, height, passes, tolerance):
    """Up to ``passes`` relaxation passes, each followed by clamping to the walls; stops
    once a pass meets no overlap of ``tolerance`` or more. True when it got there."""
    diameter = 2.0 * radius
    for _ in range(passes):
        worst = _relax_pass(pos, diameter)
        clamp(pos, radius, width, height)
        if worst < tolerance:
            return True
    return False


@_jit
def sort_front_first(keys, order):
    """Insertion sort of ``order`` by key, largest first, ties by lower index.

    The result does not depend on the order's initial permutation; keeping it from the
    previous tick only makes the sort cheap."""
    for a in range(1, order.shape[0]):
        o = order[a]
        k = keys[o]
        b = a - 1
        while b >= 0 and (keys[order[b]] < k or (keys[order[b]] == k and order[b] > o)):
            order[b + 1] = order[b]
            b -= 1
        order[b + 1] = o


@_inline
def _stuck(xs, ys, j, ax, ay, ex, ey, reach2):
    """Whether moving from (ax, ay) along (ex, ey) approaches agent j while touching it
    (a contact at the very start of the path)."""
    wx = ax - xs[j]
    wy = ay - ys[j]
    return wx * ex + wy * ey < 0.0 and wx * wx + wy * wy - reach2 <= 0.0


@_inline
def _first_contact(xs, ys, times, i, ax, ay, ex, ey, reach2, hint):
    """How far (a fraction of (ex, ey)) agent i can travel from (ax, ay) before it
    touches another agent, and which one (-1 if none; the lowest index on a tie).
    Agents it is moving away from never stop it, even when already touching.

    ``hint`` (an agent index or -1) is tried first: when it stops the agent at the start
    of its path, only lower indices can change the answer, and the full scan is skipped.
    Otherwise the scan's first loop has no branch, so that it vectorises; ``times`` is
    scratch (N,)."""
    if hint >= 0 and hint != i and _stuck(xs, ys, hint, ax, ay, ex, ey, reach2):
        for j in range(hint):
            if j != i and _stuck(xs, ys, j, ax, ay, ex, ey, reach2):
                return 0.0, j
        return 0.0, hint
    ee = ex * ex + ey * ey
    for j in range(xs.shape[0]):
        wx = ax - xs[j]
        wy = ay - ys[j]
        half_b = wx * ex + wy * ey  # < 0: approaching j
        c = wx * wx + wy * wy - reach2  # <= 0: touching or overlapping j already
        disc = half_b * half_b - ee * c  # <= 0: the path passes j by
        t = c / (math.sqrt(max(disc, 0.0)) - half_b)  # the smaller root, computed stably
        times[j] = max(t, 0.0) if (half_b < 0.0 and disc > 0.0) else 2.0
    times[i] = 2.0
    lam = 1.0
    hit = -1
    for j in range(xs.shape[0]):
        if times[j] < lam:
            lam = times[j]
            hit = j
    return lam, hit


@_inline
def _overlapped(xs, ys, i, x, y, reach2, hint, find):
    """An agent that agent i centred at (x, y) would overlap, or -1 if there is none.

    ``hint`` (an index or -1) is tried first; then one branch-free loop counts the
    overlaps (it vectorises), and only when there is one, and ``find`` asks for it, is
    it looked for (otherwise N is returned)."""
    if hint >= 0 and hint != i:
        dx = x - xs[hint]
        dy = y - ys[hint]
        if dx * dx + dy * dy < reach2:
            return hint
    hits = 0
    for j in range(xs.shape[0]):
        dx = x - xs[j]
        dy = y - ys[j]
        hits += dx * dx + dy * dy < reach2
    dx = x - xs[i]
    dy = y - ys[i]
    if hits == (1 if dx * dx + dy * dy < reach2 else 0):
        return -1
    if not find:
        return xs.shape[0]
    for j in range(xs.shape[0]):
        dx = x - xs[j]
        dy = y - ys[j]
        if j != i and dx * dx + dy * dy < reach2:
            return j
    return -1


@_inline
def _move_agent(xs, ys, times, hints, dest, i, radius, width, height):
    """Carry out agent i's move from (xs[i], ys[i]) to dest[i] (inside the walls).

    A free destination is taken. Otherwise the agent travels along its path until the
    first contact, then slides along the tangent of the disc touched for the rest of its
    displacement, if the end of that slide is free. ``hints`` (2, N) keeps the agents
    that stopped it last time, to be tried first (they speed the searches up without
    changing their results)."""
    reach2 = (2.0 * radius) ** 2
    ax = xs[i]
    ay = ys[i]
    ex = dest[i, 0] - ax
    ey = dest[i, 1] - ay
    if ex == 0.0 and ey == 0.0:
        return
    if _overlapped(xs, ys, i, dest[i, 0], dest[i, 1], reach2, hints[0, i], False) < 0:
        xs[i] = dest[i, 0]
        ys[i] = dest[i, 1]
        return
    lam, hit = _first_contact(xs, ys, times, i, ax, ay, ex, ey, reach2, hints[0, i])
    if hit < 0:  # overlapping already at the start, and moving away: go on
        xs[i] = dest[i, 0]
        ys[i] = dest[i, 1]
        return
    hints[0, i] = hit
    px = ax + lam * ex
    py = ay + lam * ey
    xs[i] = px
    ys[i] = py
    # slide: the rest of the displacement without its component towards the disc hit
    nx = px - xs[hit]
    ny = py - ys[hit]
    nn = nx * nx + ny * ny
    if nn < _COINCIDENT2:
        return
    rx = (1.0 - lam) * ex
    ry = (1.0 - lam) * ey
    into = (rx * nx + ry * ny) / nn - _SLIDE_CLEARANCE
    if into >= 0.0:
        return
    sx = min(max(px + rx - into * nx, radius), width - radius)
    sy = min(max(py + ry - into * ny, radius), height - radius)
    block = _overlapped(xs, ys, i, sx, sy, reach2, hints[1, i], True)
    if block < 0:
        xs[i] = sx
        ys[i] = sy
    else:
        hints[1, i] = block


@_jit
def collide(
    pos, prev, dest, keys, order, lanes, hints, radius, width, height, passes, tolerance, clean
):
    """Carry out the moves from ``prev`` to ``dest`` (destinations inside the walls) one
    agent at a time, front first, writing ``pos``. ``clean`` tells that ``prev`` has no
    overlap of ``tolerance`` or more; returns the same for ``pos``. ``lanes`` (3, N) is
    scratch; ``hints`` (2, N) int64 carries over from tick to tick (see ``_move_agent``;
    it speeds the searches up without changing their results)."""
    n = pos.shape[0]
    sort_front_first(keys, order)
    xs = lanes[0]
    ys = lanes[1]
    times = lanes[2]
    for i in range(n):
        xs[i] = prev[i, 0]
        ys[i] = prev[i, 1]
    for a in range(n):
        _move_agent(xs, ys, times, hints, dest, order[a], radius, width, height)
    for i in range(n):
        pos[i, 0] = xs[i]
        pos[i, 1] = ys[i]
    if clean:
        return True
    return relax(pos, radius, width, height, passes, tolerance)


@_jit
def inside(pos, radius, width, height):
    """Whether every centre is inside [r, W - r] x [r, H - r]."""
    for i in range(pos.shape[0]):
        x = pos[i, 0]
        y = pos[i, 1]
        if not (radius <= x <= width - radius and radius <= y <= height - radius):
            return False
    return True


@_jit
def max_overlap(pos, radius):
    """Largest pairwise overlap 2r - d (0 when no pair overlaps)."""
    n = pos.shape[0]
    diameter = 2.0 * radius
    worst = 0.0
    for i in range(n - 1):
        for j in range(i + 1, n):
            dx = pos[j, 0] - pos[i, 0]
            dy = pos[j, 1] - pos[i, 1]
            worst = max(worst, diameter - math.sqrt(dx * dx + dy * dy))
    return worst


# ------------------------------------------------------------------------- simulation
@_jit
def step(counts, prev, dest, keys, cos_h, sin_h, speed, tick, d_sense2, perc2, work, walls):
    """Every agent's destination ``dest`` (prev + velocity * tick, clamped inside the
    ``walls`` (r, W - r, H - r)) and its key for the order of the moves (how far ahead it
    is along its own displacement, from the swarm's centroid), from the positions
    ``prev`` of the previous tick."""
    n = prev.shape[0]
    desired_into(counts, prev, cos_h, sin_h, d_sense2, perc2, work, dest)  # summed vectors
    tx, ty = totals(prev)
    gx = tx / n
    gy = ty / n
    lo, hi_x, hi_y = walls
    for i in range(n):
        sx = dest[i, 0]
        sy = dest[i, 1]
        norm = math.sqrt(sx * sx + sy * sy)
        dx = 0.0
        dy = 0.0
        if norm >= MIN_NORM:
            dx = (speed * sx / norm) * tick
            dy = (speed * sy / norm) * tick
        keys[i] = (prev[i, 0] - gx) * dx + (prev[i, 1] - gy) * dy
        dest[i, 0] = min(max(prev[i, 0] + dx, lo), hi_x)
        dest[i, 1] = min(max(prev[i, 1] + dy, lo), hi_y)


@_jit
def simulate_one(
    leaves,
    initial,
    headings,
    speed,
    tick,
    radius,
    width,
    height,
    d_sense,
    perception,
    passes,
    tolerance,
    out,
):
    """One swarm: out (ticks + 1, N, 2) is filled, frame 0 being ``initial``."""
    n = initial.shape[0]
    d_sense2 = d_sense * d_sense
    perc2 = perception * perception
    counts = np.zeros(N_ACTIONS, dtype=np.int64)
    tree_counts(leaves, counts)
    cos_h = np.zeros(n)
    sin_h = np.zeros(n)
    dest = np.zeros((n, 2))
    keys = np.zeros(n)
    order = np.arange(n)
    lanes = np.zeros((3, n))
    hints = np.full((2, n), -1, dtype=np.int64)
    work = np.zeros((n, WORK_COLUMNS))
    out[0] = initial
    clean = max_overlap(initial, radius) < tolerance and inside(initial, radius, width, height)
    walls = (radius, width - radius, height - radius)
    for t in range(headings.shape[0]):
        if counts[RANDOM] > 0:
            heading_units(headings[t], cos_h, sin_h)
        prev = out[t]
        cur = out[t + 1]
        step(counts, prev, dest, keys, cos_h, sin_h, speed, tick, d_sense2, perc2, work, walls)
        clean = collide(
            cur,
            prev,
            dest,
            keys,
            order,
            lanes,
            hints,
            radius,
            width,
            height,
            passes,
            tolerance,
            clean,
        )


@numba.njit(cache=True, parallel=True, error_model="numpy")
def simulate_batch(
    leaves,
    initial,
    headings,
    speed,
    tick,
    radius,
    width,
    height,
    d_sense,
    perception,
    passes,
    tolerance,
    out,
):
    """Many independent swarms; row b of every array is one swarm (see ``simulate_one``)."""
    for b in numba.prange(leaves.shape[0]):
        simulate_one(
            leaves[b],
            initial[b],
            headings[b],
            speed,
            tick,
            radius,
            width,
            height,
            d_sense,
            perception,
            passes,
            tolerance,
            out[b],
        )
