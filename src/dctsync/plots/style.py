"""The look every figure shares: the page width, the colours of the drag components and phases, saving.

Each drag component keeps one colour across every figure (:data:`COMPONENT_COLOURS`).
"""

from __future__ import annotations

import matplotlib.pyplot as plt

from dctsync.reflection import COMPONENTS

A4_WIDTH_IN = 7.5
#: One colour per drag component, the same in every figure.
COMPONENT_COLOURS = dict(zip(COMPONENTS, (
    "#d62728",  # open clutch
    "#ff7f0e",  # concentric shafts
    "#8c564b",  # inter-shaft bearings
    "#7f7f7f",  # support bearings
    "#bcbd22",  # idler bearings
    "#2ca02c",  # tooth friction
    "#1f77b4",  # windage
    "#9467bd",  # cone films
)))
#: The shading of each phase of an engagement (I to VI) behind the curves over time.
PHASE_COLOURS = {"I": "#f0f0f0", "II": "#dde8f5", "III": "#fde6cf", "IV": "#e3f1dc", "V": "#f6dce6", "VI": "#e8e0f3"}


def save(figure, path, fmt=None) -> None:
    """Write ``figure`` to ``path`` (format ``fmt``, else from the suffix) and close it."""
    try:
        figure.savefig(path, dpi=150, bbox_inches="tight", format=fmt)
    finally:
        plt.close(figure)


def _arrow(shift: str) -> str:
    return shift.replace("-", "→")
