"""Simulator of the extended grammar (issue 12; docs/model.md, "The extended grammar").

Every agent ticks its own tree each tick (conditions read local sensing of the previous
frame), so the executed actions differ from agent to agent. The paper's nine actions are
computed with the paper kernel's own pair loops and added in its fixed order with the
same arithmetic, and the moves are carried out by its ``collide``: a paper tree moves
here bit for bit as in ``simulation.kernels`` (tested). Neighbours of the new leaves are
found by brute force (fine for the tens of agents this grammar is searched with).

Trees reach the kernel as ``trees.extended.encode_nodes`` rows (kind, code, p0, p1, end)
in preorder; a batch pads them into (batch, nodes, 5) with ``sizes`` giving each row's
node count.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from swarmrules.config import SimConfig
from swarmrules.errors import InputError
from swarmrules.simulation import kernels as pk
from swarmrules.simulation.simulate import _kernel_params, _wrap_headings, wrap_positions
from swarmrules.trees.extended import EXT_ACTIONS, Node, encode_nodes

__all__ = [
    "simulate_nodes",
    "simulate_rows",
    "simulate_ext_batch",
    "step_headings",
    "reflecting_box",
    "unit_headings",
    "N_EXT_ACTIONS",
]

N_EXT_ACTIONS = len(EXT_ACTIONS)
_SEQ, _FB, _ACT, _COND = 0, 1, 2, 3
_ALIGN, _COHESION, _SEP_WITHIN, _KEEP, _STOP, _WALLS, _TURN, _NOISE, _INERTIA = range(9, 18)
_NEAR, _AT_LEAST, _ALONE, _NEAR_WALL, _MISALIGNED = range(5)
_MOVED = 1e-3  # a step shorter than this fraction of a full step does not set the heading
_MAX_DEPTH = 64

# _nrt=False as in ``simulation.kernels``: the ticks allocate nothing, and without
# numba's runtime no array view or argument is reference-counted (atomically), which
# took over half the time of a window's ticks; only ``simulate_ext_one`` allocates.
_jit = numba.njit(cache=True, error_model="numpy", _nrt=False)
_allocating = numba.njit(cache=True, error_model="numpy")
# the per-agent steps are inlined into the tick loop (numba IR inlining; the arithmetic
# is the same): a call passed every array as its fields, tens of arguments per agent
_inline = numba.njit(cache=True, error_model="numpy", _nrt=False, inline="always")


_image = pk._image  # the paper kernel's minimum image (the displacement itself with walls)


@_jit
def _near(xs, ys, i, j, d2, period):
    """Whether agent j (not i) lies within centre distance sqrt(d2) of agent i, and its
    offset from it."""
    dx = _image(xs[j] - xs[i], period, 0)
    dy = _image(ys[j] - ys[i], period, 1)
    return j != i and dx * dx + dy * dy <= d2, dx, dy


@_jit
def _within(xs, ys, n, i, d2, period):
    """How many other agents lie within centre distance sqrt(d2) of agent i, and the
    sums of their offsets from it."""
    count = 0
    ox = 0.0
    oy = 0.0
    for j in range(n):
        near, dx, dy = _near(xs, ys, i, j, d2, period)
        if near:
            count += 1
            ox += dx
            oy += dy
    return count, ox, oy


@_jit
def _heading_sum(xs, ys, hx, hy, n, i, d2, period, itself):
    """Sum of the heading vectors of the agents within sqrt(d2) of agent i (its own
    included when ``itself``) and how many others there were."""
    sx = hx[i] if itself else 0.0
    sy = hy[i] if itself else 0.0
    count = 0
    for j in range(n):
        if _near(xs, ys, i, j, d2, period)[0]:
            sx += hx[j]
            sy += hy[j]
            count += 1
    return sx, sy, count


@_jit
def _unit(x, y):
    norm = math.sqrt(x * x + y * y)
    if norm < pk.COINCIDENT:
        return 0.0, 0.0
    return x / norm, y / norm


@_jit
def _fold(v, lo, hi):
    """A coordinate v of a step's end folded back off the wall it crossed (reflecting
    walls: the step keeps its length), and -1.0 when it was folded, else 1.0. A step
    longer than the free width is clamped after one fold."""
    if v < lo:
        return min(2.0 * lo - v, hi), -1.0
    if v > hi:
        return max(2.0 * hi - v, lo), -1.0
    return v, 1.0


@_jit
def _wall_distance(x, y, width, height):
    return min(min(x, width - x), min(y, height - y))


@_inline
def _condition(code, p0, p1, xs, ys, hx, hy, n, i, width, height, period):
    """A condition leaf's result for agent i (True: SUCCESS)."""
    if code == _NEAR:
        return _within(xs, ys, n, i, p0 * p0, period)[0] > 0
    if code == _ALONE:
        return _within(xs, ys, n, i, p0 * p0, period)[0] == 0
    if code == _AT_LEAST:
        return _within(xs, ys, n, i, p1 * p1, period)[0] >= p0
    if code == _NEAR_WALL:
        return period is None and _wall_distance(xs[i], ys[i], width, height) < p0
    # misaligned[a, d]: the mean heading of the others within d is more than a from mine
    sx, sy, count = _heading_sum(xs, ys, hx, hy, n, i, p1 * p1, period, False)
    ux, uy = _unit(sx, sy)
    if count == 0 or (ux == 0.0 and uy == 0.0):
        return False
    dot = ux * hx[i] + uy * hy[i]
    return dot < math.cos(p0)


