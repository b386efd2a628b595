"""Rotation matrices, one home: about a coordinate axis (batched), by Euler angles, about any unit axis."""

from __future__ import annotations

import numpy as np
import torch

# The coordinate axes by name, and the (row, column) pair each rotation turns.
AXES = {"x": 0, "y": 1, "z": 2}
_PLANES = ((1, 2), (2, 0), (0, 1))


def coordinate_rotation(axis: int | str, angle: torch.Tensor) -> torch.Tensor:
    """Rotations (B, 3, 3) by angles (B,) (radians, right-handed) about coordinate axis `axis` (0/x, 1/y, 2/z)."""
    i, j = _PLANES[AXES.get(axis, axis)]
    c, s = torch.cos(angle), torch.sin(angle)
    r = torch.eye(3, dtype=angle.dtype).repeat(len(angle), 1, 1)
    r[:, i, i], r[:, i, j], r[:, j, i], r[:, j, j] = c, -s, s, c
    return r


def euler_rotation(angles: torch.Tensor) -> torch.Tensor:
    """R = R_z(γ) R_y(β) R_x(α) for angles (α, β, γ) (3,) in radians → (3, 3) float64."""
    a = torch.as_tensor(angles, dtype=torch.float64).reshape(3, 1)
    rx, ry, rz = (coordinate_rotation(k, a[k])[0] for k in range(3))
    return rz @ ry @ rx


def axis_rotation(axis: np.ndarray, degrees: float) -> np.ndarray:
    """(3, 3) rotation by `degrees` about the unit vector `axis` (3,) (Rodrigues), float64 numpy."""
    t = np.radians(degrees)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(t) * k + (1 - np.cos(t)) * k @ k
