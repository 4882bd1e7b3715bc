"""Numba kernels of the swarm simulator (SPEC §2): pure arithmetic, no randomness, no I/O.

Conventions shared by every kernel:

- positions are float64 arrays (agents, 2), x then y, north is +y;
- a tree row is an int64 array of leaf codes (see ``swarmrules.trees.actions``), padded
  with -1; ``FAILING_LEAF`` (9) returns FAILURE and stops the Sequence;
- distances are compared squared; ``d_sense2`` and ``perc2`` are squared centre distances
  (``perc2`` may be ``inf``);
- the random action reads unit vectors ``cos_h``, ``sin_h`` (one per agent and tick,
  from ``heading_units``);
- per-agent scratch rows may run past the N agents, to M = ``lane_width(N)``, so that
  loops end on whole vectors: the padding's results are ignored, and in ``collide`` it
  holds discs at infinity, which touch nobody.

Nothing here depends on threading: ``simulate_batch`` runs independent swarms in a
``prange`` and each swarm's arithmetic is exactly that of ``simulate_one``. No kernel uses
fastmath; loops that matter are written without branches so that LLVM vectorises them.
A swarm without ``random`` that stops moving altogether is not ticked further: its later
frames repeat the last, as the ticks would.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from swarmrules import grid as cells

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
    "WORK_ROWS",
    "tree_counts",
    "constant_part",
    "split_axes",
    "separation_sums",
    "seen_sums",
    "nearest",
    "heading_units",
    "desired_into",
    "clamp",
    "relax",
    "sort_front_first",
    "lane_width",
    "collide",
    "inside",
    "max_overlap",
    "circular_mean",
    "step",
    "simulate_one",
    "simulate_batch",
    "simulate_batch_periodic",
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
_ONE_BITS = 0x3FF0000000000000  # the bits of 1.0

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
# _nrt=False: these kernels allocate nothing, and without numba's runtime no reference
# counts are kept: numba counts (atomically) every array view and every array argument
# of an inlined helper, which cost a fifth of the collision time. Only ``simulate_one``,
# which allocates its scratch, uses the runtime.
_jit = numba.njit(cache=True, error_model="numpy", _nrt=False)
_inline = numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")
_allocating = numba.njit(cache=True, error_model="numpy")


# ------------------------------------------------------------------------ boundaries
#
# ``period`` is None (solid walls) or the tuple (W, H) of a periodic arena (a torus).
# The kernels below take it as their last argument: numba compiles one version per
# type, and in the walls version (None) every ``period is None`` test is decided at
# compile time, so its arithmetic is the walls simulator's own, bit for bit and as fast.
# On a torus every displacement between two agents is the minimum image (each component
# brought into [-L/2, L/2]) and positions are wrapped onto [0, W) x [0, H).


@_inline
def _image(d, period, axis):
    """The minimum image of a displacement component ``d`` along ``axis`` (0: x, 1: y);
    ``d`` itself with walls. Valid for |d| < 1.5 L (positions in [0, L), short moves)."""
    if period is None:
        return d
    length = period[axis]
    half = 0.5 * length
    return d - length if d > half else (d + length if d < -half else d)


@_inline
def _wrap(v, period, axis):
    """A coordinate brought onto [0, L) (unchanged when already there)."""
    length = period[axis]
    if 0.0 <= v < length:
        return v
    w = v - length * math.floor(v / length)
    return w - length if w >= length else w + 0.0  # + 0.0: never -0.0


@_inline
def _place(v, lo, hi, period, axis):
    """A new coordinate: clamped to [lo, hi] with walls, wrapped on a torus."""
    if period is None:
        return min(max(v, lo), hi)
    return _wrap(v, period, axis)


# --------------------------------------------------------------------------- actions
#
# A tree reaches the kernels as the counts of the actions its executed leaves hold (the
# leaves before the first FAILING leaf): the Sequence's output for agent i is
#
#     s_i = nA*A_i + nD*D_i + nS*S_i + nC*C_i + nR*R_i + (nNE*NE + nNW*NW + nSE*SE + nSW*SW)
#
# summed in this fixed order, so trees holding the same multiset of leaves move
# identically, bit for bit, whatever the order of their leaves. Pairwise quantities
# (separation, clustering, aggregation with a perception range) come from loops that
# visit every agent's neighbours in increasing index order.

# Rows of the work array (WORK_ROWS, M): the positions split by axis, the summed vectors,
# then the sums of the pair loops. Every loop over the agents reads and writes whole rows;
# the rows reach the loops as separate arguments of functions that are not inlined: LLVM
# vectorises a loop over separate arrays, and not one over rows of one array. Rows may be
# longer than the N agents (M = ``lane_width(N)`` in the simulator): the loops over every
# agent run over the padding too (its results unused), so that they end on a whole
# vector; the loops over the other agents stop at N.
_X, _Y, _VX, _VY, _SEP_X, _SEP_Y, _NEAR_D2, _NEAR_X, _NEAR_Y, _SEEN_X, _SEEN_Y, _SEEN_N = range(12)
WORK_ROWS = 12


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
def split_axes(pos, work):
    """Copy the positions (N, 2) into work rows _X and _Y."""
    for i in range(pos.shape[0]):
        work[_X, i] = pos[i, 0]
        work[_Y, i] = pos[i, 1]


@_jit
def separation_sums(xs, ys, n, d_sense2, sep_x, sep_y, period=None):
    """Every agent's sum of the unit vectors from the agents within sensing distance
    towards it: one pass over the pairs i < j, so that the square root and divisions are
    paid for near pairs only (most are not). Every agent's terms are added in increasing
    order of the other agent's index (agent i's sums are held in registers while j runs
    over i + 1 .. N - 1)."""
    sep_x[:] = 0.0
    sep_y[:] = 0.0
    for i in range(n - 1):
        xi = xs[i]
        yi = ys[i]
        sx = sep_x[i]
        sy = sep_y[i]
        for j in range(i + 1, n):
            dx = _image(xi - xs[j], period, 0)
            dy = _image(yi - ys[j], period, 1)
            d2 = dx * dx + dy * dy
            if d2 <= d_sense2 and d2 >= _COINCIDENT2:
                d = math.sqrt(d2)
                ux = dx / d
                uy = dy / d
                sx += ux
                sy += uy
                sep_x[j] -= ux
                sep_y[j] -= uy
        sep_x[i] = sx
        sep_y[i] = sy


# The two loops below visit, for every agent, the others in increasing index order, as
# the fixed order of their sums requires, with the agents in the inner loop, each with
# its own sums, so that it vectorises.


@_jit
def seen_sums(xs, ys, n, perc2, seen_x, seen_y, seen_n, period=None):
    """Every agent's sum of the positions, and count, of the others within perception
    (on a torus, of their images nearest to the agent)."""
    seen_x[:] = 0.0
    seen_y[:] = 0.0
    seen_n[:] = 0.0
    for j in range(n):
        xj = xs[j]
        yj = ys[j]
        for i in range(xs.shape[0]):
            dx = _image(xs[i] - xj, period, 0)
            dy = _image(ys[i] - yj, period, 1)
            seen = (dx * dx + dy * dy <= perc2) & (i != j)
            if period is None:
                ix = xj
                iy = yj
            else:
                ix = xs[i] - dx
                iy = ys[i] - dy
            seen_x[i] = seen_x[i] + ix if seen else seen_x[i]
            seen_y[i] = seen_y[i] + iy if seen else seen_y[i]
            seen_n[i] = seen_n[i] + 1.0 if seen else seen_n[i]


@_jit
def nearest(xs, ys, n, perc2, near_d2, near_x, near_y, period=None):
    """Every agent's nearest other agent within perception: squared distance (inf if
    none) and offset towards it; ties go to the lower index."""
    near_d2[:] = np.inf
    for j in range(n):
        xj = xs[j]
        yj = ys[j]
        for i in range(xs.shape[0]):
            dx = _image(xj - xs[i], period, 0)
            dy = _image(yj - ys[i], period, 1)
            d2 = dx * dx + dy * dy
            closer = (d2 <= perc2) & (d2 < near_d2[i]) & (i != j)
            near_d2[i] = d2 if closer else near_d2[i]
            near_x[i] = dx if closer else near_x[i]
            near_y[i] = dy if closer else near_y[i]


@_jit
def others_sums(xs, ys, n, tx, ty, seen_x, seen_y, seen_n):
    """Unlimited perception: every agent sees all the others, whose sum is the totals
    ``tx``, ``ty`` less its own position."""
    for i in range(xs.shape[0]):
        seen_x[i] = tx - xs[i]
        seen_y[i] = ty - ys[i]
        seen_n[i] = n - 1.0


@_jit
def add_aggregation(xs, ys, seen_x, seen_y, seen_n, n_a, n_d, vx, vy):
    """Add n_a times aggregation and n_d times dispersion: the unit vector towards the
    centroid of the agents seen (zero if none, or if the agent is on it), and its
    opposite."""
    for i in range(xs.shape[0]):
        count = seen_n[i]
        cx = seen_x[i] / count - xs[i]
        cy = seen_y[i] / count - ys[i]
        norm = math.sqrt(cx * cx + cy * cy)
        none = (count == 0.0) | (norm < COINCIDENT)
        ax = 0.0 if none else cx / norm
        ay = 0.0 if none else cy / norm
        vx[i] += n_a * ax
        vy[i] += n_a * ay
        vx[i] += n_d * -ax
        vy[i] += n_d * -ay


@_jit
def add_separation(sep_x, sep_y, n_s, vx, vy):
    """Add n_s times separation: the unit vector of the separation sums (zero if they
    nearly cancel)."""
    for i in range(sep_x.shape[0]):
        sx = sep_x[i]
        sy = sep_y[i]
        norm = math.sqrt(sx * sx + sy * sy)
        none = norm < COINCIDENT
        vx[i] += n_s * (0.0 if none else sx / norm)
        vy[i] += n_s * (0.0 if none else sy / norm)


@_jit
def add_clustering(near_d2, near_x, near_y, n_c, vx, vy):
    """Add n_c times clustering: the unit vector towards the nearest other agent within
    perception (zero if none, or if it sits on the agent)."""
    for i in range(near_d2.shape[0]):
        d2 = near_d2[i]
        d = math.sqrt(d2)
        none = (d2 < _COINCIDENT2) | (d2 == np.inf)
        vx[i] += n_c * (0.0 if none else near_x[i] / d)
        vy[i] += n_c * (0.0 if none else near_y[i] / d)


@_jit
def add_random(cos_h, sin_h, n_r, vx, vy):
    """Add n_r times ``random``: the unit vectors of the headings."""
    for i in range(vx.shape[0]):
        vx[i] += n_r * cos_h[i]
        vy[i] += n_r * sin_h[i]


@_jit
def desired_rows(counts, n, cos_h, sin_h, d_sense2, perc2, tx, ty, work, period=None, grid=None):
    """Every agent's summed leaf vector at this tick into work rows _VX, _VY, from the
    positions of the n agents in rows _X, _Y (``split_axes``), their totals ``tx``,
    ``ty`` and the action counts of its tree (``tree_counts``). Each action adds its term
    to every agent in turn, in the fixed order of the sum. With a ``grid`` (built from
    these positions) the pair searches go through it, with the same results."""
    xs = work[_X]
    ys = work[_Y]
    vx = work[_VX]
    vy = work[_VY]
    vx[:] = 0.0
    vy[:] = 0.0
    if counts[AGGREGATION] > 0 or counts[DISPERSION] > 0:
        seen = (work[_SEEN_X], work[_SEEN_Y], work[_SEEN_N])
        if perc2 == np.inf and period is None:
            others_sums(xs, ys, n, tx, ty, *seen)
        # (two branches: numba prunes a lone `is None` test only, not one in an `or`)
        elif grid is None:  # noqa: SIM114
            seen_sums(xs, ys, n, perc2, *seen, period)
        elif perc2 == np.inf:  # on a torus every minimum image: no grid helps
            seen_sums(xs, ys, n, perc2, *seen, period)
        else:
            # (d2 >= -1: no lower bound)
            neighbour_sums_grid(xs, ys, n, perc2, -1.0, seen[0], seen[1], period, grid, seen[2])
        add_aggregation(xs, ys, *seen, counts[AGGREGATION], counts[DISPERSION], vx, vy)
    if counts[SEPARATION] > 0:
        sep = (work[_SEP_X], work[_SEP_Y])
        if grid is None:
            separation_sums(xs, ys, n, d_sense2, *sep, period)
        else:
            neighbour_sums_grid(xs, ys, n, d_sense2, _COINCIDENT2, *sep, period, grid)
        add_separation(*sep, counts[SEPARATION], vx, vy)
    if counts[CLUSTERING] > 0:
        near = (work[_NEAR_D2], work[_NEAR_X], work[_NEAR_Y])
        if grid is None:
            nearest(xs, ys, n, perc2, *near, period)
        else:
            nearest_grid(xs, ys, n, perc2, *near, period, grid)
        add_clustering(*near, counts[CLUSTERING], vx, vy)
    if counts[RANDOM] > 0:
        add_random(cos_h, sin_h, counts[RANDOM], vx, vy)
    kx, ky = constant_part(counts)
    for i in range(xs.shape[0]):
        vx[i] += kx
        vy[i] += ky


@_jit
def desired_into(counts, pos, cos_h, sin_h, d_sense2, perc2, work, vectors, period=None):
    """Every agent's summed leaf vector at this tick into vectors (N, 2) (see
    ``desired_rows``); ``work`` is scratch (WORK_ROWS, M >= N), ``cos_h`` and ``sin_h``
    (M,)."""
    split_axes(pos, work)
    tx, ty = totals(pos)
    desired_rows(counts, pos.shape[0], cos_h, sin_h, d_sense2, perc2, tx, ty, work, period)
    for i in range(pos.shape[0]):
        vectors[i, 0] = work[_VX, i]
        vectors[i, 1] = work[_VY, i]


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
def clamp(pos, radius, width, height, period=None):
    """Keep every centre inside [r, W - r] x [r, H - r] (walls) or on [0, W) x [0, H)
    (torus)."""
    hi_x = width - radius
    hi_y = height - radius
    for i in range(pos.shape[0]):
        pos[i, 0] = _place(pos[i, 0], radius, hi_x, period, 0)
        pos[i, 1] = _place(pos[i, 1], radius, hi_y, period, 1)


@_jit
def _pair_direction(i, j, n):
    """A fixed direction for two coincident centres, from their indices."""
    angle = (i * n + j) * _GOLDEN_ANGLE
    return math.cos(angle), math.sin(angle)


@_jit
def _relax_pass(pos, diameter, period=None):
    """One Gauss-Seidel pass over pairs i < j; returns the largest overlap it met."""
    n = pos.shape[0]
    diam2 = diameter * diameter
    worst = 0.0
    for i in range(n - 1):
        for j in range(i + 1, n):
            dx = _image(pos[j, 0] - pos[i, 0], period, 0)
            dy = _image(pos[j, 1] - pos[i, 1], period, 1)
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
def relax(pos, radius, width, height, passes, tolerance, period=None):
    """Up to ``passes`` relaxation passes, each followed by clamping to the walls; stops
    once a pass meets no overlap of ``tolerance`` or more. True when it got there."""
    diameter = 2.0 * radius
    for _ in range(passes):
        worst = _relax_pass(pos, diameter, period)
        clamp(pos, radius, width, height, period)
        if worst < tolerance:
            return True
    return False


@_jit
def sort_front_first(keys, order):
    """``order`` (N,) by key (M >= N,), largest first, ties by lower index: each agent's
    place is the number of agents ahead of it. The keys change from tick to tick, often
    by much (``random``), and this branch-free count vectorises where an insertion sort
    kept mispredicting."""
    n = order.shape[0]
    for i in range(n):
        k = keys[i]
        ahead = 0
        for j in range(n):
            ahead += (keys[j] > k) | ((keys[j] == k) & (j < i))
        order[ahead] = i


@_inline
def _stuck(xs, ys, j, ax, ay, ex, ey, reach2, period):
    """Whether moving from (ax, ay) along (ex, ey) approaches agent j while touching it
    (a contact at the very start of the path)."""
    wx = _image(ax - xs[j], period, 0)
    wy = _image(ay - ys[j], period, 1)
    return (wx * ex + wy * ey < 0.0) & (wx * wx + wy * wy - reach2 <= 0.0)


@_inline
def _first_stuck(xs, ys, i, below, ax, ay, ex, ey, reach2, period):
    """The lowest index j < ``below``, other than i, that agent i is stuck against (see
    ``_stuck``), or -1. There rarely is one: a test without branches over all lanes (it
    vectorises) comes first."""
    some = False
    for j in range(xs.shape[0]):
        some |= (j < below) & (j != i) & _stuck(xs, ys, j, ax, ay, ex, ey, reach2, period)
    if some:
        for j in range(below):
            if j != i and _stuck(xs, ys, j, ax, ay, ex, ey, reach2, period):
                return j
    return -1


@_inline
def _approach(xs, ys, j, ax, ay, ex, ey, ee, reach2, period):
    """The quadratic of agent i's path from (ax, ay) along (ex, ey) against agent j:
    half its linear coefficient (< 0: approaching j), its constant (<= 0: touching or
    overlapping j already) and its discriminant over 4 (<= 0: the path passes j by)."""
    wx = _image(ax - xs[j], period, 0)
    wy = _image(ay - ys[j], period, 1)
    half_b = wx * ex + wy * ey
    c = wx * wx + wy * wy - reach2
    return half_b, c, half_b * half_b - ee * c


@_inline
def _touch_time(xs, ys, j, ax, ay, ex, ey, ee, reach2, period):
    """The fraction of the path at which it first touches agent j, 2.0 if never (its
    smaller root, computed stably; 0 if touching already)."""
    half_b, c, disc = _approach(xs, ys, j, ax, ay, ex, ey, ee, reach2, period)
    t = c / (math.sqrt(max(disc, 0.0)) - half_b)
    return max(t, 0.0) if (half_b < 0.0 and disc > 0.0) else 2.0


@_inline
def _maybe_sooner(xs, ys, i, hint, lam, ax, ay, ex, ey, ee, reach2, period):
    """Whether an agent other than ``hint`` might be touched at a time <= ``lam``, from a
    bound without square root nor division (b is ``half_b``). For c > 0 the discriminant
    is at most b², so the denominator of ``_touch_time`` at most 2 |b| and the time at
    least c / (2 |b|): an agent with c > 2 lam |b| (less a margin far above the rounding
    errors of these few operations) is touched later, as ``_touch_time`` computes it."""
    bound = 2.0 * lam * (1.0 + 1e-6)
    some = False
    for j in range(xs.shape[0]):
        half_b, c, disc = _approach(xs, ys, j, ax, ay, ex, ey, ee, reach2, period)
        near = (half_b < 0.0) & (disc > 0.0) & (c <= bound * -half_b)
        some |= near & (j != i) & (j != hint)
    return some


@_inline
def _first_contact(xs, ys, times, i, ax, ay, ex, ey, reach2, hint, period=None):
    """How far (a fraction of (ex, ey)) agent i can travel from (ax, ay) before it
    touches another agent, and which one (-1 if none; the lowest index on a tie).
    Agents it is moving away from never stop it, even when already touching.

    ``hint`` (an agent index or -1) is tried first, as it usually is the answer: when it
    stops the agent at the start of its path, only lower indices can change the answer;
    otherwise a bound shows whether another agent might be touched as soon. Failing
    that, the time of every agent is computed (the loops have no branch, so that they
    vectorise); ``times`` is scratch (M,)."""
    ee = ex * ex + ey * ey
    if hint >= 0 and hint != i:
        if _stuck(xs, ys, hint, ax, ay, ex, ey, reach2, period):
            lower = _first_stuck(xs, ys, i, hint, ax, ay, ex, ey, reach2, period)
            return 0.0, (hint if lower < 0 else lower)
        lam = _touch_time(xs, ys, hint, ax, ay, ex, ey, ee, reach2, period)
        sooner = _maybe_sooner(xs, ys, i, hint, lam, ax, ay, ex, ey, ee, reach2, period)
        if lam < 1.0 and not sooner:
            return lam, hint
    for j in range(xs.shape[0]):
        times[j] = _touch_time(xs, ys, j, ax, ay, ex, ey, ee, reach2, period)
    times[i] = 2.0
    # The times are >= +0.0, so their bits order them as integers, whose minimum
    # vectorises; the first index holding it is the lowest on a tie.
    bits = times.view(np.int64)
    least = _ONE_BITS
    for j in range(bits.shape[0]):
        least = min(least, bits[j])
    if least == _ONE_BITS:
        return 1.0, -1
    hit = 0
    while bits[hit] != least:
        hit += 1
    return times[hit], hit


@_inline
def _overlapped(xs, ys, i, x, y, reach2, hint, find, period):
    """An agent that agent i centred at (x, y) would overlap, or -1 if there is none.

    ``hint`` (an index or -1) is tried first; then one branch-free loop tells whether
    there is an overlap (it vectorises), and only when there is one, and ``find`` asks
    for it, is it looked for (otherwise M is returned)."""
    if hint >= 0 and hint != i:
        dx = _image(x - xs[hint], period, 0)
        dy = _image(y - ys[hint], period, 1)
        if dx * dx + dy * dy < reach2:
            return hint
    some = False
    for j in range(xs.shape[0]):
        dx = _image(x - xs[j], period, 0)
        dy = _image(y - ys[j], period, 1)
        some |= (dx * dx + dy * dy < reach2) & (j != i)
    if not some:
        return -1
    if not find:
        return xs.shape[0]
    for j in range(xs.shape[0]):
        dx = _image(x - xs[j], period, 0)
        dy = _image(y - ys[j], period, 1)
        if j != i and dx * dx + dy * dy < reach2:
            return j
    return -1


@_inline
def _move_agent(xs, ys, times, hints, dest, i, radius, width, height, period, grid):
    """Carry out agent i's move from (xs[i], ys[i]) to (dest[0, i], dest[1, i])
    (inside the walls; on a torus, not yet wrapped: the agent lands on its wrapped
    image).

    A free destination is taken. Otherwise the agent travels along its path until the
    first contact, then slides along the tangent of the disc touched for the rest of its
    displacement, if the end of that slide is free. ``hints`` (2, N) keeps the agents
    that stopped it last time, to be tried first (they speed the searches up without
    changing their results). With a ``grid`` its searches go through the grid instead."""
    reach2 = (2.0 * radius) ** 2
    ax = xs[i]
    ay = ys[i]
    ex = dest[0, i] - ax
    ey = dest[1, i] - ay
    if ex == 0.0 and ey == 0.0:
        return
    if grid is None:
        free = _overlapped(xs, ys, i, dest[0, i], dest[1, i], reach2, hints[0, i], False, period)
    else:
        free = _grid_overlap(xs, ys, i, dest[0, i], dest[1, i], reach2, grid, period)
    if free < 0:
        _land(xs, ys, i, dest[0, i], dest[1, i], period)
        return
    if grid is None:
        lam, hit = _first_contact(xs, ys, times, i, ax, ay, ex, ey, reach2, hints[0, i], period)
    else:
        lam, hit = _grid_contact(xs, ys, i, ax, ay, ex, ey, reach2, grid, period)
    if hit < 0:  # overlapping already at the start, and moving away: go on
        _land(xs, ys, i, dest[0, i], dest[1, i], period)
        return
    hints[0, i] = hit
    px = ax + lam * ex
    py = ay + lam * ey
    # slide: the rest of the displacement without its component towards the disc hit
    nx = _image(px - xs[hit], period, 0)
    ny = _image(py - ys[hit], period, 1)
    _land(xs, ys, i, px, py, period)
    nn = nx * nx + ny * ny
    if nn < _COINCIDENT2:
        return
    rx = (1.0 - lam) * ex
    ry = (1.0 - lam) * ey
    into = (rx * nx + ry * ny) / nn - _SLIDE_CLEARANCE
    if into >= 0.0:
        return
    sx = _place(px + rx - into * nx, radius, width - radius, period, 0)
    sy = _place(py + ry - into * ny, radius, height - radius, period, 1)
    if grid is None:
        block = _overlapped(xs, ys, i, sx, sy, reach2, hints[1, i], True, period)
    else:
        block = _grid_overlap(xs, ys, i, sx, sy, reach2, grid, period)
    if block < 0:
        xs[i] = sx
        ys[i] = sy
    else:
        hints[1, i] = block


@_inline
def _land(xs, ys, i, x, y, period):
    """Agent i's new centre: (x, y), wrapped onto the torus."""
    if period is None:
        xs[i] = x
        ys[i] = y
    else:
        xs[i] = _wrap(x, period, 0)
        ys[i] = _wrap(y, period, 1)


