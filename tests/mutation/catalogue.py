"""Seeded bugs in the core, each a one-place edit of the source: what the test suite must catch.

A mutant is an exact snippet of a source file (it must occur there exactly once) and its replacement. `first`
names the test files most likely to kill it; the runner runs those first, then the rest of the suite, and stops
at the first failure, so a mutant's verdict is the whole suite's while a killed one costs seconds.

Run them with `make mutants` (`tests/mutation/run.py`); `tests/test_mutation_catalogue.py` keeps every snippet
applicable to the tree as it changes.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Mutant:
    """One seeded bug: replace `old` (exactly once in `path`) by `new`."""

    id: str
    path: str
    old: str
    new: str
    what: str
    first: tuple[str, ...] = ()


BS = "src/deepcurrents/geometry/biot_savart.py"
CURRENT = "src/deepcurrents/current.py"
METRIC = "src/deepcurrents/riemannian_metric.py"
OBJ = "src/deepcurrents/objectives.py"
MESHING = "src/deepcurrents/meshing.py"
FAST = "src/deepcurrents/fast_current.py"
GRID = "src/deepcurrents/models/grid.py"
ENCODER = "src/deepcurrents/models/boundary_encoder.py"
AUG = "src/deepcurrents/data/augmentation.py"
ROTATIONS = "src/deepcurrents/geometry/rotations.py"
CKPT = "src/deepcurrents/checkpoint.py"
SAFETY = "src/deepcurrents/systems/safety.py"
ATOMIC = "src/deepcurrents/utils/atomic.py"
CLIP = "src/deepcurrents/geometry/clip.py"
IMPORTANCE = "src/deepcurrents/data/importance.py"
RECON_EVAL = "src/deepcurrents/evaluation/reconstruction.py"

MUTANTS: tuple[Mutant, ...] = (
    # α_Γ (eq. 15) and the factor between mass and area
    Mutant("alpha-sign", BS, "return -torch.stack([(k * ci).sum(-1) for ci in c], dim=-1)",
           "return torch.stack([(k * ci).sum(-1) for ci in c], dim=-1)",
           "α of the fused (default) form with the wrong sign", ("tests/test_biot_savart.py",)),
    Mutant("alpha-reference-sign", BS, "coeff = (t * (r1_hat - r0_hat)).sum(-1, keepdim=True)",
           "coeff = (t * (r0_hat - r1_hat)).sum(-1, keepdim=True)",
           "α of the reference form with the wrong sign", ("tests/test_biot_savart.py",)),
    Mutant("alpha-scale", BS, "return scale * torch.cat(out, dim=-2)", "return 2 * scale * torch.cat(out, dim=-2)",
           "α twice the paper's 1e-3 scale", ("tests/test_biot_savart.py",)),
    Mutant("alpha-near-curve", BS, "n01_plus_dot = torch.where(dot < 0, c2 / (n01 - dot).clamp_min(_EPS), n01 + dot)",
           "n01_plus_dot = n01 + dot",
           "the fused form without its cancellation-free branch beside a segment (fp32 accuracy near Γ)",
           ("tests/test_biot_savart.py",)),
    Mutant("mass-to-area", CURRENT, "return domain_volume * mean_density / (4 * math.pi * scale)",
           "return domain_volume * mean_density / (2 * math.pi * scale)",
           "area from mass with 2π instead of the solid angle's jump 4π", ("tests/test_minimal_disk.py",)),
    Mutant("euclidean-weights", CURRENT, "        density = omega.norm(dim=-1)\n        w = (batch or {})"
           ".get(\"metric_weights\")\n        return density if w is None else w.to(density) * density",
           "        density = omega.norm(dim=-1)\n        return density",
           "the Euclidean mass ignores the importance weights", ("tests/test_time_to_quality.py",)),
    # the mass norm's data-dependent metric (eqs. 22, 23)
    Mutant("metric-projection", CURRENT, "return omega - (omega * n).sum(-1, keepdim=True) * n",
           "return omega + (omega * n).sum(-1, keepdim=True) * n",
           "B_x adds the normal component instead of removing it", ("tests/test_reconstruction.py",)),
    Mutant("metric-border", METRIC, "    n[on_boundary] = 0.0\n", "",
           "no Euclidean fallback where the closest point lies on Γ", ("tests/test_reconstruction.py",)),
    Mutant("boundary-sigma", METRIC, "return torch.exp(-(d * d) / (2 * sigma * sigma))",
           "return torch.exp(-(d * d) / (sigma * sigma))", "eq. 23's Gaussian without its factor 2",
           ("tests/test_reconstruction.py",)),
    Mutant("metric-weights", METRIC, "        density = omega.norm(dim=-1)\n        w = batch.get(\"metric_weights\")\n"
           "        return density if w is None else w.to(density) * density",
           "        density = omega.norm(dim=-1)\n        return density",
           "the anisotropic mass ignores the boundary weights", ("tests/test_reconstruction.py",)),
    # the surface loss (eq. 24)
    Mutant("hinge-orientation", OBJ, "gap = margin - f[..., :m] + f[..., m:]", "gap = margin + f[..., :m] - f[..., m:]",
           "the dense hinge asks f to rise along n", ("tests/test_reconstruction.py",)),
    Mutant("hinge-clamp", OBJ, "    if not screen:\n        return torch.relu(gap)",
           "    if not screen:\n        return gap", "the dense hinge without its ⁺", ("tests/test_reconstruction.py",)),
    Mutant("hinge-active-orientation", OBJ, "hinge = torch.relu(margin - f[:, 0] + f[:, 1])",
           "hinge = torch.relu(margin + f[:, 0] - f[:, 1])", "the screened hinge with the wrong orientation",
           ("tests/test_reconstruction.py",)),
    # the code prior
    Mutant("code-prior-skipped", OBJ, "if self.code_penalty and \"codes\" not in batch:",
           "if self.code_penalty and \"codes\" in batch:", "the code prior never applied in training",
           ("tests/test_shape_space_training.py",)),
    Mutant("code-prior-mean", OBJ, "field.codes(batch[\"shape_index\"]).pow(2).sum(-1).mean()",
           "field.codes(batch[\"shape_index\"]).pow(2).mean()", "the code prior as the mean square of entries",
           ("tests/test_shape_space_training.py",)),
    # ∇f without autograd (the default training path)
    Mutant("fast-grad-sign", FAST, "dp.addcmul_(g_k, sin_p, value=-1)", "dp.addcmul_(g_k, sin_p, value=1)",
           "∇f of the RFF field with d cos = +sin", ("tests/test_fast_current.py",)),
    Mutant("fast-grad-backward", FAST, "return ddp * cos_p, (ddp * sin_p).neg_()", "return ddp * cos_p, (ddp * sin_p)",
           "the parameter gradient through ∇f with the wrong sign of one half", ("tests/test_fast_current.py",)),
    Mutant("grid-jacobian", GRID, "dfac = (2 * c - 1) * (ds * (self.res.to(x.dtype).view(-1, 1) / span))",
           "dfac = (2 * c - 1) * (ds * (self.res.to(x.dtype).view(-1, 1) / (2 * span)))",
           "the grid's ∂w/∂x at half its value", ("tests/test_grid_encoding.py",)),
    # meshing: the level rule, trimming at Γ, pruning
    Mutant("level-rule", MESHING, "at = segments[:, 0] if level_points is None else level_points.to(device, dtype)",
           "at = segments[:, 0]", "the level always mean f over Γ, whatever mesh.level says",
           ("tests/test_level_rule.py",)),
    Mutant("level-surface-samples", RECON_EVAL, "    if mesh.level == \"surface\":",
           "    if mesh.level == \"boundary\":", "mesh.level=surface and =boundary swapped",
           ("tests/test_level_rule.py",)),
    Mutant("trim-side", MESHING, "inward = torch.linalg.cross(t, normals, dim=-1)",
           "inward = torch.linalg.cross(normals, t, dim=-1)", "trimming keeps the rim outside Γ and cuts the inside",
           ("tests/test_trim.py",)),
    Mutant("trim-touch", MESHING, "out[marked & (closest[piece] > touch)] = radius",
           "out[marked & (closest[piece] < touch)] = radius",
           "trimming spares the rims that touch Γ and cuts the patches beside it", ("tests/test_trim.py",)),
    Mutant("prune-delta", MESHING, "verts, faces, (omega_np,) = cut(verts, faces, omega_np - prune_delta, omega_np)",
           "verts, faces, (omega_np,) = cut(verts, faces, prune_delta - omega_np, omega_np)",
           "pruning keeps |ω| < δ instead of |ω| ≥ δ", ("tests/test_minimal_disk.py",)),
    Mutant("faint-threshold", MESHING, "threshold = relative * float(np.median(omega_norm[used]))",
           "threshold = relative * float(np.max(omega_norm[used]))",
           "the relative prune measured against the strongest vertex", ("tests/test_trim.py",)),
    Mutant("clip-interpolation", CLIP, "t = g[i] / (g[i] - g[j])", "t = np.full(len(i), 0.5)",
           "cuts at the edges' midpoints instead of at g = 0", ("tests/test_clip.py",)),
    # shape spaces: the boundary encoder, augmentation, importance sampling
    Mutant("encoder-padding", ENCODER, "padding_mode=\"circular\"", "padding_mode=\"zeros\"",
           "the boundary encoder's convolutions not circular", ("tests/test_shape_space.py",)),
    Mutant("skinning-weights", AUG, "v = v + harmonic_weights.to(torch.float64) @ d",
           "v = v + harmonic_weights.to(torch.float64).flip(1) @ d",
           "loop displacements carried by another boundary vertex's skinning weights", ("tests/test_shape_space.py",)),
    Mutant("augment-clamp", AUG, "t = torch.minimum(torch.maximum(params.shift, -max_extent - lo), max_extent - hi)",
           "t = params.shift", "the augmentation's shift may leave the box", ("tests/test_shape_space.py",)),
    Mutant("augment-rotation-order", ROTATIONS, "return rz @ ry @ rx", "return rx @ ry @ rz",
           "Euler angles composed in the other order", ("tests/test_shape_space.py",)),
    Mutant("importance-weights", IMPORTANCE, "near = 1.0 / ((1.0 - beta) + beta * self.volume_ratio)",
           "near = 1.0 / (beta * self.volume_ratio)", "near-surface samples' weights no longer unbiased",
           ("tests/test_time_to_quality.py",)),
    # safety: checkpoints and atomic writes
    Mutant("ckpt-foreign-module", CKPT,
           "return callable(obj) and str(getattr(obj, \"__module__\", \"\")).startswith(ALLOWED_TARGET_PREFIXES)",
           "return callable(obj)", "a target reached through a project module (deepcurrents.x.os.system) allowed",
           ("tests/test_validation.py", "tests/test_reliability.py")),
    Mutant("ckpt-weights-only", CKPT, "ckpt = torch.load(path, map_location=\"cpu\", weights_only=True)",
           "ckpt = torch.load(path, map_location=\"cpu\", weights_only=False)",
           "checkpoints unpickled with arbitrary objects", ("tests/test_reliability.py",)),
    Mutant("ckpt-resume-identity", CKPT, "RESUME_IDENTITY_KEYS = (\"boundary\", ", "RESUME_IDENTITY_KEYS = (",
           "a resume onto another boundary allowed", ("tests/test_validation.py",)),
    Mutant("atomic-checkpoint", SAFETY, "        tmp = path.with_name(path.name + \".tmp\")\n",
           "        tmp = path\n", "checkpoints written in place, not through a renamed temporary file",
           ("tests/test_reliability.py",)),
    Mutant("atomic-cleanup", ATOMIC, "    finally:\n        tmp.unlink(missing_ok=True)",
           "    except BaseException:\n        raise", "a failed write leaves its partial file behind",
           ("tests/test_cli_properties.py", "tests/test_reliability.py")),
    Mutant("nonfinite-guard", SAFETY, "if self.consecutive >= self.max_consecutive:",
           "if self.consecutive > self.max_consecutive:", "a diverged run stopped one step late",
           ("tests/test_reliability.py",)),
)