@_inline
def _action_vector(code, p0, xs, ys, hx, hy, n, i, width, height, period):
    """The unit (or zero) vector of one of the new vector actions for agent i."""
    if code == _ALIGN:  # the mean heading of the agents within d, its own included
        sx, sy, _ = _heading_sum(xs, ys, hx, hy, n, i, p0 * p0, period, True)
        return _unit(sx, sy)
    if code == _COHESION:  # towards the centroid of the others within d
        count, ox, oy = _within(xs, ys, n, i, p0 * p0, period)
        if count == 0:
            return 0.0, 0.0
        return _unit(ox / count, oy / count)
    if code == _SEP_WITHIN:  # away from the others within d, as the paper's separation
        sx = 0.0
        sy = 0.0
        for j in range(n):
            dx = _image(xs[i] - xs[j], period, 0)
            dy = _image(ys[i] - ys[j], period, 1)
            d2 = dx * dx + dy * dy
            if j != i and d2 <= p0 * p0 and d2 >= pk.COINCIDENT * pk.COINCIDENT:
                d = math.sqrt(d2)
                sx += dx / d
                sy += dy / d
        return _unit(sx, sy)
    if code == _KEEP:
        return hx[i], hy[i]
    # avoid_walls[d]: away from every wall whose distance is below d (none on a torus)
    if period is not None:
        return 0.0, 0.0
    x = xs[i]
    y = ys[i]
    wx = (1.0 if x < p0 else 0.0) - (1.0 if width - x < p0 else 0.0)
    wy = (1.0 if y < p0 else 0.0) - (1.0 if height - y < p0 else 0.0)
    return _unit(wx, wy)