@_jit
def lane_width(n):
    """N rounded up to whole vectors of 8 doubles (AVX-512): the loops over all agents
    then have no scalar remainder, which cost as much as the vectors."""
    return (n + 7) // 8 * 8


@_jit
def collide(
    pos, prev, dest, keys, order, lanes, hints, radius, width, height, passes, tolerance, clean,
    period=None, grid=None,
):  # fmt: skip
    """Carry out the moves from ``prev`` (N, 2) to ``dest`` (2, M) (inside the walls) one
    agent at a time, front first, writing ``pos``. ``clean`` tells that ``prev`` has no
    overlap of ``tolerance`` or more; returns the same for ``pos``. ``lanes`` (3, M) is
    scratch, M = ``lane_width(N)``; ``hints`` (2, N) int64 carries over from tick to tick
    (see ``_move_agent``; it speeds the searches up without changing their results)."""
    n = pos.shape[0]
    if grid is None:
        sort_front_first(keys, order)
    else:
        sort_front_first_merge(keys, order, grid[5])
    xs = lanes[0]
    ys = lanes[1]
    times = lanes[2]
    for i in range(n):
        xs[i] = prev[i, 0]
        ys[i] = prev[i, 1]
    for i in range(n, xs.shape[0]):  # padding: discs at infinity, which touch nobody
        xs[i] = np.inf
        ys[i] = np.inf
    for a in range(n):
        i = order[a]
        _move_agent(xs, ys, times, hints, dest, i, radius, width, height, period, grid)
        if grid is not None:
            cells.relink(i, xs[i], ys[i], grid[0], grid[1], grid[2])
    for i in range(n):
        pos[i, 0] = xs[i]
        pos[i, 1] = ys[i]
    if clean:
        return True
    return relax(pos, radius, width, height, passes, tolerance, period)


