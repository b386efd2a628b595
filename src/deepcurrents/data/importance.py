"""Importance sampling of the current loss: more points where the current changes, the same expectation.

The loss is E_{x∼U(U)} g(x) with g = w_x|B_x ω(x)|. Most of U is far from the target Σ, where ω only has to
cancel α smoothly; the surface, its jump and its boundary live in a thin band. The sampler draws a fixed share
β of each step's N points uniformly from M, the voxels of a coarse grid over U within `radius` of Σ, and the
rest uniformly from U. Minimal surfaces have no target, only Γ: there M is the voxels within `radius` of the
boundary curve, where α is singular and the sheet has to meet its rim (`NearSurfaceSampler.near_curve`). With
counts fixed, the balance-heuristic weight

    ŵ(x) = u(x) / ((1 − β) u(x) + β m(x)) = 1 / ((1 − β) + β · vol(U)/vol(M) · [x ∈ M])

(u, m the uniform densities on U and M) makes the mean of ŵ(x_i) g(x_i) an unbiased estimate of E_U g
(Veach's multiple importance sampling with deterministic sample counts), so the minimiser is the paper's.
The order of the points is shuffled, so that the boundary weighting of eq. 23, which takes the first half of
the points, still falls on a random half.
"""

from __future__ import annotations

import numpy as np
import torch

from deepcurrents.errors import ConfigError
from deepcurrents.geometry.mesh_ops import closest_points_on_mesh, face_areas_torch
from deepcurrents.mesh_comparison import mesh_area, sample_surface

# Cells per axis of the occupancy grid over U: 64 gives cells of 2/64 ≈ 0.031 over [-1, 1]³, finer than the
# default band radius (0.05), and its 262,144 cell centres take one closest-point query (about a second).
OCCUPANCY_RESOLUTION = 64


def _occupancy_by_distance(vertices, faces, lo: float, cell: float, resolution: int, radius: float) -> np.ndarray:
    """Voxels whose centre lies within radius + half a diagonal of Σ (one closest-point query per voxel)."""

    axis = lo + cell * (np.arange(resolution) + 0.5)
    centres = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3)
    sqd, _, _ = closest_points_on_mesh(centres, vertices.numpy(), faces.numpy())
    return np.sqrt(np.maximum(sqd, 0)) <= radius + 0.5 * np.sqrt(3) * cell


# Area samples per voxel-sized patch of Σ for the sampled occupancy: enough that a patch is rarely missed (a
# missed voxel only narrows M; the weights stay exact for the M that `in_band` tests).
SAMPLES_PER_CELL_AREA = 8


def _occupancy_by_samples(vertices, faces, lo: float, cell: float, resolution: int, radius: float) -> np.ndarray:
    """Voxels holding an area sample of Σ, dilated by ⌈radius / cell⌉ voxels along each axis (a cube).

    About a hundred times faster than `_occupancy_by_distance` (no closest-point queries): for meshes that
    change every step, such as the augmented meshes of a shape space.
    """
    return _occupancy_of_points(surface_samples(vertices, faces, cell), lo, cell, resolution, radius)


def surface_samples(vertices, faces, cell: float) -> np.ndarray:
    """The area samples `_occupancy_by_samples` marks voxels with: SAMPLES_PER_CELL_AREA per voxel-sized patch of
    Σ (vertices (V, 3), faces (F, 3) tensors), a fixed seed. (P, 3) float64."""

    v, f = vertices.double().numpy(), faces.numpy()
    y, _ = sample_surface(v, f, max(1, int(SAMPLES_PER_CELL_AREA * mesh_area(v, f) / cell**2)), seed=0)
    return y


# Points per voxel length along Γ for its occupancy: 4 puts several in every voxel a segment crosses.
SAMPLES_PER_CELL_LENGTH = 4


def _occupancy_of_curve(segments: torch.Tensor, lo: float, cell: float, resolution: int, radius: float) -> np.ndarray:
    """Voxels that segments (S, 2, 3) pass through, dilated by ⌈radius / cell⌉ voxels along each axis."""
    seg = segments.double().numpy()
    a, b = seg[:, 0], seg[:, 1]
    counts = np.maximum(1, np.ceil(SAMPLES_PER_CELL_LENGTH * np.linalg.norm(b - a, axis=1) / cell)).astype(int)
    t = np.concatenate([np.arange(c + 1) / c for c in counts])
    first = np.repeat(a, counts + 1, axis=0)
    y = first + t[:, None] * (np.repeat(b, counts + 1, axis=0) - first)
    return _occupancy_of_points(y, lo, cell, resolution, radius)


