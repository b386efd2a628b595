"""What each application's data may be set to: one typed settings class per datamodule, written once (torch-free).

    MinimalData         `data=minimal`         samples of U for a minimal surface (§5.1)
    ReconstructionData  `data=reconstruction`  one target mesh, samples of U and of Σ (§5.2)
    BodyPartData        `data=body_part`       one part of one prepared body (stitching)
    ShapeSpaceData      `data=shape_space`     augmented meshes of a prepared category (§5.3)
    (the reconstruction, body-part and shape-space data share `TargetSamples`: U, the boundary weighting, ε,
    the meshing box, sampling near Σ)
    PlanarData          `data=planar`          Figure 1's signed point pair in the plane

Each field carries its default, its rule and what it does. The ConfigStore holds the defaults as
`data_settings/<option>` (`config.store`), which conf/data/<option>.yaml composes under its own `_target_` and the
keys that are interpolations of the run (the boundary, the data folder, the seed, the prepared loop count); the
datamodules take their keyword defaults from the same instances; validation checks every value by the rules of its
datamodule's class (`SETTINGS_OF_TARGET`). The paper's constants are named here once and read by the modules that use them.
"""

from __future__ import annotations

from dataclasses import dataclass

from deepcurrents.config.rules import (
    COUNT,
    COUNT0,
    FRACTION,
    INTERVAL,
    NON_NEGATIVE,
    POSITIVE,
    POSITIVE_RANGE,
    SHARE,
    SWITCH,
    TEXT,
    Coordinates,
    Maybe,
)
from deepcurrents.config.settings import setting

# §5.2, eq. 23: half of the current-loss samples carry the Gaussian boundary weight exp(−d_Γ² / 2σ²), σ = 0.1 in
# the units of meshes scaled into [-0.5, 0.5]³; the rest have weight 1.
PAPER_BOUNDARY_WEIGHTED_FRACTION = 0.5
PAPER_BOUNDARY_SIGMA = 0.1
# §5.2, eq. 24: the surface loss probes f at ε ~ U[0.0199, 0.0201] on either side of Σ.
PAPER_SURFACE_EPS_RANGE = (0.0199, 0.0201)
# §5.3's augmentation: Euler angles ~ U[−10°, 10°], loop scales ~ U[0.85, 1.15] per principal direction,
# shifts ~ U[−0.05, 0.05]³.
PAPER_ROTATION_DEG = 10.0
PAPER_LOOP_SCALE = (0.85, 1.15)
PAPER_SHIFT = 0.05
# The augmented mesh must stay within |x|∞ ≤ this: the evaluation box of mesh_bounds (0.6) keeps a margin to
# U = [-1, 1]³ so that the surface and the samples around it stay inside the sampled domain.
DEFAULT_MAX_EXTENT = 0.6
# Marching-cubes box: the target box plus a margin, so that a reconstruction overshooting the target by up to
# 0.1 is meshed, not clipped, and the voxels are 2.2/1.1 ≈ 1.8× finer than over U = [-1, 1]³.
DEFAULT_MESH_BOUNDS = (-0.6, 0.6)
# U = [-1, 1]³ (the paper's).
DEFAULT_DOMAIN = (-1.0, 1.0)
# Importance sampling near Σ or Γ draws from this band when it is on.
DEFAULT_NEAR_RADIUS = 0.05


@dataclass(frozen=True)
class MinimalData:
    """A minimal surface's samples (`data.minimal.MinimalSurfaceData`)."""

    points_per_step: int = setting(4096, COUNT, "uniform samples of U per step (paper: 4096)")
    domain: tuple = setting(DEFAULT_DOMAIN, INTERVAL, "U = [lo, hi]³")
    near_boundary_fraction: float = setting(0.0, SHARE, "importance sampling (not the paper's): share of U samples "
                                                        "drawn near Γ, reweighted to keep the loss unbiased")
    near_boundary_radius: float = setting(DEFAULT_NEAR_RADIUS, POSITIVE, "the band near Γ those samples come from")


@dataclass(frozen=True)
class TargetSamples:
    """What a reconstruction and a shape space sample alike around their target meshes (§5.2's metric and losses)."""

    domain: tuple = setting(DEFAULT_DOMAIN, INTERVAL, "U = [lo, hi]³ (paper: [-1, 1]³)")
    boundary_weighted_fraction: float = setting(PAPER_BOUNDARY_WEIGHTED_FRACTION, FRACTION,
                                                "share of U samples weighted by exp(-d_Γ²/2σ²) (paper: half; 0: off)")
    boundary_sigma: float = setting(PAPER_BOUNDARY_SIGMA, POSITIVE, "σ of the boundary weighting (eq. 23)")
    surface_eps: tuple = setting(PAPER_SURFACE_EPS_RANGE, POSITIVE_RANGE, "ε ~ U[lo, hi] of the surface loss "
                                                                          "(eq. 24)")
    mesh_bounds: tuple = setting(DEFAULT_MESH_BOUNDS, INTERVAL, "marching-cubes box for evaluation (the target box "
                                                                "and a margin; the comparison: eval.*)")
    near_surface_fraction: float = setting(0.0, SHARE, "importance sampling (not the paper's): share of U samples "
                                                       "drawn near Σ, reweighted to keep the loss unbiased")
    near_surface_radius: float = setting(DEFAULT_NEAR_RADIUS, POSITIVE, "the band near Σ those samples come from")


