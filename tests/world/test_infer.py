"""World inference: the first frame's overlap count."""

import numpy as np


def test_overlaps_by_blocks_equal_all_pairs_at_once():
    """The first frame's overlapping pairs, counted a block of agents at a time: the
    count of all pairs at once (random points over several blocks, and a lattice whose
    neighbours are 1% beyond the limit, then 3% within it)."""
    from swarmrules.world import infer

    def all_pairs(first, radius):
        i, j = np.triu_indices(len(first), 1)
        return int((np.linalg.norm(first[i] - first[j], axis=1) < 2 * radius * 0.99).sum())

    rng = np.random.default_rng(4)
    first = rng.uniform(0, 12, (600, 2))
    assert infer._overlaps(first, 0.25) == all_pairs(first, 0.25) > 0
    lattice = np.stack(np.meshgrid(np.arange(20), np.arange(20)), -1).reshape(-1, 2) * 0.5
    assert infer._overlaps(lattice, 0.25) == all_pairs(lattice, 0.25) == 0
    assert infer._overlaps(lattice, 0.26) == all_pairs(lattice, 0.26) == 760