@_jit
def inside(pos, radius, width, height, period=None):
    """Whether every centre is inside [r, W - r] x [r, H - r] (on [0, W) x [0, H) on a
    torus)."""
    lo = radius if period is None else 0.0
    for i in range(pos.shape[0]):
        x = pos[i, 0]
        y = pos[i, 1]
        if period is None:
            ok = radius <= x <= width - radius and radius <= y <= height - radius
        else:
            ok = lo <= x < width and lo <= y < height
        if not ok:
            return False
    return True


@_jit
def max_overlap(pos, radius, period=None):
    """Largest pairwise overlap 2r - d (0 when no pair overlaps)."""
    n = pos.shape[0]
    diameter = 2.0 * radius
    worst = 0.0
    for i in range(n - 1):
        for j in range(i + 1, n):
            dx = _image(pos[j, 0] - pos[i, 0], period, 0)
            dy = _image(pos[j, 1] - pos[i, 1], period, 1)
            worst = max(worst, diameter - math.sqrt(dx * dx + dy * dy))
    return worst


# ------------------------------------------------------------------ big swarms: grids
#
# Above ``GRID_MIN`` agents the pair searches go through cell lists (``grid.py``), built
# once per tick from the previous positions and kept up to date as agents move in
# ``collide``: each agent's candidates are the agents of the cells near it, a superset of
# those it needs, and each candidate gets the brute-force loop's own test and
# arithmetic. Sums are added in increasing index of the other agent, as the brute-force
# loops add them, and minima break ties by the lower index, so the results are the same
# bits (benchmarks/verify_grid.py, tests/simulation/test_sim_grid.py). ``grid`` is the
# tuple (geo, head, links, cand, sel, spare) of ``make_grid``.

