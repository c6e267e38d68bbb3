"""Soil heterogeneity: the slowly varying multiplier of a tool's draft along its path."""

from __future__ import annotations

import math

import numpy as np

from hitchtrack.params import ToolParams

__all__ = ["draft_multipliers"]


def draft_multipliers(tool: ToolParams, distance: float, rng: np.random.Generator,
                      ) -> tuple[tuple[float, ...], float]:
    """Sample the multiplier m(d) of ``tool``'s forces over ``distance`` metres of travel.

    m(d) = max(0, 1 + z(d)) with z a stationary first-order autoregressive (Ornstein–Uhlenbeck)
    process of standard deviation ``tool.draft_variation`` and correlation length
    ``tool.variation_length``, sampled every quarter correlation length.

    Parameters
    ----------
    tool : ToolParams
        The tool.
    distance : float
        Distance to cover [m], ≥ 0.
    rng : numpy.random.Generator
        Source of randomness (seed it for reproducible runs).

    Returns
    -------
    tuple
        ``(multipliers, spacing)``: the samples and their spacing [m]. Empty samples when the
        tool does not vary.
    """
    if tool.draft_variation == 0.0 or not tool.engaged:
        return (), 1.0
    spacing = tool.variation_length / 4.0
    count = math.ceil(max(distance, 0.0) / spacing) + 2
    keep = math.exp(-spacing / tool.variation_length)
    innovation = tool.draft_variation * math.sqrt(1.0 - keep * keep)
    noise = rng.standard_normal(count)
    values = np.empty(count)
    values[0] = tool.draft_variation * noise[0]
    for index in range(1, count):
        values[index] = keep * values[index - 1] + innovation * noise[index]
    return tuple(float(v) for v in np.maximum(0.0, 1.0 + values)), spacing
