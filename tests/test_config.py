"""SimConfig's boundary: two values, validated, recorded."""

import pytest

from swarmrules.config import SimConfig, config_dict
from swarmrules.errors import InputError


def test_boundary_defaults_to_walls_and_is_recorded():
    assert SimConfig().boundary == "walls"
    assert config_dict(SimConfig())["boundary"] == "walls"
    assert config_dict(SimConfig(boundary="periodic"))["boundary"] == "periodic"


@pytest.mark.parametrize("bad", ["wall", "Periodic", "torus", ""])
def test_unknown_boundary_is_an_input_error(bad):
    with pytest.raises(InputError, match="boundary must be 'walls' or 'periodic'"):
        SimConfig(boundary=bad)