# below these many agents the vectorised brute-force loops are faster (walls, torus;
# benchmarks/bench_scaling.py --crossover)
GRID_MIN = 200
GRID_MIN_PERIODIC = 100


@_allocating
def make_grid(n, params):
    """The grid scratch of a swarm of n agents (see ``simulate_one`` for params)."""
    speed, tick, radius, width, height, d_sense, perception = params[:7]
    side = 2.0 * radius  # the collision searches, most of the work, reach 2r
    geo = np.zeros(cells.GEO_SIZE)
    cells.make_geometry(width, height, side, n, geo)
    head = np.zeros(cells.cell_count(geo), dtype=np.int64)
    links = np.zeros((3, n), dtype=np.int64)
    cand = np.zeros(n, dtype=np.int64)
    sel = np.zeros(n, dtype=np.int64)
    spare = np.zeros(n, dtype=np.int64)
    return (geo, head, links, cand, sel, spare)


@_inline
def _sort_few(sel, k):
    """Insertion sort of sel[:k] (a few agent indices)."""
    for a in range(1, k):
        v = sel[a]
        b = a - 1
        while b >= 0 and sel[b] > v:
            sel[b + 1] = sel[b]
            b -= 1
        sel[b + 1] = v


@_inline
def _near(x, y, reach, grid, period):
    """The candidates within ``reach`` (plus slack) of (x, y), into ``grid[3]``."""
    geo, head, links, cand = grid[:4]
    return cells.gather(
        x - reach, x + reach, y - reach, y + reach, geo, head, links, period is not None, cand
    )


