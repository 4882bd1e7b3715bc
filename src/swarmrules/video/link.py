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

An identity without a detection has no position in that frame (NaN); ``bridge_gaps``
fills the short gaps afterwards.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = ["Linker", "bridge_gaps"]

MAX_COAST = 3  # frames of constant-velocity extrapolation at most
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
        self.last = np.full((self.n, 2), np.nan)
        self.vel = np.zeros((self.n, 2))
        self.missing = np.zeros(self.n, dtype=np.int64)
        self.seen = np.zeros(self.n, dtype=bool)

    def predict(self) -> np.ndarray:
        """(n, 2) where each identity should be in the next frame (NaN: never seen)."""
        ahead = np.minimum(self.missing + 1, MAX_COAST)[:, None]
        return self.last + self.vel * ahead

    def update(self, detections: np.ndarray) -> np.ndarray:
        """Link one frame's (d, 2) detections; returns (n, 2) positions (NaN: not seen)."""
        det = np.asarray(detections, dtype=np.float64).reshape(-1, 2)
        out = np.full((self.n, 2), np.nan)
        free_det = np.ones(det.shape[0], dtype=bool)
        free_id = self.seen.copy()
        pred = self.predict()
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
            free_id[ids[r]] = False
            free_det[dets[c]] = False
        new_ids = np.flatnonzero(~self.seen)[: int(free_det.sum())]
        if new_ids.size:
            pick = np.flatnonzero(free_det)[: new_ids.size]
            self._take(new_ids, det[pick], out, reacquired=True)
            free_id[new_ids] = False
        lost = free_id & self.seen
        self.missing[lost] += 1
        return out

    def _take(self, ids: np.ndarray, pos: np.ndarray, out: np.ndarray, reacquired: bool):
        """Move identities ``ids`` to ``pos`` (k, 2); update their velocities."""
        if ids.size == 0:
            return
        if reacquired:
            self.vel[ids] = 0.0  # a jump is not a velocity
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
