"""Linking detections into identities across frames, and bridging short gaps.

A fixed number n of identities (the expected count). Each frame:

1. every identity seen before predicts where it is now, by constant velocity from its
   last two sightings (extrapolated at most ``MAX_COAST`` frames: agents stop at walls);
2. identities and detections are paired by ``scipy.optimize.linear_sum_assignment`` on
   the distance between prediction and detection; a pair farther apart than the gate
   (``gate`` pixels, widened by half a gate per frame the identity has been missing) is
   refused;
3. detections left over are offered to identities left over, with a wider gate that keeps
   growing while an identity stays missing, so an agent lost for a while is re-acquired;
4. detections still left over start the identities never seen yet; any others (more
   blobs than agents) are dropped.

The gate widens with the agents' measured speed: every ``SPEED_EVERY`` frames it becomes
``SPEED_FACTOR`` times the median of their recent steps per frame when that exceeds the
gate given (a body length), so agents faster than their size stay linked.

An identity without a detection has no position in that frame (NaN); ``bridge_gaps``
fills the short gaps afterwards.

Crossings. Where agents lie over one another (rendered discs pass through each other
between ticks; fish swim over fish) the blob's split positions crowd together and the
pairing above can hand the identities out either way. The linker records which
identities shared such a blob in which frame (``tangles``); after the last frame,
``resolve_crossings`` looks at each crossing as a whole and keeps the way out that
bends the agents' velocities least. Measured (docs/model.md, "Video"): identity
switches over the 20 videos of ``benchmarks/bench_video_extraction.py`` 68 -> 24.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = ["Linker", "bridge_gaps", "crossing_events", "resolve_crossings"]

MAX_COAST = 3  # frames of constant-velocity extrapolation at most
SPEED_FACTOR = 4.0  # the gate is at least this many times the agents' median step
SPEED_WINDOW = 2000  # recent steps the speed is measured on
SPEED_EVERY = 25  # frames between updates of the gate
SPEED_MIN_STEPS = 100  # steps measured before the gate may widen
_FAR = 1e12


def _assign(cost: np.ndarray, gate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Optimal pairs (rows, cols) of a (r, c) cost matrix, keeping cost <= gate[row]."""
    if cost.size == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    allowed = cost <= gate[:, None]
    rows, cols = linear_sum_assignment(np.where(allowed, cost, _FAR))
    ok = allowed[rows, cols]
    return rows[ok], cols[ok]