@_inline
def _neighbours(xs, ys, i, reach2, least2, grid, period):
    """The agents j != i with least2 <= d2 <= reach2 from agent i, in increasing index
    order, into ``grid[4]``; returns how many."""
    cand = grid[3]
    sel = grid[4]
    xi = xs[i]
    yi = ys[i]
    k = 0
    for c in range(_near(xi, yi, math.sqrt(reach2), grid, period)):
        j = cand[c]
        dx = _image(xi - xs[j], period, 0)
        dy = _image(yi - ys[j], period, 1)
        d2 = dx * dx + dy * dy
        if d2 <= reach2 and d2 >= least2 and j != i:
            sel[k] = j
            k += 1
    _sort_few(sel, k)
    return k


@_jit
def neighbour_sums_grid(xs, ys, n, reach2, least2, sum_x, sum_y, period, grid, count=None):
    """Through the grid, for each agent i, a sum over the others j with least2 <= d2 <=
    reach2, added in increasing index of j: with ``count`` None (``separation_sums``)
    the unit vectors from them to i; with ``count`` (``seen_sums``, finite perception)
    their positions (on a torus i's position less the minimum image of the offset),
    and how many into ``count``. The choice is made by the argument's type."""
    sum_x[:] = 0.0
    sum_y[:] = 0.0
    sel = grid[4]
    for i in range(n):
        xi = xs[i]
        yi = ys[i]
        k = _neighbours(xs, ys, i, reach2, least2, grid, period)
        sx = 0.0
        sy = 0.0
        for a in range(k):
            j = sel[a]
            if count is None:
                dx = _image(xi - xs[j], period, 0)
                dy = _image(yi - ys[j], period, 1)
                d = math.sqrt(dx * dx + dy * dy)
                sx += dx / d
                sy += dy / d
            elif period is None:
                sx += xs[j]
                sy += ys[j]
            else:
                sx += xi - _image(xi - xs[j], period, 0)
                sy += yi - _image(yi - ys[j], period, 1)
        sum_x[i] = sx
        sum_y[i] = sy
        if count is not None:
            count[i] = float(k)


