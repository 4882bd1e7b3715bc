"""Splitting a blob of k touching agents into k positions.

k-means (Lloyd's algorithm) on the blob's pixel coordinates. The start matters: for two
elongated animals lying side by side the global optimum cuts them across their length,
yet the split between the two bodies is a fixed point of Lloyd's iteration too. So for a
blob of two or three agents several starts are tried: where the tracker expects the
agents (``priors``), and for two agents the blob's centre moved both ways along its major
and along its minor axis. The split kept is the one whose clusters are most like one
agent in shape (the eigenvalues of their pixel covariance against a single agent's, on a
log scale); the tracker's guess wins ties within 10%. For two agents the blob cut through
its centroid across each principal axis is scored too: Lloyd's iteration slides off the
side-by-side split of two touching elongated bodies (a saddle of k-means) to the
head-from-tail cut, from any start. Larger piles use the priors alone.
Missing starts are seeded by farthest-point sampling, deterministically.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.cluster.vq import vq

__all__ = ["farthest_seeds", "kmeans_split", "shape_of", "split_blob"]

GOOD_SPLIT = 0.05  # per cluster: eigenvalues within about 15% of one agent's


def farthest_seeds(points: np.ndarray, seeds: np.ndarray, k: int) -> np.ndarray:
    """(k, 2) centres: ``seeds`` (s, 2) completed by repeatedly taking the point farthest
    from every centre so far (the point farthest from the blob's centroid first)."""
    if len(seeds) >= k:
        return np.array(seeds[:k], dtype=np.float64)
    centres = [np.asarray(s, dtype=np.float64) for s in seeds[:k]]
    if not centres:
        d = ((points - points.mean(axis=0)) ** 2).sum(axis=1)
        centres.append(points[int(np.argmax(d))])
    d = np.min([((points - c) ** 2).sum(axis=1) for c in centres], axis=0)
    while len(centres) < k:
        j = int(np.argmax(d))
        centres.append(points[j])
        d = np.minimum(d, ((points - points[j]) ** 2).sum(axis=1))
    return np.stack(centres)


@numba.njit(cache=True)
def _lloyd_kernel(points, centres, iterations):
    """Lloyd's iteration in compiled code, the arithmetic of ``_lloyd_loop`` step for step
    (scipy's ``vq``: squared distances summed over u then v, the first centre winning a
    tie; ``np.bincount``'s sums in point order). Returns (centres, labels, iterations
    done, whether it stopped before an iteration that leaves a cluster empty)."""
    m, k = points.shape[0], centres.shape[0]
    label = np.zeros(m, dtype=np.intp)
    for it in range(iterations):
        count = np.zeros(k, dtype=np.int64)
        sums = np.zeros((k, 2))
        for i in range(m):
            best, low = 0, np.inf
            for j in range(k):
                du = centres[j, 0] - points[i, 0]
                dv = centres[j, 1] - points[i, 1]
                d = du * du
                d += dv * dv
                if d < low:
                    best, low = j, d
            label[i] = best
            count[best] += 1
            sums[best, 0] += points[i, 0]
            sums[best, 1] += points[i, 1]
        if (count == 0).any():
            return centres, label, it, True
        shift = 0.0
        for j in range(k):
            for c in range(2):
                new = sums[j, c] / count[j]
                shift = max(shift, abs(new - centres[j, c]))
                centres[j, c] = new
        if shift < 0.01:
            return centres, label, it + 1, False
    return centres, label, iterations, False


def _lloyd(points: np.ndarray, centres: np.ndarray, iterations: int):
    """Lloyd's iteration from (k, 2) centres; returns (centres, (m,) labels). Compiled
    (``_lloyd_kernel``) until a cluster is left empty, then ``_lloyd_loop``."""
    out, label, done, empty = _lloyd_kernel(points, np.array(centres, dtype=np.float64), iterations)
    if not empty:
        return out, label
    return _lloyd_loop(points, out, iterations - done)


def _lloyd_loop(points: np.ndarray, centres: np.ndarray, iterations: int):
    """Lloyd's iteration from (k, 2) centres; returns (centres, (m,) labels)."""
    k = centres.shape[0]
    label = np.zeros(points.shape[0], dtype=np.intp)
    for _ in range(iterations):
        label, _ = vq(points, centres, check_finite=False)
        count = np.bincount(label, minlength=k)
        sums = np.stack([np.bincount(label, points[:, c], minlength=k) for c in range(2)], axis=1)
        new = centres.copy()
        full = count > 0
        new[full] = sums[full] / count[full, None]
        if not full.all():
            new = farthest_seeds(points, new[full], k)
        shift = float(np.abs(new - centres).max())
        centres = new
        if shift < 0.01:
            break
    return centres, label


def kmeans_split(
    points: np.ndarray, k: int, priors: np.ndarray | None = None, *, iterations: int = 30
) -> np.ndarray:
    """(k, 2) centres of k clusters of (m, 2) points, starting from ``priors`` (p, 2).

    Stops when no centre moves by more than 0.01 px. A cluster left empty is re-seeded
    at the point farthest from the other centres.
    """
    points = np.asarray(points, dtype=np.float64)
    if k <= 1 or points.shape[0] <= k:
        return points.mean(axis=0, keepdims=True) if k <= 1 else _pad(points, k)
    seeds = np.zeros((0, 2)) if priors is None else np.asarray(priors, dtype=np.float64)
    return _lloyd(points, farthest_seeds(points, seeds, k), iterations)[0]


def shape_of(points: np.ndarray) -> np.ndarray:
    """(2,) eigenvalues (major, minor) of the covariance of (m, 2) pixel coordinates."""
    if points.shape[0] < 3:
        return np.array([1.0 / 12, 1.0 / 12])
    ev = np.linalg.eigvalsh(np.cov(points.T))
    return np.maximum(ev[::-1], 1.0 / 12)  # a single pixel has variance 1/12


def _cluster_shapes(points: np.ndarray, label: np.ndarray, k: int) -> np.ndarray:
    """(k, 2) covariance eigenvalues (major, minor) of each cluster, all at once."""
    x, y = points[:, 0], points[:, 1]
    n = np.maximum(np.bincount(label, minlength=k), 1).astype(np.float64)
    mx, my = np.bincount(label, x, k) / n, np.bincount(label, y, k) / n
    sxx = np.bincount(label, x * x, k) / n - mx * mx
    syy = np.bincount(label, y * y, k) / n - my * my
    sxy = np.bincount(label, x * y, k) / n - mx * my
    half_tr, det = 0.5 * (sxx + syy), sxx * syy - sxy * sxy
    root = np.sqrt(np.maximum(half_tr * half_tr - det, 0.0))
    return np.maximum(np.stack([half_tr + root, half_tr - root], axis=1), 1.0 / 12)


def _mismatch(points: np.ndarray, label: np.ndarray, k: int, shape: np.ndarray) -> float:
    """How unlike one agent the k clusters are: sum of squared log eigenvalue ratios."""
    return float(((np.log(_cluster_shapes(points, label, k)) - np.log(shape)) ** 2).sum())


def _axis_starts(points: np.ndarray) -> list[np.ndarray]:
    """Two-agent starts: the centroid moved +-(1/2 std) along each principal axis."""
    centre = points.mean(axis=0)
    ev, vec = np.linalg.eigh(np.cov(points.T))
    starts = []
    for i in (1, 0):  # major axis first
        off = 0.5 * np.sqrt(max(ev[i], 1e-9)) * vec[:, i]
        starts.append(np.stack([centre - off, centre + off]))
    return starts


def split_blob(
    points: np.ndarray, k: int, priors: np.ndarray, shape: np.ndarray | None
) -> np.ndarray:
    """(k, 2) positions of the k agents of a blob of (m, 2) pixel coordinates.

    priors: (p, 2) expected positions; shape: (2,) one agent's covariance eigenvalues
    (None: use the priors' split only). See the module doc.
    """
    points = np.asarray(points, dtype=np.float64)
    if k <= 1 or points.shape[0] <= k:
        return kmeans_split(points, k)
    first, label = _lloyd(points, farthest_seeds(points, np.asarray(priors).reshape(-1, 2), k), 30)
    if shape is None or k > 3:
        return first
    best, best_score = first, 0.9 * _mismatch(points, label, k, shape)
    if best_score < GOOD_SPLIT * k:
        return first  # already agent-shaped: the usual case, no need to look further
    starts = _axis_starts(points) if k == 2 else [farthest_seeds(points, np.zeros((0, 2)), k)]
    for start in starts:
        centres, label = _lloyd(points, start, 30)
        score = _mismatch(points, label, k, shape)
        if score < best_score:
            best, best_score = centres, score
    if k == 2:
        for label in _axis_cuts(points):
            score = _mismatch(points, label, k, shape)
            if score < min(best_score, GOOD_SPLIT * k):  # only a cut into two whole bodies
                best, best_score = _means(points, label, k), score
    return best


def _axis_cuts(points: np.ndarray) -> list[np.ndarray]:
    """Two-agent partitions that Lloyd's iteration cannot hold: the blob cut through its
    centroid across each principal axis. Two elongated bodies side by side make one blob
    about as long as one and twice as wide; the cut along its length separates them, but
    it is a saddle of k-means, whose iteration slides off it to the head-from-tail cut
    (lower variance) whatever its start."""
    centre = points.mean(axis=0)
    _, vec = np.linalg.eigh(np.cov(points.T))
    return [((points - centre) @ vec[:, i] > 0).astype(np.intp) for i in (0, 1)]


def _means(points: np.ndarray, label: np.ndarray, k: int) -> np.ndarray:
    n = np.maximum(np.bincount(label, minlength=k), 1)
    return np.stack([np.bincount(label, points[:, c], k) for c in range(2)], axis=1) / n[:, None]


def _pad(points: np.ndarray, k: int) -> np.ndarray:
    """A blob with no more pixels than agents: its pixels, repeated to k rows."""
    reps = -(-k // points.shape[0])
    return np.tile(points, (reps, 1))[:k]