class Linker:
    """Online linking of per-frame detections (d, 2) into n identities.

    State, all (n, ...) arrays: ``last`` the last seen position (NaN before the first
    sighting), ``vel`` the velocity in pixels per frame, ``missing`` the frames since the
    last sighting (0: seen in the previous frame).
    """

    def __init__(self, n: int, gate: float) -> None:
        self.n, self.gate = int(n), float(gate)
        self.base_gate = self.gate
        self.steps = np.zeros(SPEED_WINDOW)  # recent steps between consecutive frames
        self.n_steps = 0
        self.last = np.full((self.n, 2), np.nan)
        self.vel = np.zeros((self.n, 2))
        self.missing = np.zeros(self.n, dtype=np.int64)
        self.seen = np.zeros(self.n, dtype=bool)
        self.frame = 0
        self.tangles: list[tuple[int, np.ndarray]] = []
        self.owner = np.zeros(0, dtype=np.int64)  # identity of each latest detection
        self.jumped = np.zeros(self.n, dtype=bool)  # identities re-acquired in it

    def predict(self) -> np.ndarray:
        """(n, 2) where each identity should be in the next frame (NaN: never seen)."""
        ahead = np.minimum(self.missing + 1, MAX_COAST)[:, None]
        return self.last + self.vel * ahead

    def update(self, detections: np.ndarray, groups: np.ndarray | None = None) -> np.ndarray:
        """Link one frame's (d, 2) detections; returns (n, 2) positions (NaN: not seen).

        groups: (d,) the blob of each detection split from overlapping agents (-1: a
        clear detection); the identities given the detections of one such blob are
        appended to ``tangles`` as (frame, ids) for ``resolve_crossings``."""
        det = np.asarray(detections, dtype=np.float64).reshape(-1, 2)
        groups = np.full(det.shape[0], -1) if groups is None else np.asarray(groups)
        owner = np.full(det.shape[0], -1)
        self.jumped = np.zeros(self.n, dtype=bool)
        out = np.full((self.n, 2), np.nan)
        free_det = np.ones(det.shape[0], dtype=bool)
        free_id = self.seen.copy()
        pred = self.predict()
        was_seen = self.seen & (self.missing < MAX_COAST)
        before, frames_ago = self.last.copy(), self.missing + 1
        for widen in (0.5, None):
            ids, dets = np.flatnonzero(free_id), np.flatnonzero(free_det)
            if ids.size == 0 or dets.size == 0:
                break
            cost = np.linalg.norm(pred[ids, None, :] - det[None, dets, :], axis=2)
            miss = self.missing[ids]
            # first pass: the tracking gate; second: re-acquisition of the left-overs
            gate = self.gate * (1.0 + 0.5 * miss) if widen else self.gate * (2.0 + miss)
            r, c = _assign(cost, gate)
            self._take(ids[r], det[dets[c]], out, reacquired=widen is None)
            owner[dets[c]] = ids[r]
            free_id[ids[r]] = False
            free_det[dets[c]] = False
        new_ids = np.flatnonzero(~self.seen)[: int(free_det.sum())]
        if new_ids.size:
            pick = np.flatnonzero(free_det)[: new_ids.size]
            self._take(new_ids, det[pick], out, reacquired=True)
            free_id[new_ids] = False
        lost = free_id & self.seen
        self.missing[lost] += 1
        self._measure_speed(before, frames_ago, was_seen & ~free_id)
        self._record_tangles(groups, owner)
        self.owner = owner
        if new_ids.size:
            self.owner[pick] = new_ids
        self.frame += 1
        return out

    def _measure_speed(self, before: np.ndarray, frames_ago: np.ndarray, moved: np.ndarray):
        """Keep the steps per frame of the identities seen now and at most ``MAX_COAST``
        frames ago (either pass: an agent the gate missed still moved that far), and every
        ``SPEED_EVERY`` frames widen the gate to ``SPEED_FACTOR`` x their median when that
        exceeds the gate given (agents faster than a quarter of a body length per frame).
        The median, not a high percentile: the steps of identities handed to another
        animal at a crossing are long, and a gate grown from them would grow on."""
        step = np.linalg.norm(self.last[moved] - before[moved], axis=1) / frames_ago[moved]
        at = (self.n_steps + np.arange(step.size)) % SPEED_WINDOW
        self.steps[at] = step
        self.n_steps += step.size
        if self.frame % SPEED_EVERY == SPEED_EVERY - 1 and self.n_steps >= SPEED_MIN_STEPS:
            recent = self.steps[: min(self.n_steps, SPEED_WINDOW)]
            self.gate = max(self.base_gate, SPEED_FACTOR * float(np.median(recent)))

    def _record_tangles(self, groups: np.ndarray, owner: np.ndarray) -> None:
        for g in np.unique(groups[groups >= 0]):
            ids = owner[(groups == g) & (owner >= 0)]
            if ids.size >= 2:
                self.tangles.append((self.frame, ids))

    def _take(self, ids: np.ndarray, pos: np.ndarray, out: np.ndarray, reacquired: bool):
        """Move identities ``ids`` to ``pos`` (k, 2); update their velocities."""
        if ids.size == 0:
            return
        if reacquired:
            self.vel[ids] = 0.0  # a jump is not a velocity
            self.jumped[ids] = True
        else:
            steps = (self.missing[ids] + 1)[:, None]
            self.vel[ids] = (pos - self.last[ids]) / steps
        self.last[ids] = pos
        self.missing[ids] = 0
        self.seen[ids] = True
        out[ids] = pos


def bridge_gaps(positions: np.ndarray, max_gap: int) -> tuple[np.ndarray, int, int]:
    """Fill runs of at most ``max_gap`` missing frames in (frames, n, 2) positions.

    Interior runs are interpolated linearly between the sightings on either side; runs
    at the start or end hold the nearest sighting. Longer runs stay NaN. Returns
    (filled copy, runs filled, positions filled).
    """
    out = np.array(positions, dtype=np.float64, copy=True)
    frames = out.shape[0]
    idx = np.arange(frames)
    runs = filled = 0
    for j in range(out.shape[1]):
        miss = np.isnan(out[:, j, 0])
        if not miss.any() or miss.all():
            continue
        edges = np.diff(np.concatenate(([0], miss.astype(np.int8), [0])))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        ok = ~miss
        for s, e in zip(starts, ends, strict=True):
            if e - s > max_gap:
                continue
            for c in range(2):
                out[s:e, j, c] = np.interp(idx[s:e], idx[ok], out[ok, j, c])
            runs += 1
            filled += int(e - s)
    return out, runs, filled