def dilate_cube_dense(occupied: np.ndarray, resolution: int, k: int) -> np.ndarray:
    """The voxels within k voxels of an occupied one along each axis (a (2k+1)³ cube), by one 3-D max-pool over
    the whole grid: the plain reference for `dilate_cube`. occupied: (P, 3) voxel indices in [0, R) → (R³,) bool."""
    grid = torch.zeros(1, 1, resolution, resolution, resolution)
    grid[0, 0, occupied[:, 0], occupied[:, 1], occupied[:, 2]] = 1.0
    grid = torch.nn.functional.max_pool3d(grid, 2 * k + 1, stride=1, padding=k)
    return grid.reshape(-1).numpy() > 0


def dilate_cube(occupied: np.ndarray, resolution: int, k: int) -> np.ndarray:
    """`dilate_cube_dense`'s voxels by three passes of boolean shifts, one axis each (a cube's maximum is
    separable): 6k array ORs instead of a (2k+1)³ window at every voxel (a hand's band on the 64³ grid: ~0.4 ms
    against ~60-90 ms for the pool, one EPYC core; the data stream builds one band per augmented mesh per step).
    occupied: (P, 3) voxel indices in [0, R) → (R³,) bool."""
    grid = np.zeros((resolution,) * 3, dtype=bool)
    grid[occupied[:, 0], occupied[:, 1], occupied[:, 2]] = True
    for axis in range(3):
        out = grid.copy()
        for shift in range(1, k + 1):
            for to, source in ((slice(shift, None), slice(None, -shift)), (slice(None, -shift), slice(shift, None))):
                dst, src = [slice(None)] * 3, [slice(None)] * 3
                dst[axis], src[axis] = to, source
                out[tuple(dst)] |= grid[tuple(src)]
        grid = out
    return grid.reshape(-1)


def _occupancy_of_points(y: np.ndarray, lo: float, cell: float, resolution: int, radius: float,
                         dilate=dilate_cube) -> np.ndarray:
    """Voxels holding a point of y (P, 3), dilated by ⌈radius / cell⌉ voxels along each axis (`dilate`: the
    implementation, `dilate_cube` or its reference). (R³,) bool."""
    ijk = np.clip(np.floor((y - lo) / cell).astype(np.int64), 0, resolution - 1)
    return dilate(ijk, resolution, int(np.ceil(radius / cell)))


# How M is found: by distance (exact, ~1 s on the 64³ grid) or from area samples (~10 ms).
OCCUPANCY_METHODS = {"distance": _occupancy_by_distance, "samples": _occupancy_by_samples}