@_inline
def _tick_tree(nodes, size, i, xs, ys, hx, hy, n, width, height, period, counts, ext, stack):
    """Tick agent i's tree: paper action counts into ``counts`` (N_EXT_ACTIONS,), the sum
    of the new vector actions into ext[0:2], whether any ran into ext[2], stop into
    ext[3], the smallest turn bound into ext[4] (inf: none), the widest noise into
    ext[5] (0: none) and the largest share of the last step kept (inertia) into ext[6]."""
    counts[:] = 0
    ext[0] = 0.0
    ext[1] = 0.0
    ext[2] = 0.0
    ext[3] = 0.0
    ext[4] = np.inf
    ext[5] = 0.0
    ext[6] = 0.0
    depth = 0
    pos = 0
    while True:
        kind = int(nodes[pos, 0])
        if kind == _SEQ or kind == _FB:
            stack[depth] = pos
            depth += 1
            pos += 1
            continue
        code = int(nodes[pos, 1])
        p0 = nodes[pos, 2]
        if kind == _COND:
            ok = _condition(code, p0, nodes[pos, 3], xs, ys, hx, hy, n, i, width, height, period)
        else:
            ok = True
            counts[code] += 1
            if code == _STOP:
                ext[3] = 1.0
            elif code == _TURN:
                ext[4] = min(ext[4], p0)
            elif code == _NOISE:
                ext[5] = max(ext[5], p0)
            elif code == _INERTIA:
                ext[6] = max(ext[6], p0)
            elif code >= _ALIGN:
                ax, ay = _action_vector(code, p0, xs, ys, hx, hy, n, i, width, height, period)
                ext[0] += ax
                ext[1] += ay
                ext[2] = 1.0
        pos = int(nodes[pos, 4])
        # return the status up the stack while composites finish
        while depth > 0:
            parent = stack[depth - 1]
            pkind = int(nodes[parent, 0])
            end = int(nodes[parent, 4])
            done = (pkind == _SEQ and not ok) or (pkind == _FB and ok) or pos >= end
            if not done:
                break
            depth -= 1
            pos = end
        if depth == 0 or pos >= size:
            return


@_inline
def _paper_sum(c, i, xs, ys, seen, sep, near, cos_h, sin_h):
    """Agent i's paper-action vector: ``kernels.desired_rows``'s terms and order."""
    vx = 0.0
    vy = 0.0
    n_a = c[pk.AGGREGATION]
    n_d = c[pk.DISPERSION]
    if n_a > 0 or n_d > 0:
        count = seen[2, i]
        cx = seen[0, i] / count - xs[i]
        cy = seen[1, i] / count - ys[i]
        norm = math.sqrt(cx * cx + cy * cy)
        none = (count == 0.0) | (norm < pk.COINCIDENT)
        ax = 0.0 if none else cx / norm
        ay = 0.0 if none else cy / norm
        vx += n_a * ax
        vy += n_a * ay
        vx += n_d * -ax
        vy += n_d * -ay
    if c[pk.SEPARATION] > 0:
        sx = sep[0, i]
        sy = sep[1, i]
        norm = math.sqrt(sx * sx + sy * sy)
        none = norm < pk.COINCIDENT
        vx += c[pk.SEPARATION] * (0.0 if none else sx / norm)
        vy += c[pk.SEPARATION] * (0.0 if none else sy / norm)
    if c[pk.CLUSTERING] > 0:
        d2 = near[0, i]
        d = math.sqrt(d2)
        none = (d2 < pk.COINCIDENT * pk.COINCIDENT) | (d2 == np.inf)
        vx += c[pk.CLUSTERING] * (0.0 if none else near[1, i] / d)
        vy += c[pk.CLUSTERING] * (0.0 if none else near[2, i] / d)
    if c[pk.RANDOM] > 0:
        vx += c[pk.RANDOM] * cos_h[i]
        vy += c[pk.RANDOM] * sin_h[i]
    kx, ky = pk.constant_part(c[: pk.N_ACTIONS])
    return vx + kx, vy + ky


@_jit
def _turn(hx, hy, ux, uy, bound):
    """The direction (ux, uy) turned back towards the heading (hx, hy) so that it is at
    most ``bound`` radians from it."""
    angle = math.atan2(hx * uy - hy * ux, hx * ux + hy * uy)
    if abs(angle) <= bound:
        return ux, uy
    b = bound if angle > 0 else -bound
    return hx * math.cos(b) - hy * math.sin(b), hx * math.sin(b) + hy * math.cos(b)


