"""The memory budget every stage sizes its work by (docs/model.md, "Safety and resources").

``SWARMRULES_MEMORY_GB`` gibibytes, default 3, so that a whole process (Python, numpy,
numba and their code included) stays under 4 GB. Readers refuse files whose arrays
would not fit it before decompressing them; ``search.memory`` sizes and refuses
extractions by it.
"""

from __future__ import annotations

import math
import os

from swarmrules.errors import InputError

__all__ = ["DEFAULT_BUDGET_GB", "budget_bytes", "gigabytes"]

DEFAULT_BUDGET_GB = 3.0


def gigabytes(n: float) -> str:
    return f"{n / 2**30:.2f} GB"


def budget_bytes() -> int:
    """The memory budget in bytes (``SWARMRULES_MEMORY_GB``, default 3)."""
    text = os.environ.get("SWARMRULES_MEMORY_GB", "")
    try:
        gb = float(text) if text else DEFAULT_BUDGET_GB
    except ValueError:
        gb = math.nan
    if not (math.isfinite(gb) and gb > 0):
        raise InputError(f"SWARMRULES_MEMORY_GB must be a positive number of gigabytes: {text!r}")
    return int(gb * 2**30)