def crossing_events(tangles: list[tuple[int, np.ndarray]]) -> list[tuple[int, int, np.ndarray]]:
    """(first frame, last frame, ids) of each crossing: identities tangled in one blob,
    joined over consecutive frames while they share an identity. ``tangles``: (frame,
    ids) in frame order, as ``Linker.tangles``."""
    events: list[list] = []  # [first, last, set of ids]; None once merged into another
    latest: dict[int, int] = {}  # identity -> its latest event (never a merged one)
    for frame, ids in tangles:
        near = {latest[i] for i in ids.tolist() if i in latest}
        near = sorted(e for e in near if events[e][1] >= frame - 1)
        if near:
            keep = events[near[0]]
            for e in near[1:]:
                keep[0] = min(keep[0], events[e][0])
                keep[2] |= events[e][2]
                events[e] = None
            keep[1] = frame
            keep[2] |= set(ids.tolist())
            index = near[0]
        else:
            events.append([frame, frame, set(ids.tolist())])
            index = len(events) - 1
        for i in events[index][2]:
            latest[i] = index
    return [(a, b, np.array(sorted(ids))) for a, b, ids in filter(None, events)]


def _crossing_cost(
    before: np.ndarray, after: np.ndarray, span: int
) -> tuple[np.ndarray, np.ndarray]:
    """(k!,) cost of each way k identities can leave a crossing, and the permutations.

    before, after: (2, k, 2) the two frames before it and after it. Each identity's path
    across the crossing is taken as straight; the cost sums how much its velocity turns
    entering and leaving that chord (norms, not squares: one sharp turn, as when agents
    pass over one another, costs less than two half turns, as in a bounce)."""
    k = before.shape[1]
    perms = np.array(list(itertools.permutations(range(k))))
    v_in, v_out = before[1] - before[0], after[1] - after[0]
    chord = (after[0][perms] - before[1][None]) / span  # (p, k, 2)
    turn_in = np.linalg.norm(chord - v_in[None], axis=2)
    turn_out = np.linalg.norm(v_out[perms] - chord, axis=2)
    return (turn_in + turn_out).sum(axis=1), perms


def resolve_crossings(
    positions: np.ndarray, tangles: list[tuple[int, np.ndarray]], max_ids: int = 4
) -> tuple[np.ndarray, tuple[int, int]]:
    """(frames, n, 2) positions with identities swapped back where agents crossed.

    Where agents overlap, their split positions are close together and the linker may
    hand the identities out either way. After each crossing of up to ``max_ids``
    identities with clear sightings in the two frames before and after it, the way out
    that keeps every velocity smoothest (``_crossing_cost``) is kept, and the positions
    inside it are re-paired with the straight paths. Later crossings are settled first,
    so an earlier swap relabels them whole. Returns (copy, (crossings, crossings
    changed))."""
    out = np.array(positions, dtype=np.float64, copy=True)
    frames, changed = out.shape[0], 0
    events = crossing_events(tangles)
    for a, b, ids in reversed(events):
        if not 2 <= ids.size <= max_ids or a < 2 or b + 3 > frames:
            continue
        before, after = out[a - 2 : a, ids], out[b + 1 : b + 3, ids]
        if not (np.isfinite(before).all() and np.isfinite(after).all()):
            continue
        cost, perms = _crossing_cost(before, after, b - a + 2)
        best = int(np.argmin(cost))
        if cost[best] >= cost[0]:
            continue  # perms[0], the linker's own choice, is as smooth
        out[a:, ids] = out[a:, ids[perms[best]]]
        _repair_inside(out, a, b, ids)
        changed += 1
    return out, (len(events), changed)


def _repair_inside(out: np.ndarray, a: int, b: int, ids: np.ndarray) -> None:
    """Re-pair the positions of ``ids`` in frames a..b with their straight paths."""
    start, end = out[a - 1, ids], out[b + 1, ids]
    for f in range(a, b + 1):
        here = out[f, ids]
        if not np.isfinite(here).all():
            continue
        path = start + (end - start) * (f - a + 1) / (b - a + 2)
        _, cols = linear_sum_assignment(np.linalg.norm(path[:, None] - here[None], axis=2))
        out[f, ids] = here[cols]
