"""Scoring tracked positions against the truth (for tests and benchmarks).

In every frame the true agents and the tracked identities are paired optimally
(``linear_sum_assignment`` on distance, pairs farther than ``found_within`` refused), so
an identity switch does not inflate the position error; switches are counted apart: a
true agent whose paired identity differs from the one it had when last paired.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from swarmrules.observation import Trajectory
from swarmrules.video.render import frame_times, positions_at

__all__ = [
    "TrackingScore",
    "align_identities",
    "identity_accuracy",
    "score_reference",
    "score_tracking",
    "video_truth",
]


@dataclass(frozen=True)
class TrackingScore:
    """errors: (pairs,) distances of all paired (agent, frame)s, in the input's units;
    found: (frames, agents) bool; switches: identity switches over the whole video."""

    errors: np.ndarray
    found: np.ndarray
    switches: int

    @property
    def frames_all_found(self) -> int:
        return int(self.found.all(axis=1).sum())

    def found_fraction(self) -> np.ndarray:
        """(agents,) fraction of frames in which each true agent was found."""
        return self.found.mean(axis=0)

    def summary(self, unit: float = 1.0) -> dict:
        """Mean and 95th percentile error (times ``unit``), switches, frames all found."""
        e = self.errors * unit
        return {
            "error_mean": float(e.mean()) if e.size else float("nan"),
            "error_p95": float(np.percentile(e, 95)) if e.size else float("nan"),
            "error_max": float(e.max()) if e.size else float("nan"),
            "switches": self.switches,
            "frames_all_found": self.frames_all_found,
            "frames": int(self.found.shape[0]),
        }


def score_tracking(truth: np.ndarray, tracked: np.ndarray, found_within: float) -> TrackingScore:
    """Score (frames, m, 2) tracked positions (NaN: not detected) against (frames, n, 2)
    true positions; both in the same units, same frames."""
    frames, n, _ = truth.shape
    if tracked.shape[0] != frames:
        raise ValueError(f"{tracked.shape[0]} tracked frames for {frames} true frames")
    found = np.zeros((frames, n), dtype=bool)
    owner = np.full(n, -1)
    errors, switches = [], 0
    for f in range(frames):
        ok = np.flatnonzero(np.isfinite(tracked[f, :, 0]))
        if ok.size == 0:
            continue
        d = np.linalg.norm(truth[f][:, None, :] - tracked[f][ok][None, :, :], axis=2)
        rows, cols = linear_sum_assignment(np.where(d <= found_within, d, 1e12))
        keep = d[rows, cols] <= found_within
        rows, cols = rows[keep], cols[keep]
        ids = ok[cols]
        errors.append(d[rows, cols])
        found[f, rows] = True
        changed = (owner[rows] >= 0) & (owner[rows] != ids)
        switches += int(changed.sum())
        owner[rows] = ids
    errs = np.concatenate(errors) if errors else np.zeros(0)
    return TrackingScore(errs, found, switches)


def video_truth(traj: Trajectory, fps: float) -> np.ndarray:
    """(frames, agents, 2) metres: what each frame of a video rendered at ``fps`` shows."""
    return positions_at(traj, frame_times(traj, fps))


def align_identities(truth: np.ndarray, tracked: np.ndarray) -> np.ndarray:
    """(frames, n, 2) tracked positions with identities reordered to match the true agents
    in the first frame (NaN-free on both sides) by optimal pairing; extra identities are
    dropped, missing ones left NaN."""
    frames, n, _ = truth.shape
    ok = np.isfinite(tracked[..., 0]).all(axis=1) & np.isfinite(truth[..., 0]).all(axis=1)
    f = int(np.argmax(ok)) if ok.any() else 0
    d = np.linalg.norm(truth[f][:, None, :] - tracked[f][None, :, :], axis=2)
    rows, cols = linear_sum_assignment(np.nan_to_num(d, nan=1e12))
    out = np.full_like(truth, np.nan)
    out[:, rows] = tracked[:, cols]
    return out


def identity_accuracy(reference: np.ndarray, tracked: np.ndarray, within: float) -> float:
    """idtracker.ai's identity accuracy: one global map from tracked to reference
    identities (optimal assignment on the number of frames each tracked identity lies
    within ``within`` of each reference one), then the share of all (frame, fish) pairs
    with a reference position whose mapped identity lies within ``within`` of it.

    reference: (frames, n, 2), NaN where the reference has no position; tracked:
    (frames, m, 2), NaN where not tracked; same units."""
    d = np.linalg.norm(reference[:, :, None, :] - tracked[:, None, :, :], axis=3)
    hits = np.nan_to_num(d, nan=np.inf) <= within  # (frames, n, m)
    agree = hits.sum(axis=0)
    rows, cols = linear_sum_assignment(-agree)
    pairs = int(np.isfinite(reference[..., 0]).sum())
    return float(agree[rows, cols].sum() / max(pairs, 1))


def score_reference(reference: np.ndarray, tracked: np.ndarray, within: float) -> dict:
    """Figures of (frames, m, 2) tracked positions against a (frames, n, 2) reference
    tracker's (NaN: no position), counting only what the reference has: the share of
    frames with every reference position finite in which all of them have a tracked
    position within ``within`` (per-frame optimal pairing), idtracker.ai's identity
    accuracy, the median pairing error and the identity switches."""
    full = np.isfinite(reference[..., 0]).all(axis=1)
    score = score_tracking(np.nan_to_num(reference, nan=-1e9), tracked, within)
    found = score.found[full].all(axis=1)
    return {
        "frames_scored": int(full.sum()),
        "all_within": float(found.mean()) if full.any() else float("nan"),
        "identity_accuracy": identity_accuracy(reference, tracked, within),
        "median_error": float(np.median(score.errors)) if score.errors.size else float("nan"),
        "switches": score.switches,
    }