@_jit
def _rotate(ux, uy, angle):
    c = math.cos(angle)
    s = math.sin(angle)
    return ux * c - uy * s, ux * s + uy * c


@_jit
def _uses(nodes, size, code):
    for k in range(size):  # noqa: SIM110 (numba compiles a loop, not a generator)
        if int(nodes[k, 0]) == _ACT and int(nodes[k, 1]) == code:
            return True
    return False


@_allocating
def simulate_ext_one(
    nodes, size, initial, heading0, last0, headings, params, out, period=None, reflect=False
):
    """One swarm of the extended grammar: out (ticks + 1, N, 2), frame 0 ``initial``;
    heading0 (N, 2) the agents' initial headings as unit vectors; last0 (N, 2) their last
    displacement before frame 0 (inertia's state); headings (ticks, N) the random
    action's angles; params as ``kernels.simulate_one``; ``reflect``: the walls reflect
    (``SimConfig.walls``) instead of clamping."""
    speed, tick, radius, width, height, _, _, _, tolerance = params
    n = initial.shape[0]
    m = pk.lane_width(n)
    sensing = (
        np.zeros(m),  # xs
        np.zeros(m),  # ys
        heading0[:, 0].copy(),  # hx
        heading0[:, 1].copy(),  # hy
        np.zeros((3, m)),  # seen
        np.zeros((2, m)),  # sep
        np.zeros((3, m)),  # near
    )
    state = (
        np.zeros((n, N_EXT_ACTIONS), dtype=np.int64),  # counts
        np.zeros((n, 10)),  # ext (7-9: a reflected step, see _run)
        # each agent's last displacement (inertia's state)
        last0[:, 0].copy(),  # lx
        last0[:, 1].copy(),  # ly
        np.zeros(_MAX_DEPTH, dtype=np.int64),  # stack
    )
    # the moves' scratch between them: cos_h, sin_h, dest, keys, order, lanes, hints
    scratch = sensing + pk.move_scratch(n, m) + state
    out[0] = initial
    clean = pk.max_overlap(initial, radius, period) < tolerance and pk.inside(
        initial, radius, width, height, period
    )
    filled = _run(nodes, size, headings, params, clean, scratch, out, period, reflect)
    out[filled:] = out[filled - 1]


