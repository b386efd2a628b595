"""A loop's direction as colours: how the viewer shows which way each boundary loop runs (its edits are
`deepcurrents.geometry.loops`)."""

from __future__ import annotations

import numpy as np


def direction_colors(n_segments: int) -> np.ndarray:
    """(n, 3) uint8 colours along a loop's segments in their order, blue at the first segment to red at the last:
    the loop's orientation (the direction α circulates, which fixes the side the surface's normal points to)."""
    t = np.linspace(0.0, 1.0, max(n_segments, 1))[:n_segments, None]
    blue, red = np.array([40, 90, 230.0]), np.array([230, 50, 40.0])
    return ((1 - t) * blue + t * red).astype(np.uint8)