@_inline
def _closest_in_cell(xs, ys, i, c, perc2, best, bj, bx, by, grid, period):
    """The nearest of agent i's candidates so far, after the agents of cell c."""
    links = grid[2]
    j = grid[1][c]
    while j >= 0:
        dx = _image(xs[j] - xs[i], period, 0)
        dy = _image(ys[j] - ys[i], period, 1)
        d2 = dx * dx + dy * dy
        if d2 <= perc2 and (d2 < best or (d2 == best and j < bj)) and j != i:
            best = d2
            bj = j
            bx = dx
            by = dy
        j = links[0, j]
    return best, bj, bx, by


@_jit
def nearest_grid(xs, ys, n, perc2, near_d2, near_x, near_y, period, grid):
    """``nearest`` through the grid: rings of cells around the agent's own, until the
    next ring is farther than the nearest agent found (or than perception). On a torus
    whose rings would wrap onto themselves, ``nearest``'s own scan finishes the search."""
    near_d2[:] = np.inf
    geo = grid[0]
    nx = int(geo[2])
    ny = int(geo[3])
    side = min(geo[0], geo[1])
    eps = geo[4]
    periodic = period is not None
    for i in range(n):
        cx = cells.cell_of(xs[i], ys[i], geo) % nx
        cy = cells.cell_of(xs[i], ys[i], geo) // nx
        best = np.inf
        bj = -1
        bx = 0.0
        by = 0.0
        k = 0
        while True:
            if periodic and (2 * k + 1 > nx or 2 * k + 1 > ny):
                best = np.inf
                for j in range(n):  # every agent, in index order, as ``nearest``
                    dx = _image(xs[j] - xs[i], period, 0)
                    dy = _image(ys[j] - ys[i], period, 1)
                    d2 = dx * dx + dy * dy
                    if d2 <= perc2 and d2 < best and j != i:
                        best = d2
                        bx = dx
                        by = dy
                break
            for oy in range(-k, k + 1):
                edge = oy == -k or oy == k
                step = 1 if edge else 2 * k
                for ox in range(-k, k + 1, max(step, 1)):
                    gx = cx + ox
                    gy = cy + oy
                    if periodic:
                        gx = gx % nx
                        gy = gy % ny
                    elif gx < 0 or gx >= nx or gy < 0 or gy >= ny:
                        continue
                    best, bj, bx, by = _closest_in_cell(
                        xs, ys, i, gx + nx * gy, perc2, best, bj, bx, by, grid, period
                    )
            if not periodic and k >= nx and k >= ny:
                break
            # every agent beyond ring k is at least this far from agent i
            bound = k * side * (1.0 - 1e-9) - eps
            if bound > 0.0 and (bound * bound > best or bound * bound > perc2):
                break
            k += 1
        near_d2[i] = best
        near_x[i] = bx
        near_y[i] = by


