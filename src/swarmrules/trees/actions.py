"""The nine leaf actions of the reference model (SPEC §1) and their integer codes.

The integer index of an action is what the simulator kernel sees; the order here is
fixed and part of the file formats (it never changes).
"""

from __future__ import annotations

__all__ = [
    "ACTIONS",
    "SHORT_CODES",
    "N_ACTIONS",
    "CANCELLING_PAIRS",
    "FAILING_LEAF",
    "action_index",
]

ACTIONS: tuple[str, ...] = (
    "aggregation",
    "dispersion",
    "separation",
    "clustering",
    "random",
    "north_east",
    "north_west",
    "south_east",
    "south_west",
)
SHORT_CODES: tuple[str, ...] = ("A", "D", "S", "C", "R", "NE", "NW", "SE", "SW")
N_ACTIONS = len(ACTIONS)

# A leaf that always returns FAILURE and contributes nothing. Not an action a user can
# name: it exists so the Sequence failure path of the kernel can be tested.
FAILING_LEAF = N_ACTIONS

CANCELLING_PAIRS: tuple[frozenset[int], ...] = tuple(
    frozenset((ACTIONS.index(a), ACTIONS.index(b)))
    for a, b in (
        ("aggregation", "dispersion"),
        ("north_east", "south_west"),
        ("north_west", "south_east"),
    )
)

_LOOKUP = {name: i for i, name in enumerate(ACTIONS)}
_LOOKUP.update({code.lower(): i for i, code in enumerate(SHORT_CODES)})
_LOOKUP.update({name.replace("_", "-"): i for i, name in enumerate(ACTIONS)})
_LOOKUP.update({name.replace("_", ""): i for i, name in enumerate(ACTIONS)})


def action_index(word: str) -> int | None:
    """Index of an action given its name or short code, any case; None if unknown."""
    return _LOOKUP.get(word.strip().lower())