@dataclass(frozen=True)
class ReconstructionData(TargetSamples):
    """One target surface and its samples (`data.reconstruction.ReconstructionData`)."""

    category: str | None = setting("hands", Maybe(TEXT), "hands | heads | feet | torsos | arms | forearms")
    index: int = setting(0, COUNT0, "which mesh of the category")
    mesh_path: str | None = setting(None, Maybe(TEXT), "any mesh file instead of a prepared mesh (must lie in "
                                                       "[-0.5, 0.5]³ unless fit_to_box)")
    fit_to_box: bool = setting(False, SWITCH, "rescale mesh_path into [-0.49, 0.49]³ instead of refusing it")
    points_per_step: int = setting(4000, COUNT, "uniform samples of U per step for the current loss (paper: 4000)")
    surface_points_per_step: int = setting(4000, COUNT, "samples on Σ per step for the surface loss (paper: 4000)")
    num_workers: int = setting(0, COUNT0, "DataLoader workers computing closest points (0: the main process)")
    surface_bend_fraction: float = setting(0.0, SHARE, "importance sampling of the surface loss (not the paper's): "
                                                       "share of its points drawn where Σ bends, reweighted")


@dataclass(frozen=True)
class BodyPartData(ReconstructionData):
    """One part of one prepared body (`data.reconstruction.BodyPartData`): a reconstruction of mesh `body`."""

    category: str | None = setting("torsos", Maybe(TEXT), "heads | torsos | <arms|forearms|hands|thighs|shins|feet>"
                                                          "_<R|L>")
    body: int = setting(0, COUNT0, "which body (every part of a body is cut from the same mesh)")


@dataclass(frozen=True)
class ShapeSpaceData(TargetSamples):
    """Augmented meshes of one prepared category (`data.shape_space.ShapeSpaceData`)."""

    category: str = setting("hands", TEXT, "hands | heads | feet | torsos | arms | forearms")
    num_shapes: int = setting(96, COUNT, "training meshes 0..num_shapes-1 (one code each); the rest are held out")
    shapes_per_batch: int = setting(8, COUNT, "meshes per step (paper: 8)")
    points_per_shape: int = setting(4000, COUNT, "uniform samples of U per mesh for the current loss (paper: 4000)")
    surface_points_per_shape: int = setting(4000, COUNT, "samples on each augmented Σ for the surface loss")
    augment: bool = setting(True, SWITCH, "the §5.3 augmentation (false: the meshes as prepared)")
    rotation_deg: float = setting(PAPER_ROTATION_DEG, NON_NEGATIVE, "Euler angles ~ U[-r, r]° each")
    loop_scale: tuple = setting(PAPER_LOOP_SCALE, POSITIVE_RANGE, "each loop rescaled by U[lo, hi] along each of "
                                                                  "its two principal directions")
    shift: float = setting(PAPER_SHIFT, NON_NEGATIVE, "offset ~ U[-s, s]³")
    max_extent: float = setting(DEFAULT_MAX_EXTENT, POSITIVE, "keep the augmented mesh inside |x|∞ <= this "
                                                              "(clamps the shift)")
    num_workers: int = setting(0, COUNT0, "DataLoader workers running the augmentation (0: the main process)")
    interpolant_points: int = setting(0, COUNT0, "P > 0: per mesh, a random code/loop mixture and P points for its "
                                                 "Euclidean mass (0: off)")
    interpolant_start_step: int = setting(0, COUNT0, "the first step with interpolants (let the data terms form "
                                                     "the sheets first)")


@dataclass(frozen=True)
class PlanarData:
    """Figure 1's point pair and its samples (`data.planar.PlanarPairData`)."""

    start: tuple = setting((-0.4, 0.0), Coordinates(2), "a: |b − a| = 0.8, shorter than leaving U from both ends")
    end: tuple = setting((0.4, 0.0), Coordinates(2), "b")
    points_per_step: int = setting(4096, COUNT, "uniform samples of U = [lo, hi]² per step")
    domain: tuple = setting(DEFAULT_DOMAIN, INTERVAL, "U = [lo, hi]²")


# The settings class of each data option (conf/data/<option>.yaml).
DATA_SETTINGS = {"minimal": MinimalData, "reconstruction": ReconstructionData, "body_part": BodyPartData,
                 "shape_space": ShapeSpaceData, "planar": PlanarData}
# The settings class of each datamodule, by its `_target_`.
SETTINGS_OF_TARGET = {"deepcurrents.data.minimal.MinimalSurfaceData": MinimalData,
                      "deepcurrents.data.reconstruction.ReconstructionData": ReconstructionData,
                      "deepcurrents.data.reconstruction.BodyPartData": BodyPartData,
                      "deepcurrents.data.shape_space.ShapeSpaceData": ShapeSpaceData,
                      "deepcurrents.data.planar.PlanarPairData": PlanarData}
# The keys a data config holds beside its settings: the run's own values it interpolates (checked where they live).
INTERPOLATED_KEYS = ("boundary", "root", "seed", "num_loops")