@_inline
def _grid_overlap(xs, ys, i, x, y, reach2, grid, period):
    """Some agent other than i that a disc at (x, y) would overlap, or -1."""
    cand = grid[3]
    for c in range(_near(x, y, math.sqrt(reach2), grid, period)):
        j = cand[c]
        dx = _image(x - xs[j], period, 0)
        dy = _image(y - ys[j], period, 1)
        if dx * dx + dy * dy < reach2 and j != i:
            return j
    return -1


@_inline
def _grid_contact(xs, ys, i, ax, ay, ex, ey, reach2, grid, period):
    """``_first_contact`` over the agents near the path (all others have times >= 1)."""
    geo, head, links, cand = grid[:4]
    reach = math.sqrt(reach2)
    ee = ex * ex + ey * ey
    lo_x = min(ax, ax + ex) - reach
    hi_x = max(ax, ax + ex) + reach
    lo_y = min(ay, ay + ey) - reach
    hi_y = max(ay, ay + ey) + reach
    m = cells.gather(lo_x, hi_x, lo_y, hi_y, geo, head, links, period is not None, cand)
    least = 1.0
    hit = -1
    for c in range(m):
        j = cand[c]
        t = _touch_time(xs, ys, j, ax, ay, ex, ey, ee, reach2, period)
        if (t < least or (t == least and j < hit)) and j != i:
            least = t
            hit = j
    return least, hit


@_jit
def sort_front_first_merge(keys, order, spare):
    """``sort_front_first`` in O(N log N): a stable bottom-up merge sort of the indices
    by decreasing key (ties keep the lower index first), the same order."""
    n = order.shape[0]
    for i in range(n):
        order[i] = i
    src = order
    dst = spare
    width = 1
    while width < n:
        for lo in range(0, n, 2 * width):
            mid = min(lo + width, n)
            hi = min(lo + 2 * width, n)
            a = lo
            b = mid
            for k in range(lo, hi):
                if a < mid and (b >= hi or not keys[src[b]] > keys[src[a]]):
                    dst[k] = src[a]
                    a += 1
                else:
                    dst[k] = src[b]
                    b += 1
        src, dst = dst, src
        width *= 2
    if src is not order:
        for i in range(n):
            order[i] = src[i]


@_jit
def max_overlap_grid(pos, radius, period, grid):
    """``max_overlap`` through the grid: only pairs closer than 2r overlap."""
    n = pos.shape[0]
    xs = pos[:, 0]
    ys = pos[:, 1]
    diameter = 2.0 * radius
    cand = grid[3]
    cells.build(xs, ys, n, grid[0], grid[1], grid[2])
    worst = 0.0
    for i in range(n):
        for c in range(_near(xs[i], ys[i], diameter, grid, period)):
            j = cand[c]
            if j > i:
                dx = _image(pos[j, 0] - pos[i, 0], period, 0)
                dy = _image(pos[j, 1] - pos[i, 1], period, 1)
                worst = max(worst, diameter - math.sqrt(dx * dx + dy * dy))
    return worst


# ------------------------------------------------------------------------- simulation
@_jit
def _same(a, b):
    """Whether two position arrays (N, 2) hold the same values (bit for bit, as positions
    inside the walls are positive: no -0.0)."""
    same = True
    for i in range(a.shape[0]):
        same &= (a[i, 0] == b[i, 0]) & (a[i, 1] == b[i, 1])
    return same


@_jit
def _moves(xs, ys, vx, vy, gx, gy, speed, tick, walls, keys, dest_x, dest_y, period):
    """Destinations and keys of ``step`` from the positions, summed vectors and centroid
    (on a torus the destinations are not wrapped: ``collide`` wraps where agents land)."""
    lo, hi_x, hi_y = walls
    for i in range(xs.shape[0]):
        sx = vx[i]
        sy = vy[i]
        norm = math.sqrt(sx * sx + sy * sy)
        move = norm >= MIN_NORM
        dx = (speed * sx / norm) * tick if move else 0.0
        dy = (speed * sy / norm) * tick if move else 0.0
        keys[i] = _image(xs[i] - gx, period, 0) * dx + _image(ys[i] - gy, period, 1) * dy
        if period is None:
            dest_x[i] = min(max(xs[i] + dx, lo), hi_x)
            dest_y[i] = min(max(ys[i] + dy, lo), hi_y)
        else:
            dest_x[i] = xs[i] + dx
            dest_y[i] = ys[i] + dy


@_jit
def circular_mean(values, n, length):
    """The circular mean of the first n values on [0, length) (the centre of mass of a
    swarm on a torus, Bai & Breen 2008): the angle of the mean of the unit vectors at
    2 pi v / length, mapped back onto [0, length); 0 when they cancel."""
    c = 0.0
    s = 0.0
    for i in range(n):
        angle = values[i] * (2.0 * math.pi / length)
        c += math.cos(angle)
        s += math.sin(angle)
    if c * c + s * s < 1e-24:
        return 0.0
    centre = math.atan2(s, c) * (length / (2.0 * math.pi))
    return centre + length if centre < 0.0 else centre