@_jit
def _run(nodes, size, headings, params, clean, scratch, out, period=None, reflect=False):
    """The ticks of ``simulate_ext_one`` (no allocation, so no reference counts); returns
    how many frames of ``out`` it filled: fewer than all when it reached a fixed point,
    which every later frame repeats. With ``reflect`` a step that crosses a wall folds
    back off it and the agent's next heading (and inertia's last step) is its step with
    the normal component flipped (ext[i, 7:9]; ext[i, 9] = 1 when it was folded)."""
    speed, tick, radius, width, height, d_sense, perception, passes, tolerance = params
    xs, ys, hx, hy, seen, sep, near, cos_h, sin_h, dest, keys, order, lanes, hints = scratch[:14]
    counts, ext, lx, ly, stack = scratch[14:]
    n = out.shape[1]
    d_sense2 = d_sense * d_sense
    perc2 = perception * perception
    uses_a = _uses(nodes, size, pk.AGGREGATION) or _uses(nodes, size, pk.DISPERSION)
    uses_s = _uses(nodes, size, pk.SEPARATION)
    uses_c = _uses(nodes, size, pk.CLUSTERING)
    uses_r = _uses(nodes, size, pk.RANDOM)
    uses_noise = _uses(nodes, size, _NOISE)
    lo, hi_x, hi_y = radius, width - radius, height - radius
    for t in range(headings.shape[0]):
        prev = out[t]
        for i in range(n):
            xs[i] = prev[i, 0]
            ys[i] = prev[i, 1]
        if uses_r:
            pk.heading_units(headings[t], cos_h, sin_h)
        if uses_a:
            if perc2 == np.inf and period is None:
                tx, ty = pk.totals(prev)
                pk.others_sums(xs, ys, n, tx, ty, seen[0], seen[1], seen[2])
            else:
                pk.seen_sums(xs, ys, n, perc2, seen[0], seen[1], seen[2], period)
        if uses_s:
            pk.separation_sums(xs, ys, n, d_sense2, sep[0], sep[1], period)
        if uses_c:
            pk.nearest(xs, ys, n, perc2, near[0], near[1], near[2], period)
        for i in range(n):
            _tick_tree(
                nodes, size, i, xs, ys, hx, hy, n, width, height, period, counts[i], ext[i], stack
            )
        tx, ty = pk.totals(prev)
        if period is None:
            gx = tx / n
            gy = ty / n
        else:
            gx = pk.circular_mean(xs, n, period[0])
            gy = pk.circular_mean(ys, n, period[1])
        for i in range(n):
            sx, sy = _paper_sum(counts[i], i, xs, ys, seen, sep, near, cos_h, sin_h)
            if ext[i, 2] > 0.0:
                sx += ext[i, 0]
                sy += ext[i, 1]
            norm = math.sqrt(sx * sx + sy * sy)
            move = norm >= pk.MIN_NORM and ext[i, 3] == 0.0
            # the paper's arithmetic, (speed * s / |s|) * tick, unless the turn is bounded
            dx = (speed * sx / norm) * tick if move else 0.0
            dy = (speed * sy / norm) * tick if move else 0.0
            if move and (ext[i, 4] < np.inf or ext[i, 5] > 0.0):
                ux = sx / norm
                uy = sy / norm
                if ext[i, 5] > 0.0:  # Vicsek's noise: a turn uniform in [-w/2, w/2]
                    ux, uy = _rotate(ux, uy, (headings[t, i] / (2.0 * math.pi) - 0.5) * ext[i, 5])
                if ext[i, 4] < np.inf:
                    ux, uy = _turn(hx[i], hy[i], ux, uy, ext[i, 4])
                dx = (speed * ux) * tick
                dy = (speed * uy) * tick
            if ext[i, 6] > 0.0 and ext[i, 3] == 0.0:  # inertia: keep a share of the last step
                keep = ext[i, 6]
                dx = keep * lx[i] + (1.0 - keep) * dx
                dy = keep * ly[i] + (1.0 - keep) * dy
            keys[i] = _image(xs[i] - gx, period, 0) * dx + _image(ys[i] - gy, period, 1) * dy
            if period is None and reflect:
                dest[0, i], fx = _fold(xs[i] + dx, lo, hi_x)
                dest[1, i], fy = _fold(ys[i] + dy, lo, hi_y)
                ext[i, 7] = fx * dx
                ext[i, 8] = fy * dy
                ext[i, 9] = 1.0 if min(fx, fy) < 0.0 else 0.0
            elif period is None:
                dest[0, i] = min(max(xs[i] + dx, lo), hi_x)
                dest[1, i] = min(max(ys[i] + dy, lo), hi_y)
            else:
                dest[0, i] = xs[i] + dx
                dest[1, i] = ys[i] + dy
        cur = out[t + 1]
        was_clean = clean
        clean = pk.collide(
            cur, prev, dest, keys, order, lanes, hints, radius, width, height, passes,
            tolerance, clean, period,
        )  # fmt: skip
        same = True
        for i in range(n):
            dx = _image(cur[i, 0] - prev[i, 0], period, 0)
            dy = _image(cur[i, 1] - prev[i, 1], period, 1)
            step = math.sqrt(dx * dx + dy * dy)
            same &= (cur[i, 0] == prev[i, 0]) & (cur[i, 1] == prev[i, 1])
            if reflect and ext[i, 9] > 0.0 and step > _MOVED * speed * tick:
                dx = ext[i, 7]  # it bounced: it leaves along its step, normal flipped
                dy = ext[i, 8]
                step = math.sqrt(dx * dx + dy * dy)
            lx[i] = dx
            ly[i] = dy
            if step > _MOVED * speed * tick:
                hx[i] = dx / step
                hy[i] = dy / step
        if was_clean and not uses_r and not uses_noise and same:
            return t + 2  # a fixed point: nothing moved, so no heading changed either
    return out.shape[0]


