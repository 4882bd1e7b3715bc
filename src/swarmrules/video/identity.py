"""Identities kept as idtracker.ai and TRex keep them: fragments, global fragments and an
appearance model per identity.

- A **fragment** is a run of frames in which one track of the linker is a lone agent
  (its blob holds one agent) with no jump: between two crossings its identity cannot
  change. Where agents touch or cross, the linker's guess may swap them; fragments end.
- A **global fragment** is a run of frames in which all N tracks are in fragments: N
  fragments that are certainly N different animals.
- The **appearance model** (scikit-learn's linear discriminant analysis with Ledoit-Wolf
  shrinkage, on ``appearance.describe`` features) is trained on the longest global
  fragment (each of its fragments one class), checked on held-out later frames of those
  fragments, then grown as idtracker.ai's accumulation does: the next global fragments,
  longest first, join the training set when the model gives each of their fragments a
  different identity, each its most probable one.
- Every fragment then gets the identity with the most evidence (summed log
  probabilities over its frames) that no fragment overlapping it in time holds yet,
  surest fragments first; its **confidence** is the posterior of that identity.
- Positions outside fragments (inside crossings) go to the identities missing there,
  paired with the straight path between each identity's sightings before and after.

Identical agents (robots, rendered discs) cannot be told apart by appearance: when the
held-out accuracy is below ``MIN_ACCURACY`` the model is not used and the linker's
motion-based identities (with ``link.resolve_crossings``) stand.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment
from threadpoolctl import threadpool_limits

__all__ = ["Fragment", "IdentityResult", "assign_identities", "find_fragments", "headings"]

MIN_ACCURACY = 0.5  # held-out per-frame accuracy for the appearance model to be used
MIN_TRAIN = 8  # frames of each fragment of the first global fragment, at least
EFFECTIVE_FRAMES = 10  # frames of a fragment counted as independent evidence at most
MOTION_BONUS = 3.0  # log odds that the linker kept an identity through a crossing
CERTAIN = 0.6  # mean probability for a global fragment's fragment to join the training
MAX_PER_CLASS = 1500  # training frames per identity kept at most (speed)


@dataclass
class Fragment:
    """Frames [start, stop) of linker track ``track`` as a lone agent; ``identity``: the
    final identity (-1: none); ``confidence``: its posterior probability."""

    track: int
    start: int
    stop: int
    identity: int = -1
    confidence: float = float("nan")

    @property
    def frames(self) -> int:
        return self.stop - self.start


@dataclass
class IdentityResult:
    """positions: (frames, n, 2) pixels by final identity; order: (frames, n) the linker
    track shown as each identity (-1: none); fragments; accuracy: held-out per-frame
    accuracy of the appearance model (NaN: not trained); used: whether it was used."""

    positions: np.ndarray
    order: np.ndarray
    fragments: list[Fragment]
    accuracy: float
    used: bool

    def summary(self) -> dict:
        conf = np.array([f.confidence for f in self.fragments if f.identity >= 0])
        return {
            "identity_model": "appearance" if self.used else "motion",
            "identity_model_accuracy": None
            if not np.isfinite(self.accuracy)
            else round(float(self.accuracy), 4),
            "fragments": len(self.fragments),
            "fragment_confidence_median": round(float(np.median(conf)), 4) if conf.size else None,
            "fragment_confidence_min": round(float(conf.min()), 4) if conf.size else None,
            "fragments_uncertain": int((conf < 0.9).sum()),
        }

    def fragment_table(self) -> list[dict]:
        """One row per fragment: identity, first and last frame, confidence."""
        return [
            {
                "identity": int(f.identity),
                "first": int(f.start),
                "last": int(f.stop - 1),
                "confidence": None if not np.isfinite(f.confidence) else round(f.confidence, 4),
            }
            for f in self.fragments
        ]


def _runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of each run of True in a (frames,) bool array."""
    edges = np.diff(np.concatenate(([0], flags.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


def find_fragments(lone: np.ndarray, jumped: np.ndarray) -> list[Fragment]:
    """Fragments from (frames, n) bool ``lone`` (the track is a lone agent) and
    ``jumped`` (the track was re-acquired there: a new fragment starts)."""
    out = []
    for j in range(lone.shape[1]):
        for a, b in _runs(lone[:, j]):
            cuts = [a, *(a + 1 + np.flatnonzero(jumped[a + 1 : b, j])).tolist(), b]
            out += [Fragment(j, s, e) for s, e in zip(cuts[:-1], cuts[1:], strict=True)]
    return sorted(out, key=lambda f: (f.start, f.track))


def _global_fragments(lone: np.ndarray, frags: list[Fragment]) -> list[list[int]]:
    """Lists of n fragment indices (by track) alive together, longest (shortest
    member) first."""
    at = {}
    for i, f in enumerate(frags):
        at.setdefault(f.track, []).append(i)
    found = {}
    for a, _ in _runs(lone.all(axis=1)):
        members = []
        for j in range(lone.shape[1]):
            members += [i for i in at.get(j, []) if frags[i].start <= a < frags[i].stop]
        found[tuple(members)] = min(frags[i].frames for i in members)
    return [list(m) for m, _ in sorted(found.items(), key=lambda kv: -kv[1])]


def _model():
    from sklearn.discriminant_analysis import LinearDiscriminantAnalysis

    return LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto")


def _fit(x: np.ndarray, y: np.ndarray):
    with warnings.catch_warnings():  # collinear cells (a blank corner) are expected
        warnings.simplefilter("ignore")
        return _model().fit(x, y)


def _log_proba(model, x: np.ndarray) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return np.maximum(model.predict_log_proba(x), -50.0)


def _frames_of(f: Fragment, feats: np.ndarray) -> np.ndarray:
    return feats[f.start : f.stop, f.track]


def _all_log_proba(model, feats: np.ndarray, lone: np.ndarray) -> np.ndarray:
    """(frames, n, n) log probabilities of every identity for every lone (frame, track),
    NaN elsewhere: one call of the model (each call has a fixed cost far above its
    arithmetic)."""
    out = np.full(lone.shape + (len(model.classes_),), np.nan)
    out[lone] = _log_proba(model, feats[lone])
    return out


def _train(frags, core, feats) -> tuple[object, float]:
    """Model on the first global fragment, and its held-out accuracy (the last third of
    each fragment predicted from the first two thirds)."""
    parts = [_frames_of(frags[i], feats) for i in core]
    cut = [2 * len(p) // 3 for p in parts]
    x = np.concatenate([p[:c] for p, c in zip(parts, cut, strict=True)])
    y = np.concatenate([np.full(c, k) for k, c in enumerate(cut)])
    model = _fit(x, y)
    xt = np.concatenate([p[c:] for p, c in zip(parts, cut, strict=True)])
    pairs = enumerate(zip(parts, cut, strict=True))
    yt = np.concatenate([np.full(len(p) - c, k) for k, (p, c) in pairs])
    accuracy = float((model.predict(xt) == yt).mean())
    return model, accuracy


def _accumulate(frags, globals_, feats, lone, n):
    """(log probabilities of the model (``_all_log_proba``), {fragment: identity}) grown
    over the global fragments (module doc): one joins when each of its fragments gets a
    different identity, its most probable one with a mean probability of at least
    ``CERTAIN``, clashing with no fragment labelled before (same fragment, other
    identity; or same identity, overlapping in time)."""
    label = {i: k for k, i in enumerate(globals_[0])}
    lp = _all_log_proba(_fit(*_training_set(frags, label, feats, n)), feats, lone)
    for members in globals_[1:]:
        prob = np.stack([_mean_proba(lp, frags[i]) for i in members])
        rows, cols = linear_sum_assignment(-prob)
        new = {members[r]: int(c) for r, c in zip(rows, cols, strict=True)}
        sure = (prob.argmax(axis=1)[rows] == cols).all() and prob[rows, cols].min() >= CERTAIN
        if sure and not _clashes(frags, label, new):
            label.update(new)
            lp = _all_log_proba(_fit(*_training_set(frags, label, feats, n)), feats, lone)
    return lp, label


def _label_globals(frags, globals_, label: dict, lp) -> dict:
    """Labels for the fragments of every global fragment, longest first: its N fragments
    are N different animals, so they are given the N identities jointly (optimal
    assignment on mean probability), fragments labelled before keeping theirs."""
    label = dict(label)
    for members in globals_:
        fixed = {i: label[i] for i in members if i in label}
        free_ids = [k for k in range(len(members)) if k not in fixed.values()]
        free_frags = [i for i in members if i not in fixed]
        if not free_frags or len(free_ids) != len(free_frags):
            continue
        prob = np.stack([_mean_proba(lp, frags[i])[free_ids] for i in free_frags])
        rows, cols = linear_sum_assignment(-np.log(np.maximum(prob, 1e-9)))
        new = {free_frags[r]: free_ids[c] for r, c in zip(rows, cols, strict=True)}
        if not _clashes(frags, label, new):
            label.update(new)
    return label


def _mean_proba(lp: np.ndarray, f: Fragment) -> np.ndarray:
    return np.exp(_frames_of(f, lp)).mean(axis=0)


def _clashes(frags, label: dict, new: dict) -> bool:
    for i, k in new.items():
        if label.get(i, k) != k:
            return True
        for j, kj in label.items():
            if (
                kj == k
                and j != i
                and frags[j].start < frags[i].stop
                and frags[i].start < frags[j].stop
            ):
                return True
    return False


def _training_set(frags, label, feats, n):
    xs: list[list[np.ndarray]] = [[] for _ in range(n)]
    for i, k in label.items():
        xs[k].append(_frames_of(frags[i], feats))
    x, y = [], []
    for k in range(n):
        block = np.concatenate(xs[k])
        step = max(1, len(block) // MAX_PER_CLASS)
        x.append(block[::step])
        y.append(np.full(len(block[::step]), k))
    return np.concatenate(x), np.concatenate(y)


def assign_identities(
    tracks: np.ndarray, lone: np.ndarray, jumped: np.ndarray, feats: np.ndarray, reach: float
) -> IdentityResult:
    """Final identities of (frames, n, 2) linker tracks (pixels, NaN: unseen); lone,
    jumped: (frames, n) bool; feats: (frames, n, FEATURES) float32 (NaN where not lone);
    reach: pixels a position outside fragments may lie from its identity's path."""
    frames, n, _ = tracks.shape
    lone = lone & np.isfinite(feats[..., 0])
    frags = find_fragments(lone, jumped)
    globals_ = _global_fragments(lone, frags)
    motion = IdentityResult(tracks, np.tile(np.arange(n), (frames, 1)), frags, np.nan, False)
    if n < 2 or not globals_ or min(frags[i].frames for i in globals_[0]) < MIN_TRAIN:
        return motion
    # one BLAS thread: on 2 shared cores OpenBLAS's second thread made the fits and
    # predictions 4x slower (and its sums depend on the thread count)
    with threadpool_limits(1):
        _, accuracy = _train(frags, globals_[0], feats)
        motion.accuracy = accuracy
        if accuracy < MIN_ACCURACY:
            return motion
        lp, label = _accumulate(frags, globals_, feats, lone, n)
    label = _label_globals(frags, globals_, label, lp)
    _label_fragments(frags, label, lp, n)
    order = np.full((frames, n), -1)
    for f in frags:
        if f.identity >= 0:
            order[f.start : f.stop, f.identity] = f.track
    _fill_crossings(order, tracks, frags, reach)
    pos = np.full_like(tracks, np.nan)
    rows, ids = np.nonzero(order >= 0)
    pos[rows, ids] = tracks[rows, order[rows, ids]]
    return IdentityResult(pos, order, frags, accuracy, True)


def _label_fragments(frags, label, lp, n) -> None:
    """Give every fragment its identity and confidence (module doc), in place.

    Evidence: the mean log probability of each identity over the fragment's frames times
    at most ``EFFECTIVE_FRAMES`` (neighbouring frames of one fragment are nearly the same
    picture, not independent evidence), plus ``MOTION_BONUS`` for the identity the linker
    carried into it (the same track's fragment just before or after, once labelled)."""
    mean = np.stack([_frames_of(f, lp).mean(axis=0) for f in frags])
    evidence = mean * np.minimum([f.frames for f in frags], EFFECTIVE_FRAMES)[:, None]
    taken: list[list[tuple[int, int]]] = [[] for _ in range(n)]  # identity -> spans

    def free(k: int, f: Fragment) -> bool:
        return all(f.stop <= a or f.start >= b for a, b in taken[k])

    def give(i: int, k: int) -> None:
        frags[i].identity = k
        taken[k].append((frags[i].start, frags[i].stop))

    for i, k in label.items():
        give(i, k)
    by_track: dict[int, list[int]] = {}
    for i, f in enumerate(frags):
        by_track.setdefault(f.track, []).append(i)
    rest = sorted((i for i in range(len(frags)) if i not in label), key=lambda i: -frags[i].frames)
    post = np.zeros_like(evidence)
    for i in rest:
        score = evidence[i].copy()
        for k in _carried(frags, by_track[frags[i].track], i):
            score[k] += MOTION_BONUS
        for k in np.argsort(-score):
            if free(int(k), frags[i]):
                give(i, int(k))
                break
        post[i] = np.exp(score - score.max())
        post[i] /= post[i].sum()
    for i in label:
        post[i] = np.exp(evidence[i] - evidence[i].max())
        post[i] /= post[i].sum()
    for i, f in enumerate(frags):
        f.confidence = float(post[i, f.identity]) if f.identity >= 0 else float("nan")


def _carried(frags, track_frags: list[int], i: int) -> list[int]:
    """Identities of the labelled fragments of the same track next to fragment i."""
    pos = track_frags.index(i)
    near = [track_frags[p] for p in (pos - 1, pos + 1) if 0 <= p < len(track_frags)]
    return [frags[j].identity for j in near if frags[j].identity >= 0]


def _fill_crossings(order, tracks, frags, reach: float) -> None:
    """Hand the positions outside fragments to the identities missing there, in place:
    first along the linker's track where the fragments on both sides of the stretch
    (or the one side there is) carry one identity, then by optimal pairing with the
    straight path between each identity's sightings, within ``reach`` pixels (or at any
    distance when as many identities are missing as animals are left over)."""
    frames, n = order.shape
    _carry_along_tracks(order, tracks, frags)
    rows, ids = np.nonzero(order >= 0)
    pos = np.full((frames, n, 2), np.nan)
    pos[rows, ids] = tracks[rows, order[rows, ids]]
    path = np.full_like(pos, np.nan)
    t = np.arange(frames)
    for k in range(n):
        seen = np.flatnonzero(np.isfinite(pos[:, k, 0]))
        if seen.size:
            for c in range(2):
                path[:, k, c] = np.interp(t, seen, pos[seen, k, c])
    used = np.zeros((frames, n), dtype=bool)
    used[rows, order[rows, ids]] = True
    for f in np.flatnonzero((order < 0).any(axis=1)):
        dets = np.flatnonzero(~used[f] & np.isfinite(tracks[f, :, 0]))
        want = np.flatnonzero((order[f] < 0) & np.isfinite(path[f, :, 0]))
        if dets.size == 0 or want.size == 0:
            continue
        d = np.linalg.norm(path[f][want][:, None] - tracks[f][dets][None], axis=2)
        r, c = linear_sum_assignment(d)
        # beyond reach only when every missing identity meets one left-over animal
        ok = (d[r, c] <= reach) | (want.size == dets.size)
        order[f, want[r[ok]]] = dets[c[ok]]


def _carry_along_tracks(order: np.ndarray, tracks: np.ndarray, frags) -> None:
    """Identities carried by the linker's tracks through the stretches between their
    fragments, where both ends agree (or only one end exists), in place."""
    frames = order.shape[0]
    by_track: dict[int, list] = {}
    for f in frags:
        if f.identity >= 0:
            by_track.setdefault(f.track, []).append(f)
    for j, own in by_track.items():
        own.sort(key=lambda f: f.start)
        ends = [(0, None)] + [(f.stop, f.identity) for f in own]
        starts = [(f.start, f.identity) for f in own] + [(frames, None)]
        for (a, before), (b, after) in zip(ends, starts, strict=True):
            k = before if after is None or before == after else (after if before is None else None)
            if k is None or b <= a:
                continue
            span = np.arange(a, b)
            span = span[(order[span, k] < 0) & np.isfinite(tracks[span, j, 0])]
            span = span[~(order[span] == j).any(axis=1)]
            order[span, k] = j


def headings(axis: np.ndarray, positions: np.ndarray, min_speed: float) -> np.ndarray:
    """(frames, n) headings, radians (NaN: unknown), from (frames, n) body-axis angles
    (either end may be the head) and (frames, n, 2) positions: where the agent moves
    faster than ``min_speed`` pixels per frame, the end it moves towards is its head;
    elsewhere the end nearer the previous heading (animals do not turn round in a frame)."""
    vel = np.gradient(positions, axis=0) if positions.shape[0] > 1 else np.zeros_like(positions)
    speed = np.linalg.norm(vel, axis=2)
    motion = np.arctan2(vel[..., 1], vel[..., 0])
    out = axis.copy()
    flip = np.cos(axis - motion) < 0
    fast = speed > min_speed
    out[fast & flip] += np.pi
    prev = np.full(axis.shape[1], np.nan)
    for f in range(axis.shape[0]):
        slow = ~fast[f] & np.isfinite(out[f]) & np.isfinite(prev)
        turn = slow & (np.cos(out[f] - prev) < 0)
        out[f, turn] += np.pi
        prev = np.where(np.isfinite(out[f]), out[f], prev)
    return (out + np.pi) % (2 * np.pi) - np.pi