class NearSurfaceSampler:
    """Draws N points of U, a share `fraction` of them uniformly in the voxels near a mesh (or, built by
    `near_curve`, near a polygon), with their weights.

    Args:
        vertices (V, 3), faces (F, 3): the target Σ.
        domain: (lo, hi), U = [lo, hi]³.
        fraction: β ∈ (0, 1): the share of points drawn near Σ.
        radius: a voxel belongs to M when its centre lies within radius + half its diagonal of Σ.
        resolution: cells per axis of the occupancy grid.
        occupancy: how M is found, "distance" (voxel centres within radius + half a diagonal of Σ) or
            "samples" (voxels holding an area sample, dilated; for meshes that change every step).
    """

    def __init__(self, vertices: torch.Tensor, faces: torch.Tensor, domain=(-1.0, 1.0), fraction: float = 0.5,
                 radius: float = 0.05, resolution: int = OCCUPANCY_RESOLUTION, occupancy: str = "distance"):
        if occupancy not in OCCUPANCY_METHODS:
            raise ConfigError(f"near-surface occupancy={occupancy!r}: one of {', '.join(OCCUPANCY_METHODS)}")
        self._set_up(domain, fraction, radius, resolution, "near_surface", "the target",
                     lambda lo, cell: OCCUPANCY_METHODS[occupancy](vertices, faces, lo, cell, resolution, radius))

    @classmethod
    def near_curve(cls, segments: torch.Tensor, domain=(-1.0, 1.0), fraction: float = 0.5, radius: float = 0.05,
                   resolution: int = OCCUPANCY_RESOLUTION) -> NearSurfaceSampler:
        """The sampler whose band M is the voxels within ~radius of a polygon Γ, segments (S, 2, 3): for minimal
        surfaces, which have Γ and no target."""
        sampler = cls.__new__(cls)
        sampler._set_up(domain, fraction, radius, resolution, "near_boundary", "Γ",
                        lambda lo, cell: _occupancy_of_curve(segments, lo, cell, resolution, radius))
        return sampler

    def _set_up(self, domain, fraction: float, radius: float, resolution: int, key: str, what: str,
                occupancy) -> None:
        """Checks the values (named as the config keys data.<key>_fraction / _radius) and finds M, the voxels
        `occupancy(lo, cell)` marks near `what`."""
        if not 0 < fraction < 1:
            raise ConfigError(f"data.{key}_fraction={fraction}: must be in [0, 1) (0 = uniform sampling)")
        if not radius > 0:
            raise ConfigError(f"data.{key}_radius={radius}: must be positive")
        lo, hi = (float(d) for d in domain)
        self.lo, self.hi, self.fraction = lo, hi, float(fraction)
        self.cell = (hi - lo) / resolution
        near = occupancy(lo, self.cell)
        self.cells = torch.from_numpy(np.nonzero(near)[0])  # flat indices of M's voxels
        self.resolution = resolution
        if len(self.cells) == 0:
            raise ConfigError(f"{key.replace('_', '-')} sampling: no voxel of U lies near {what}")
        self.volume_ratio = resolution**3 / len(self.cells)  # vol(U) / vol(M)

    @property
    def band_share(self) -> float:
        """vol(M) / vol(U)."""
        return len(self.cells) / self.resolution**3

    def in_band(self, x: torch.Tensor) -> torch.Tensor:
        """Whether points x (N, 3) lie in a voxel of M. (N,) bool."""
        r = self.resolution
        ijk = ((x - self.lo) / self.cell).floor().long().clamp(0, r - 1)
        flat = (ijk[:, 0] * r + ijk[:, 1]) * r + ijk[:, 2]
        mask = torch.zeros(r**3, dtype=torch.bool)
        mask[self.cells] = True
        return mask[flat]

    def weights(self, x: torch.Tensor, share: float | None = None) -> torch.Tensor:
        """ŵ(x) of the module docstring for points x (N, 3), with β the share of them drawn in M (default: the
        configured fraction; `sample` passes the share it really drew, ⌊βN⌉/N, which keeps ŵ exact). (N,) float64."""
        beta = self.fraction if share is None else share
        inside = self.in_band(x)
        near = 1.0 / ((1.0 - beta) + beta * self.volume_ratio)
        return torch.where(inside, torch.tensor(near, dtype=torch.float64),
                           torch.tensor(1.0 / (1.0 - beta), dtype=torch.float64))

    def sample(self, n: int, generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
        """n points (n, 3) float32 in shuffled order (⌊β n⌉ of them in M) and their weights (n,) float64."""
        n_near = round(self.fraction * n)
        far = self.lo + (self.hi - self.lo) * torch.rand(n - n_near, 3, generator=generator, dtype=torch.float64)
        pick = self.cells[torch.randint(len(self.cells), (n_near,), generator=generator)]
        r = self.resolution
        ijk = torch.stack([pick // (r * r), (pick // r) % r, pick % r], 1).double()
        # in float64, so that a point drawn in a voxel of M stays in it (float32 could round onto its far face)
        near = self.lo + self.cell * (ijk + torch.rand(n_near, 3, generator=generator, dtype=torch.float64))
        x = torch.cat([far, near])[torch.randperm(n, generator=generator)]
        return x.float(), self.weights(x, n_near / n)


class BendSurfaceSampler:
    """Surface-loss points with a share drawn where Σ bends, and the weights that keep the loss E_Σ.

    The surface loss (eq. 24) is the mean of the hinge over area samples of Σ. Where Σ is flat a sharp jump is easy
    to place; fingertips, the gaps between fingers and creases are where the learned surface is off. A face f
    is drawn with probability q_f = (1 − β) a_f / A + β a_f b_f / Σ a b, with b_f the largest angle between f's
    normal and a neighbour's (0 on a flat mesh, where this is area sampling), and a point drawn on it weighs
    (a_f / A) / q_f, so the weighted mean is an unbiased estimate of the paper's E_Σ.

    Args:
        vertices (V, 3), faces (F, 3): Σ. fraction: β ∈ [0, 1).
    """

    def __init__(self, vertices: torch.Tensor, faces: torch.Tensor, fraction: float):
        import trimesh

        if not 0 <= fraction < 1:
            raise ConfigError(f"data.surface_bend_fraction={fraction}: must be in [0, 1) (0 = area sampling)")

        mesh = trimesh.Trimesh(vertices.double().numpy(), faces.numpy(), process=False)
        area = face_areas_torch(vertices.double(), faces)  # the areas the stream's plain area sampling draws by
        bend = np.zeros(len(faces))
        if len(mesh.face_adjacency):
            np.maximum.at(bend, mesh.face_adjacency[:, 0], mesh.face_adjacency_angles)
            np.maximum.at(bend, mesh.face_adjacency[:, 1], mesh.face_adjacency_angles)
        bent = area * torch.tensor(bend)
        uniform = area / area.sum()
        self.probabilities = uniform if not bent.sum() > 0 else (1 - fraction) * uniform + fraction * bent / bent.sum()
        self.face_weights = torch.where(self.probabilities > 0, uniform / self.probabilities, torch.zeros_like(uniform))

    def faces(self, m: int, generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
        """m face indices (m,) drawn from q and their points' weights (m,) float64."""
        face = torch.multinomial(self.probabilities, m, replacement=True, generator=generator)
        return face, self.face_weights[face]