@numba.njit(cache=True, parallel=True, error_model="numpy")
def simulate_ext_batch(
    nodes, sizes, initial, heading0, last0, headings, params, out, reflect=False
):
    for b in numba.prange(nodes.shape[0]):
        simulate_ext_one(
            nodes[b], sizes[b], initial[b], heading0[b], last0[b], headings[b], params, out[b],
            None, reflect,
        )  # fmt: skip


@numba.njit(cache=True, parallel=True, error_model="numpy")
def simulate_ext_batch_periodic(nodes, sizes, initial, heading0, last0, headings, params, out):
    for b in numba.prange(nodes.shape[0]):
        period = (params[3], params[4])
        simulate_ext_one(
            nodes[b], sizes[b], initial[b], heading0[b], last0[b], headings[b], params, out[b],
            period,
        )  # fmt: skip


def unit_headings(angles: np.ndarray) -> np.ndarray:
    """Headings (..., N) in radians as unit vectors (..., N, 2)."""
    angles = np.asarray(angles, dtype=float)
    return np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def step_headings(
    prev: np.ndarray, cur: np.ndarray, step: float, period=None, box=None, steps=False
):
    """The headings (N, 2) the simulator sets after a tick from ``prev`` to ``cur``
    (N, 2), with the same arithmetic, and which agents moved far enough to set one
    (``step`` is speed x tick); the others' rows are 0. ``box``: reflecting walls'
    centre lines (``reflecting_box``): a step that folded back off one leaves along
    its unfolded step with the normal component flipped, as the simulator sets it.
    ``steps``: also the displacements (N, 2), the simulator's last step (inertia's
    state; a bounced one flipped as its heading)."""
    d = cur - prev
    if period is not None:
        size = np.asarray(period, dtype=float)
        half = 0.5 * size
        d = np.where(d > half, d - size, np.where(d < -half, d + size, d))
    length = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
    moved = length > _MOVED * step
    out = np.zeros_like(d)
    out[moved] = d[moved] / length[moved, None]
    if box is not None:
        _bounced(prev, cur, step, box, moved, out, d)
    return (out, moved, d) if steps else (out, moved)


_UNFOLDED = 1e-6  # of a step: an unfolded step this close to a full one was folded


def reflecting_box(config: SimConfig):
    """(lo, hi_x, hi_y), the lines the centres reflect off, or None unless the walls
    reflect (``SimConfig.walls``)."""
    if config.period is not None or config.walls != "reflect":
        return None
    r = config.radius
    return (r, config.arena[0] - r, config.arena[1] - r)


def _bounced(prev, cur, step, box, moved, out, last) -> None:
    """Set ``out`` of the agents whose cut step unfolds, off the nearer line of each
    axis (x, y, or both in a corner), into a full step: the flipped unfolded step
    (``last``, their displacement, to that step)."""
    lo, hi_x, hi_y = box
    line = np.stack(
        [np.where(cur[:, a] < (lo + hi) / 2, lo, hi) for a, hi in ((0, hi_x), (1, hi_y))], 1
    )
    todo = moved & (np.hypot(*(cur - prev).T) < (1 - _UNFOLDED) * step)
    for flip in ((True, False), (False, True), (True, True)):
        f = np.array(flip)
        # unfolded: 2 line - cur on the folded axes; flipped: cur + prev - 2 line
        heading = np.where(f, cur + prev - 2 * line, cur - prev)
        full = np.abs(np.hypot(*heading.T) - step) <= _UNFOLDED * step
        hit = todo & full
        out[hit] = heading[hit] / step
        last[hit] = heading[hit]
        todo &= ~hit


