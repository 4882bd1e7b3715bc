"""The pure pieces: blobs, counts, splitting, linking, gap bridging, background."""

import math

import cv2
import numpy as np
import pytest

from swarmrules.video import background as bgm
from swarmrules.video.detect import agent_counts, blob_pixels, estimate_count, find_blobs
from swarmrules.video.link import Linker, bridge_gaps
from swarmrules.video.render import draw_discs
from swarmrules.video.split import shape_of, split_blob


def disc_mask(centres, radius=12.0, size=(120, 160)):
    img = np.zeros(size, np.float32)
    draw_discs(img, np.asarray(centres, float), radius, 1.0)
    return ((img >= 0.5) * 255).astype(np.uint8)


def test_blob_area_and_centre():
    blobs = find_blobs(disc_mask([[40.25, 50.5], [110.0, 60.0]]))
    assert blobs.areas.size == 2
    np.testing.assert_allclose(blobs.areas, math.pi * 144, rtol=0.04)  # digitisation
    order = np.argsort(blobs.centroids[:, 0])
    np.testing.assert_allclose(blobs.centroids[order], [[40.25, 50.5], [110.0, 60.0]], atol=0.1)
    assert (blobs.roundness > 0.8).all()


def test_holes_are_not_agent():
    ring = np.zeros((80, 80), np.uint8)
    cv2.circle(ring, (40, 40), 30, 255, -1)
    cv2.circle(ring, (40, 40), 15, 0, -1)
    blobs = find_blobs(ring)
    assert blobs.areas[0] == pytest.approx((ring > 0).sum(), rel=0.02)
    pixels = blob_pixels(blobs.contours[0], ring)
    assert pixels.shape[0] == (ring > 0).sum()


def test_touching_agents_are_split():
    truth = np.array([[60.0, 50.0], [84.0, 50.0], [72.0, 70.8]])  # three touching discs
    mask = disc_mask(truth)
    blobs = find_blobs(mask)
    assert blobs.areas.size == 1
    counts = agent_counts(blobs.areas, math.pi * 144)
    assert counts.tolist() == [3]
    pos = split_blob(blob_pixels(blobs.contours[0], mask), 3, np.zeros((0, 2)), None)
    d = np.linalg.norm(pos[:, None] - truth[None], axis=2)
    assert d.min(axis=0).max() < 0.5  # every agent within half a pixel


def test_side_by_side_animals_are_split_between_bodies():
    """Two parallel ellipses touching along their length: the k-means optimum would cut
    them across; the shape test keeps the cut between the bodies."""
    mask = np.zeros((80, 100), np.uint8)
    one = np.zeros_like(mask)
    cv2.ellipse(one, (50, 40), (20, 6), 0, 0, 360, 255, -1)
    shape = shape_of(np.argwhere(one > 0)[:, ::-1].astype(float))
    for y in (34, 46):
        cv2.ellipse(mask, (50, y), (20, 6), 0, 0, 360, 255, -1)
    blobs = find_blobs(mask)
    points = blob_pixels(blobs.contours[0], mask)
    wrong_priors = np.array([[40.0, 40.0], [60.0, 40.0]])  # the across-the-length split
    pos = split_blob(points, 2, wrong_priors, shape)
    pos = pos[np.argsort(pos[:, 1])]
    np.testing.assert_allclose(pos, [[50, 34], [50, 46]], atol=0.6)


def test_counts_nudged_to_expected():
    a = 100.0
    assert agent_counts(np.array([100, 140, 210]), a).tolist() == [1, 1, 2]
    assert agent_counts(np.array([100, 140, 210]), a, expected=5).tolist() == [1, 2, 2]
    # a lone agent is never split because another one is missing
    assert agent_counts(np.array([100, 105]), a, expected=3).tolist() == [1, 1]
    assert agent_counts(np.array([100, 170]), a, expected=2).tolist() == [1, 1]
    assert estimate_count([np.array([100, 100]), np.array([200])], a) == 2


def test_linker_keeps_identities_and_reacquires():
    linker = Linker(2, gate=5.0)
    a, b = np.array([10.0, 10.0]), np.array([30.0, 10.0])
    first = linker.update(np.array([a, b]))
    step = np.array([1.0, 0.0])
    out = [first]
    for k in range(1, 6):
        dets = np.array([b - k * step, a + k * step])  # detections in the other order
        out.append(linker.update(dets))
    out = np.array(out)
    np.testing.assert_allclose(out[:, 0] - out[0, 0], np.arange(6)[:, None] * step)
    # identity 1 disappears for two frames, then comes back far away: re-acquired
    linker.update(np.array([a + 6 * step]))
    missing = linker.update(np.array([a + 7 * step]))
    assert np.isnan(missing[1]).all()
    back = linker.update(np.array([a + 8 * step, [24.0, 16.0]]))
    np.testing.assert_allclose(back[1], [24.0, 16.0])


def test_gate_widens_with_measured_speed():
    """Four agents far apart moving 8 px per frame with a 5 px gate: at first the gate
    misses them and they are re-acquired (a jump, a new fragment) in every frame; once
    100 steps per frame are measured (8 px each), the gate becomes 4 x 8 = 32 px and they
    are linked in every frame with no jump."""
    linker = Linker(4, gate=5.0)
    start = np.array([[0.0, 0.0], [0.0, 200.0], [0.0, 400.0], [0.0, 600.0]])
    seen = []
    for f in range(80):
        out = linker.update(start + [8.0 * f, 0.0])
        seen.append(np.isfinite(out[:, 0]).all() and not linker.jumped.any())
    assert linker.gate == pytest.approx(32.0)
    assert not any(seen[1:49]) and all(seen[50:])


def test_bridge_gaps():
    pos = np.zeros((10, 2, 2))
    pos[:, 0, 0] = np.arange(10)
    pos[3:5, 0] = np.nan
    pos[0:8, 1] = np.nan  # a leading run of 8
    filled, runs, count = bridge_gaps(pos, max_gap=3)
    np.testing.assert_allclose(filled[3:5, 0, 0], [3, 4])
    assert np.isnan(filled[0:8, 1]).all() and runs == 1 and count == 2
    filled, runs, count = bridge_gaps(pos, max_gap=8)
    assert runs == 2 and count == 10 and not np.isnan(filled).any()


def test_trigger_follows_uneven_light():
    bg = np.tile(np.linspace(100, 220, 64).astype(np.uint8), (32, 1))
    trig = bgm.trigger_image(bg, t0=60.0, sigma=1.0, polarity="dark")
    ref = bgm.reference_level(bg)
    margin = bg.astype(float) - trig
    # the margin scales with the local brightness (relative contrast)
    np.testing.assert_allclose(margin, 60.0 * bg / ref, atol=1.0)


def test_static_agent_removed_from_background():
    bg = np.full((100, 100), 200, np.uint8)
    cv2.circle(bg, (30, 30), 10, 40, -1)  # an agent that never moved
    cv2.line(bg, (0, 80), (99, 80), 40, 1)  # a thin dark line is part of the scene
    surface = bgm.lighting_surface(bg)
    fixed, regions, _ = bgm.repair_static(bg, surface, "dark", 80.0, math.pi * 100, 5000)
    assert regions == 1
    assert abs(int(fixed[30, 30]) - 200) <= 2 and fixed[80, 50] == 40