@_jit
def step(
    counts,
    prev,
    dest,
    keys,
    cos_h,
    sin_h,
    speed,
    tick,
    d_sense2,
    perc2,
    work,
    walls,
    period=None,
    grid=None,
):
    """Every agent's destination ``dest`` (2, M) (prev + velocity * tick, clamped inside
    the ``walls`` (r, W - r, H - r)) and its key (M,) for the order of the moves (how far
    ahead it is along its own displacement, from the swarm's centroid), from the
    positions ``prev`` (N, 2) of the previous tick; ``work`` (WORK_ROWS, M) and
    ``cos_h``, ``sin_h`` (M,) as in ``desired_into``, M >= N. On a torus the centroid
    is the circular mean and offsets from it are minimum images."""
    n = prev.shape[0]
    split_axes(prev, work)
    tx, ty = totals(prev)
    desired_rows(counts, n, cos_h, sin_h, d_sense2, perc2, tx, ty, work, period, grid)
    xs = work[_X]
    ys = work[_Y]
    if period is None:
        gx = tx / n
        gy = ty / n
    else:
        gx = circular_mean(xs, n, period[0])
        gy = circular_mean(ys, n, period[1])
    vx = work[_VX]
    vy = work[_VY]
    _moves(xs, ys, vx, vy, gx, gy, speed, tick, walls, keys, dest[0], dest[1], period)


@_allocating
def simulate_one(leaves, initial, headings, params, out, period=None, grid=None):
    """One swarm: out (ticks + 1, N, 2) is filled, frame 0 being ``initial``. params:
    (speed, tick, radius, width, height, d_sense, perception, passes, tolerance);
    period: None (walls) or (W, H) (torus). grid: None (brute-force pair searches) or
    ``make_grid(N, params)`` (cell lists; the same bits). The choice is made by the
    argument's type, at compile time, so that small swarms never compile the grid."""
    speed, tick, radius, width, height, d_sense, perception, passes, tolerance = params
    n = initial.shape[0]
    m = lane_width(n)
    counts = np.zeros(N_ACTIONS, dtype=np.int64)
    tree_counts(leaves, counts)
    scratch = move_scratch(n, m) + (np.zeros((WORK_ROWS, m)),)  # + work
    d_sense2 = d_sense * d_sense
    perc2 = perception * perception
    params = (speed, tick, radius, width, height, d_sense2, perc2, passes, tolerance, period)
    out[0] = initial
    if grid is not None:
        worst = max_overlap_grid(initial, radius, period, grid)
        clean = worst < tolerance and inside(initial, radius, width, height, period)
        filled = _run(counts, headings, params, clean, scratch, out, grid)
    else:
        clean = max_overlap(initial, radius, period) < tolerance and inside(
            initial, radius, width, height, period
        )
        filled = _run(counts, headings, params, clean, scratch, out)
    out[filled:] = out[filled - 1]


@_allocating
def move_scratch(n, m):
    """A swarm's scratch for its moves (also the extended simulator's): cos_h, sin_h
    (M,), dest (2, M), keys (M,), order (N,) 0..N-1, lanes (3, M), hints (2, N) -1."""
    return (
        np.zeros(m),
        np.zeros(m),
        np.zeros((2, m)),
        np.zeros(m),
        np.arange(n),
        np.zeros((3, m)),
        np.full((2, n), -1, dtype=np.int64),
    )


@_jit
def _run(counts, headings, params, clean, scratch, out, grid=None):
    """The ticks of ``simulate_one`` (no allocation, so no reference counts per tick);
    returns how many frames of ``out`` it filled: fewer than all when it reached a fixed
    point, which every later frame repeats."""
    speed, tick, radius, width, height, d_sense2, perc2, passes, tolerance, period = params
    cos_h, sin_h, dest, keys, order, lanes, hints, work = scratch
    walls = (radius, width - radius, height - radius)
    for t in range(headings.shape[0]):
        if counts[RANDOM] > 0:
            heading_units(headings[t], cos_h, sin_h)
        prev = out[t]
        cur = out[t + 1]
        if grid is not None:  # (collide keeps it up to date; relax would not)
            cells.build(prev[:, 0], prev[:, 1], prev.shape[0], grid[0], grid[1], grid[2])
        step(
            counts, prev, dest, keys, cos_h, sin_h, speed, tick, d_sense2, perc2, work, walls,
            period, grid,
        )  # fmt: skip
        was_clean = clean
        clean = collide(
            cur, prev, dest, keys, order, lanes, hints, radius, width, height, passes,
            tolerance, clean, period, grid,
        )  # fmt: skip
        if was_clean and counts[RANDOM] == 0 and _same(prev, cur):
            # A fixed point: without `random` a clean tick is a function of the previous
            # frame alone (``hints`` change no result), so every later frame repeats
            # this one. Jammed piles get here early.
            return t + 2
    return out.shape[0]


@numba.njit(cache=True, parallel=True, error_model="numpy")
def simulate_batch(leaves, initial, headings, params, out, big=None):
    """Many independent swarms; row b of every array is one swarm (see ``simulate_one``).
    big: None (brute force) or True (cell lists; ``needs_grid``)."""
    for b in numba.prange(leaves.shape[0]):
        if big is None:
            simulate_one(leaves[b], initial[b], headings[b], params, out[b])
        else:
            grid = make_grid(initial.shape[1], params)
            simulate_one(leaves[b], initial[b], headings[b], params, out[b], None, grid)


@numba.njit(cache=True, parallel=True, error_model="numpy")
def simulate_batch_periodic(leaves, initial, headings, params, out, big=None):
    """``simulate_batch`` on a torus of periods (W, H) = (params[3], params[4])."""
    for b in numba.prange(leaves.shape[0]):
        # the tuple is built inside the loop: numba's parallel loops take no tuple of
        # tuples from outside
        period = (params[3], params[4])
        if big is None:
            simulate_one(leaves[b], initial[b], headings[b], params, out[b], period)
        else:
            grid = make_grid(initial.shape[1], params)
            simulate_one(leaves[b], initial[b], headings[b], params, out[b], period, grid)


def needs_grid(agents: int, periodic: bool) -> bool:
    """Whether swarms of this size run faster through cell lists."""
    return agents >= (GRID_MIN_PERIODIC if periodic else GRID_MIN)
