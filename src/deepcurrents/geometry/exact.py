"""Exact minimal surfaces for checking learned currents: the flat disk and the catenoid."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq


class Disk:
    """The flat disk {z = z0, ρ ≤ R} spanning a circle (its own minimal surface)."""

    def __init__(self, radius: float = 0.5, z: float = 0.0):
        self.radius, self.z = radius, z
        self.area = math.pi * radius**2

    def distance(self, p: np.ndarray) -> np.ndarray:
        """(N, 3) → (N,) Euclidean distance to the disk."""
        rho = np.linalg.norm(p[:, :2], axis=1)
        return np.hypot(p[:, 2] - self.z, np.maximum(rho - self.radius, 0.0))


class Catenoid:
    """The stable catenoid ρ(z) = a cosh(z/a), |z| ≤ h, spanning coaxial circles of radius R at z = ±h.

    a solves R = a cosh(h/a); of its two roots the larger one is the stable (area-minimising) catenoid.
    For R = 0.5, h = 0.25: a = 0.424169, area = 1.497949.
    """

    _PROFILE_SAMPLES = 20001  # profile points for the distance query: spacing ≈ 3e-5, far below any tolerance

    def __init__(self, radius: float = 0.5, half_height: float = 0.25):
        self.radius, self.h = radius, half_height
        g = lambda a: a * math.cosh(half_height / a) - radius
        # a·cosh(h/a) has its minimum at a* = h/1.19967864 (root of tanh(u)·u = 1, u = h/a); the stable root
        # lies in (a*, R].
        a_star = half_height / 1.1996786402577338
        if g(a_star) > 0:
            raise ValueError(f"no catenoid spans circles of radius {radius} at ±{half_height} (too far apart)")
        self.a = brentq(g, a_star, radius)
        a, h = self.a, half_height
        self.area = math.pi * a * (2 * h + a * math.sinh(2 * h / a))
        z = np.linspace(-h, h, self._PROFILE_SAMPLES)
        self._profile = np.stack([a * np.cosh(z / a), z], 1)

    def distance(self, p: np.ndarray, chunk: int = 2048) -> np.ndarray:
        """(N, 3) → (N,) distance to the catenoid (exact up to the profile sampling)."""
        q = np.stack([np.linalg.norm(p[:, :2], axis=1), p[:, 2]], 1)
        out = np.empty(len(q))
        for s in range(0, len(q), chunk):
            d = np.linalg.norm(q[s : s + chunk, None] - self._profile[None], axis=-1)
            out[s : s + chunk] = d.min(1)
        return out


def exact_surface_for(boundary_cfg: dict):
    """The exact minimal surface of a named boundary config, or None where none is known."""
    name = boundary_cfg.get("name")
    if name == "circle":
        return Disk(boundary_cfg.get("radius", 0.5), boundary_cfg.get("z", 0.0))
    if name == "coaxial_circles":
        return Catenoid(boundary_cfg.get("radius", 0.5), boundary_cfg.get("half_height", 0.25))
    return None
