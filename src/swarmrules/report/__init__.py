"""What a user takes home from an extraction: confidence, figures and one HTML page.

``assess`` re-simulates the best trees on fresh seeds and judges them (no plotting);
``write_report`` draws the figures and writes ``report.html`` (imports matplotlib only
when called, so importing this package stays light).
"""

from swarmrules.report.confidence import (
    Alternative,
    Assessment,
    Confidence,
    Fidelity,
    assess,
    equivalent_trees,
    motion_signature,
)

__all__ = [
    "Alternative",
    "Assessment",
    "Confidence",
    "Fidelity",
    "assess",
    "equivalent_trees",
    "motion_signature",
    "write_report",
]


def write_report(out, assessment, record):
    """Write the PNG figures and report.html into folder `out`; returns the HTML path."""
    from swarmrules.report.html import write_report as _write

    return _write(out, assessment, record)
