import numpy as np
import pytest

from swarmrules.fitness import Normaliser, fitness


def test_normaliser_uses_all_frames_of_all_candidates():
    # two candidates, two frames, two channels
    m = np.array([[[0.0, 5.0], [2.0, 5.0]], [[4.0, 5.0], [1.0, 5.0]]])
    norm = Normaliser.fit(m)
    np.testing.assert_array_equal(norm.lo, [0.0, 5.0])
    # channel 1 is flat (range 0 < 1e-12): scale 1
    np.testing.assert_array_equal(norm.scale, [4.0, 1.0])


def test_fitness_by_hand():
    norm = Normaliser(lo=np.array([0.0, 10.0]), scale=np.array([4.0, 2.0]))
    obs = np.array([[0.0, 10.0], [4.0, 12.0]])  # normalised: [[0, 0], [1, 1]]
    cand = np.array(
        [
            [[0.0, 10.0], [4.0, 12.0]],  # identical: 0
            [[2.0, 10.0], [4.0, 10.0]],  # normalised [[.5, 0], [1, 0]]: sqrt(.25 + 1)
        ]
    )
    np.testing.assert_allclose(fitness(obs, cand, norm), [0.0, np.sqrt(1.25)])


def test_fitness_is_symmetric_in_channels_and_nonnegative():
    rng = np.random.default_rng(0)
    cand = rng.normal(size=(6, 11, 9))
    norm = Normaliser.fit(cand)
    f = fitness(cand[0], cand, norm)
    assert f[0] == 0.0 and (f[1:] > 0).all()
    perm = rng.permutation(9)
    f2 = fitness(cand[0][:, perm], cand[:, :, perm], Normaliser.fit(cand[:, :, perm]))
    np.testing.assert_allclose(f, f2)


def test_observation_outside_the_first_generation_range_is_not_clipped():
    norm = Normaliser(lo=np.zeros(1), scale=np.ones(1))
    assert fitness(np.array([[3.0]]), np.array([[[0.0]]]), norm)[0] == pytest.approx(3.0)
