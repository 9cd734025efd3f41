"""How an FMU's drag table is read between its nodes: the interpolation ``c/drag_core.c`` does, in Python.

An element's table at one temperature node is an :class:`ElementNode` (a slip row per sleeve node);
between two nodes :func:`aligned_interpolation` blends the kinks' positions before the values, so a
kink moves with temperature or drum speed instead of being smeared; :func:`element_table_torque` is
the tabulated torque between two temperature nodes, what the refinement checks against the drag code.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def aligned_interpolation(slips, features_low, evaluate_low, features_high, evaluate_high, weight):
    """Value at ``slips`` between two nodes, ``weight`` of the way to the upper one.

    The features are blended, a slip's fraction within its blended feature interval is taken to
    the same fraction of that interval at each node, and the two node values (``evaluate_low``,
    ``evaluate_high``: functions of slip) are blended: a kink (the clutch film's onset) moves with
    temperature or drum speed instead of being smeared. This is ``blend_positions`` in
    ``c/drag_core.c``, here for the refinement's checks.
    """
    features = (1.0 - weight) * features_low + weight * features_high
    k = np.clip(np.searchsorted(features, slips, side="right") - 1, 0, features.size - 2)
    width = features[k + 1] - features[k]
    fraction = np.where(width > 0.0, (slips - features[k]) / np.where(width > 0.0, width, 1.0), 0.0)
    at_low = features_low[k] + fraction * (features_low[k + 1] - features_low[k])
    at_high = features_high[k] + fraction * (features_high[k + 1] - features_high[k])
    return (1.0 - weight) * evaluate_low(at_low) + weight * evaluate_high(at_high)


@dataclass
class ElementNode:
    """One element's table at one temperature node: a slip table per drum (sleeve) node.

    Elements whose torque does not depend on the sleeve speed beyond their slip have one sleeve
    node (its value unused); the corrected open clutch, whose drum turns with the engine, has
    several, each with its own slip range and kinks.
    """

    sleeve: np.ndarray  # [rad/s]
    features: list[np.ndarray]
    slips: list[np.ndarray]
    torques: list[np.ndarray]

    def at(self, sleeve: float):
        """(features, torque as a function of slip) at a sleeve speed [rad/s], as ``node_torque`` in C."""
        if self.sleeve.size == 1:
            return self.features[0], lambda x: np.interp(x, self.slips[0], self.torques[0])
        k = int(np.clip(np.searchsorted(self.sleeve, sleeve, side="right") - 1, 0, self.sleeve.size - 2))
        u = (sleeve - self.sleeve[k]) / (self.sleeve[k + 1] - self.sleeve[k])
        features = (1.0 - u) * self.features[k] + u * self.features[k + 1]

        def evaluate(x):
            return aligned_interpolation(x, self.features[k], lambda y: np.interp(y, self.slips[k], self.torques[k]),
                                         self.features[k + 1],
                                         lambda y: np.interp(y, self.slips[k + 1], self.torques[k + 1]), u)
        return features, evaluate


def element_table_torque(low: ElementNode, high: ElementNode, weight: float, sleeve: float, slips):
    """An element's tabulated torque at ``slips`` [N m], ``weight`` of the way from temperature
    node ``low`` to ``high``, at a sleeve speed [rad/s]: what ``element_torque`` in C computes."""
    features_low, evaluate_low = low.at(sleeve)
    features_high, evaluate_high = high.at(sleeve)
    return aligned_interpolation(np.asarray(slips, dtype=float), features_low, evaluate_low, features_high,
                                 evaluate_high, weight)