def encode_node_batch(trees: list[Node], step: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The trees, as given, as (trees, nodes, 5) rows and their sizes; distances are
    ``step`` (speed x tick) times their parameter."""
    rows = [encode_nodes(t, step) for t in trees]
    width = max((len(r) for r in rows), default=1)
    nodes = np.zeros((len(rows), width, 5))
    for b, r in enumerate(rows):
        nodes[b, : len(r)] = r
    return nodes, np.array([len(r) for r in rows], dtype=np.int64)


def simulate_nodes(
    trees: list[Node],
    initial: np.ndarray,
    heading0: np.ndarray,
    headings: np.ndarray,
    config: SimConfig,
    last0: np.ndarray | None = None,
) -> np.ndarray:
    """Simulate a batch of extended-grammar trees as given (the search simulates their
    canonical forms, which move alike up to the rounding of cancelled pairs).

    initial (batch, N, 2); heading0 (batch, N, 2) initial headings as unit vectors (see
    ``unit_headings``); headings (batch, ticks, N) the random action's angles; last0
    (batch, N, 2) each agent's displacement in the tick before frame 0, inertia's state
    (None: a full step along heading0, docs/model.md). Returns positions
    (batch, ticks + 1, N, 2). A tree object repeated in the batch is encoded once."""
    first: dict[int, int] = {}
    index = np.array([first.setdefault(id(t), len(first)) for t in trees], dtype=np.int64)
    unique = list({id(t): t for t in trees}.values())
    return simulate_rows(unique, index, initial, heading0, headings, config, last0)


def simulate_rows(
    trees: list[Node],
    index: np.ndarray,
    initial: np.ndarray,
    heading0: np.ndarray,
    headings: np.ndarray,
    config: SimConfig,
    last0: np.ndarray | None = None,
) -> np.ndarray:
    """``simulate_nodes`` of the batch ``[trees[k] for k in index]``, each tree encoded
    once (the search's windows and replicates repeat a tree many times)."""
    initial = np.ascontiguousarray(wrap_positions(np.asarray(initial, float), config))
    heading0 = np.ascontiguousarray(heading0, dtype=np.float64)
    # the same product as the kernel's: a full step (speed x tick) along the heading
    full = heading0 * (float(config.speed) * float(config.tick))
    last0 = np.ascontiguousarray(full if last0 is None else last0, dtype=np.float64)
    headings = np.ascontiguousarray(_wrap_headings(np.asarray(headings, float)))
    index = np.asarray(index, dtype=np.int64)
    batch, agents = initial.shape[0], initial.shape[1]
    shapes = heading0.shape == last0.shape == (batch, agents, 2)
    if len(index) != batch or not shapes or headings.shape[0] != batch:
        raise InputError(
            "need one tree, start, initial heading, last step and heading stream per row"
        )
    if batch and (index.min() < 0 or index.max() >= len(trees)):
        raise InputError("tree index out of range")
    if any(t.depth >= _MAX_DEPTH for t in trees):
        raise InputError(f"trees deeper than {_MAX_DEPTH - 1} levels cannot be simulated")
    out = np.empty((batch, headings.shape[1] + 1, agents, 2))
    if batch == 0:
        return out
    nodes, sizes = encode_node_batch(trees, config.speed * config.tick)
    params = _kernel_params(config)
    if config.period is not None:
        simulate_ext_batch_periodic(nodes[index], sizes[index], initial, heading0, last0,
                                    headings, params, out)  # fmt: skip
    else:
        reflect = config.walls == "reflect"
        simulate_ext_batch(nodes[index], sizes[index], initial, heading0, last0, headings,
                           params, out, reflect)  # fmt: skip
    return out
