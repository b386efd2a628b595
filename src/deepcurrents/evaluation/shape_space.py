"""Evaluation of a trained shape space, shared by the end of training, `src/evaluate_shape_space.py`,
`src/fit_shape.py` and `src/interpolate.py`.

For a `ShapeSpaceData` datamodule, its field and the run's `eval:` settings (`config.evaluation.ShapeSpaceEval`):
- **training fidelity**: every shape of `eval.train_shapes` decoded from its code at its own loops and compared with
  its mesh (`deepcurrents.evaluation.reconstruction`'s metrics, and the decoded mesh's `fragments`), mean under
  the plain names and worst under ``worst/``;
- **generalisation**: every mesh of `eval.heldout_shapes` fitted by code optimisation (network frozen), mean under
  ``heldout/`` and worst under ``heldout_worst/``, beside its lookup baseline (the nearest training mesh moved
  onto its loops, `deepcurrents.shape_space_measures.lookup_baseline`) under ``heldout/lookup_…`` and the
  ratio ``heldout/fit_to_lookup`` of the two means (below 1: the fits beat every training mesh);
- **prior strength**: the first `eval.noisy_fits` held-out meshes fitted again from a copy with vertex noise
  (σ = `eval.noise_sigma`) and scored against the clean mesh, under ``noisy/`` with ``noisy/to_clean_fit`` (the
  noisy fit's distance over the clean fit's: near 1, the prior ignores the noise);
- for every pair (a, b) of `eval.code_usage_pairs`: **code usage** (`deepcurrents.shape_space_measures.code_usage`,
  at Γ_a and at Γ_b) and the **sharpness of interpolants** — the cells (code ½, Γ_a), (code a, Γ ½) and
  (code ½, Γ ½) of the a → b grid — beside the sharpness of the training shapes a and b themselves.

Summary keys: ``code_usage`` (mean over pairs), ``sharpness/train/<m>`` and ``sharpness/interp/<m>`` (means,
m = mass_to_mesh_area, mass_near_mesh_share, stray_area_share: the mesh's area outside its largest component),
``sharpness/interp_to_train`` = the interpolants'
mass_to_mesh_area over the training shapes' and ``sharpness/train_to_interp_near_share`` = the training shapes'
near-mesh share over the interpolants' (both 1: interpolants as sharp as the data; larger: fuzzier).
mass_to_mesh_area is below 1 while the jump of f across the sheet is still short of 4π·scale (early training).
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np
import torch

from deepcurrents.code_fitting import fit_condition
from deepcurrents.config.evaluation import ShapeSpaceEval
from deepcurrents.config.mesh import MeshSettings
from deepcurrents.data.shape_space import ShapeSpaceData, target_of
from deepcurrents.evaluation.reconstruction import compare_with_target, orient_like_current
from deepcurrents.geometry.biot_savart import loops_to_segments
from deepcurrents.geometry.loops import blend_loops
from deepcurrents.meshing import MeshingError, extract_surface, grid_spacing
from deepcurrents.models.shape_space import FixedCondition
from deepcurrents.shape_space_measures import code_usage, field_omega, fragments, lookup_baseline, sharpness
from deepcurrents.surface_rims import rim_metrics
from deepcurrents.utils.atomic import write_metrics_json
from deepcurrents.utils.modes import evaluates

log = logging.getLogger(__name__)

# Metrics whose worst value over shapes is the largest (distances, loose area); the rest are scores (worst = smallest).
DISTANCE_METRICS = ("chamfer_target_to_recon", "chamfer_recon_to_target", "chamfer_symmetric", "boundary_error",
                    "stray_area_share", "lookup_chamfer_target_to_recon", "loops_without_rim", "closed_pieces",
                    "closed_area_share", "to_clean_fit")
SCORE_METRICS = ("normal_consistency", "oriented_normal_consistency", "rim_coverage_min")
SHARPNESS_KEYS = ("mass_to_mesh_area", "mass_near_mesh_share", "stray_area_share")
# The interpolated cells measured per pair: (code ½, Γ_a), (code a, Γ ½), (code ½, Γ ½).
INTERPOLANT_CELLS = ("cell_code_half", "cell_boundary_half", "cell_both_half")
# Mesh settings a cell is decoded with when the caller gives none (the run's `mesh.*` are usually passed).
DEFAULT_CELL_RESOLUTION = 96
DEFAULT_SHAPE_MESH = MeshSettings(resolution=DEFAULT_CELL_RESOLUTION, mass_samples=0)
# The evaluation of a run that sets no `eval:`.
DEFAULT_EVAL = ShapeSpaceEval()


def fixed_shape(field, code: torch.Tensor, loops: list[torch.Tensor]):
    """The single-shape field of `code` (latent_dim,) at `loops` [(b_i, 3)]: (`FixedCondition` field, segments of
    the loops (S, 2, 3), the loops in the field's dtype)."""
    p = next(field.parameters())
    loops = [torch.as_tensor(lp).to(p) for lp in loops]
    with torch.no_grad():
        one = FixedCondition(field, field.condition(code.to(p)[None], [lp[None] for lp in loops]))
    return one, loops_to_segments(loops), loops


def decode_surface(field, code: torch.Tensor, loops: list[torch.Tensor], mesh_bounds, resolution: int,
                   prune_delta: float, trim_outside_boundary: bool = True, adaptive: bool = False,
                   level_blend_radius: float = DEFAULT_SHAPE_MESH.level_blend_radius):
    """Mesh the shape decoded from `code` (latent_dim,) at `loops` [(b_i, 3)].

    Returns (vertices (V, 3), faces (F, 3) oriented along −ω, the single-shape field, segments (S, 2, 3));
    an empty mesh (logged) if the current has no surface in the box.
    """
    one, seg, loops = fixed_shape(field, code, loops)
    try:
        surf = extract_surface(one, seg, resolution, tuple(mesh_bounds), prune_delta, trim_outside_boundary,
                               level_points=torch.cat(loops), adaptive=adaptive,
                               level_blend_radius=level_blend_radius)
    except MeshingError as e:
        log.warning("no surface: %s", e)
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), one, seg
    v = np.asarray(surf.mesh.vertices)
    return v, orient_like_current(one, seg, v, np.asarray(surf.mesh.faces)), one, seg


def decoded_rims(mesh: tuple, loops: list[torch.Tensor], mesh_bounds, resolution: int, adaptive: bool = False,
                 what: str = "a decoded shape") -> dict:
    """`rim_metrics` of a decoded mesh (vertices (V, 3), faces (F, 3)) at its loops [(b_i, 3)], meshed at
    `resolution` over `mesh_bounds`³: a rim on every loop, no closed piece (warnings logged)."""
    return rim_metrics(*mesh, [lp.detach().cpu().double().numpy() for lp in loops],
                       grid_spacing(tuple(mesh_bounds), resolution, adaptive), what)


def cell_sharpness(one, seg: torch.Tensor, mesh: tuple, domain, samples: int, radius: float) -> dict:
    """`sharpness` of one decoded shape (a single-shape field and its segments) against its mesh, and the
    mesh's `fragments`."""
    return {**sharpness(field_omega(one, seg), *mesh, domain=domain, radius=radius, n=samples), **fragments(*mesh)}


def _summarise(metrics: dict, shapes: list[dict], mean_prefix: str, worst_prefix: str) -> None:
    """Means of every numeric metric of `shapes` under mean_prefix, worst distances / scores under worst_prefix."""
    for k in shapes[0] if shapes else {}:
        vals = [m[k] for m in shapes if isinstance(m.get(k), (int, float)) and not isinstance(m.get(k), bool)]
        if not vals:
            continue
        metrics[mean_prefix + k] = float(np.mean(vals))
        if k in DISTANCE_METRICS or k.startswith("fscore") or k in SCORE_METRICS:
            worst = max(vals) if k in DISTANCE_METRICS else min(vals)
            metrics[worst_prefix + k] = float(worst)


def _mean(vals: list[float]) -> float:
    vals = [v for v in vals if math.isfinite(v)]
    return float(np.mean(vals)) if vals else math.nan


def shape_condition(dm: ShapeSpaceData, field, index: int) -> torch.Tensor:
    """The condition (1, C) of training shape `index` as prepared (its own code and loops)."""
    item = dm.items[index]
    p = next(field.parameters())
    batch = {"shape_index": torch.tensor([index], device=p.device),
             "loops": [item["vertices"][lp][None].to(p) for lp in item["loops"]]}
    with torch.no_grad():
        return field.encode_condition(batch)


def compare_item(dm: ShapeSpaceData, field, item: dict, condition: torch.Tensor, label: str, out_dir=None,
                 title: str = "", mesh: MeshSettings = DEFAULT_SHAPE_MESH, evaluation: ShapeSpaceEval = DEFAULT_EVAL
                 ) -> tuple[dict, tuple[np.ndarray, np.ndarray]]:
    """Mesh one shape (condition (1, C)) and compare it with mesh `item` (`compare_with_target`, with the
    `evaluation`'s sample count and τ): its metrics and the decoded mesh (vertices (V, 3), faces (F, 3))."""
    target = target_of(item, name=f"{dm.category_name}/{item['name']} ({label})")
    return compare_with_target(FixedCondition(field, condition), target, dm.mesh_bounds, evaluation.samples,
                               evaluation.fscore_tau, out_dir, title, mesh)


def _mesh_and_loops(item: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A prepared mesh item as float64 vertices (V, 3), faces (F, 3) and its loop vertices (n, 3), loops
    concatenated in order: a training entry of `lookup_baseline`."""
    v = item["vertices"].double().numpy()
    return v, item["faces"].numpy(), v[item["loop_vertices"].numpy()]


def fit_item(dm: ShapeSpaceData, field, item: dict, evaluation: ShapeSpaceEval = DEFAULT_EVAL):
    """(condition (1, C), loss history) of a mesh item (prepared, or `deepcurrents.user_mesh`'s with its
    ``encoder_loops``) fitted by code optimisation with the network frozen: `dm`'s samples, the `evaluation`'s
    fit settings (steps, learning rate, starts)."""
    return fit_condition(field, item, dict(dm.sample_kw), seed=dm.seed, **evaluation.fit_kw)


def noisy_item(item: dict, sigma: float, seed: int = 0) -> dict:
    """A copy of mesh `item` whose vertices off its loops carry N(0, σ²) noise (a noisy scan; the loops are the
    user's handle, given exactly), without its augmentation data, so that a fit samples the noisy mesh as given."""
    g = torch.Generator().manual_seed(seed)
    v = item["vertices"]
    noise = sigma * torch.randn(v.shape, generator=g, dtype=torch.float64).to(v.dtype)
    noise[torch.cat([lp.long() for lp in item["loops"]])] = 0
    return {"vertices": v + noise, "faces": item["faces"], "loops": item["loops"], "name": f"{item['name']} noisy"}


def fitted_measures(dm: ShapeSpaceData, field, fitted: dict, target: dict, label: str, out_dir=None,
                    title: str = "", mesh: MeshSettings = DEFAULT_SHAPE_MESH,
                    evaluation: ShapeSpaceEval = DEFAULT_EVAL) -> tuple[dict, tuple[np.ndarray, np.ndarray]]:
    """Mesh item `fitted` fitted by code optimisation (`fit_item`), compared with mesh item `target`: its metrics
    (with `fragments` and the fit's first and last loss) and the decoded mesh. `label` may name {steps}."""
    cond, history = fit_item(dm, field, fitted, evaluation)
    m, decoded = compare_item(dm, field, target, cond, label.format(steps=len(history)), out_dir, title, mesh,
                              evaluation)
    m.update(fragments(*decoded))
    m["fit_loss_first"], m["fit_loss_last"] = history[0], history[-1]
    return m, decoded


def noisy_fit(dm: ShapeSpaceData, field, i: int, evaluation: ShapeSpaceEval, out_dir=None, title: str = "",
              mesh: MeshSettings = DEFAULT_SHAPE_MESH) -> dict:
    """Held-out mesh i fitted from its noisy copy (`noisy_item`, σ = eval.noise_sigma) and scored against the
    clean mesh: the prior's strength (a space that merely reconstructs reproduces the noise)."""
    clean = dm.category[i]
    label = f"fitted to a copy with noise σ = {evaluation.noise_sigma:g}, scored against the clean mesh"
    return fitted_measures(dm, field, noisy_item(clean, evaluation.noise_sigma, dm.seed), clean, label, out_dir,
                           title, mesh, evaluation)[0]


@evaluates("field")
def evaluate_shape_space(dm: ShapeSpaceData, field, out_dir=None, title: str = "",
                         mesh: MeshSettings = DEFAULT_SHAPE_MESH, evaluation: ShapeSpaceEval = DEFAULT_EVAL) -> dict:
    """The measures of the module docstring.

    Writes <out_dir>/shape<i>/, heldout<i>/ and noisy<i>/ {mesh.ply, comparison.png, metrics.json} and summary.json;
    returns per-shape metrics as ``shape<i>/<name>`` and ``heldout<i>/<name>``, per pair as ``pair<a>-<b>/…``,
    plus the summary keys. `mesh.mass_samples` is unused (sharpness has its own count). `evaluation` is
    checked against `dm` here (`ShapeSpaceEval.checked`: "all" expanded, indices in range).
    """
    ev = evaluation.checked(dm)
    mesh_kw = {"resolution": mesh.resolution, "prune_delta": mesh.prune_delta,
               "trim_outside_boundary": mesh.trim_outside_boundary, "adaptive": mesh.adaptive,
               "level_blend_radius": mesh.level_blend_radius}
    sharp_n, radius = ev.sharpness_samples, ev.sharpness_radius
    domain = dm.sample_kw["domain"]
    metrics: dict = {}
    train, heldout, decoded = [], [], {}  # decoded: training shape i → its mesh (vertices, faces)
    for i in ev.train_shapes:
        sub = None if out_dir is None else Path(out_dir) / f"shape{i}"
        cond = shape_condition(dm, field, i)
        m, decoded[i] = compare_item(dm, field, dm.items[i], cond, f"code {i}", sub, title, mesh, ev)
        m.update(fragments(*decoded[i]))
        train.append(m)
        metrics.update({f"shape{i}/{k}": v for k, v in m.items() if k != "surface_warnings"})
    training = [_mesh_and_loops(it) for it in dm.items] if ev.heldout_shapes else []  # the lookup's table
    for i in ev.heldout_shapes:
        sub = None if out_dir is None else Path(out_dir) / f"heldout{i}"
        m, _ = fitted_measures(dm, field, dm.category[i], dm.category[i], "held out, code fitted in {steps} steps",
                               sub, title, mesh, ev)
        tv, tf, target_loops = _mesh_and_loops(dm.category[i])
        lookup = None
        if all(t[2].shape == target_loops.shape for t in training):
            lookup = lookup_baseline((tv, tf), target_loops, training, ev.samples)
            m["lookup_chamfer_target_to_recon"] = lookup["lookup_chamfer_target_to_recon"]
        else:  # loops that do not correspond vertex by vertex cannot be aligned: no baseline, the fit stands
            log.warning("held-out mesh %d: its loops do not correspond to the training meshes' vertex by vertex; "
                        "no lookup baseline", i)
        heldout.append(m)
        metrics.update({f"heldout{i}/{k}": v for k, v in m.items() if k != "surface_warnings"})
        if lookup is not None:
            metrics[f"heldout{i}/lookup_shape"] = lookup["lookup_shape"]  # an index: kept out of the means
    noisy = []
    for i, clean in zip(ev.heldout_shapes[:ev.noisy_fits], heldout):
        sub = None if out_dir is None else Path(out_dir) / f"noisy{i}"
        m = noisy_fit(dm, field, i, ev, sub, title, mesh)
        m["to_clean_fit"] = m["chamfer_target_to_recon"] / clean["chamfer_target_to_recon"]
        noisy.append(m)
        metrics.update({f"noisy{i}/{k}": v for k, v in m.items() if k != "surface_warnings"})
    metrics["surface_warnings"] = [line for m in train + heldout + noisy for line in m["surface_warnings"]]
    _summarise(metrics, train, "", "worst/")
    _summarise(metrics, heldout, "heldout/", "heldout_worst/")
    _summarise(metrics, noisy, "noisy/", "noisy_worst/")
    if metrics.get("heldout/lookup_chamfer_target_to_recon", 0) > 0:
        metrics["heldout/fit_to_lookup"] = (metrics["heldout/chamfer_target_to_recon"]
                                            / metrics["heldout/lookup_chamfer_target_to_recon"])
    usages, sharp = [], {(group, k): [] for group in ("train", "interp") for k in SHARPNESS_KEYS}
    for a, b in ev.code_usage_pairs:
        pm = _pair_measures(field, dm, a, b, decoded, mesh_kw, sharp_n, radius, domain)
        metrics["surface_warnings"] += pm.pop("surface_warnings")
        metrics.update({f"pair{a}-{b}/{k}": v for k, v in pm.items()})
        usages.append(pm["code_usage"])
        for k in SHARPNESS_KEYS:
            sharp["train", k] += [pm[f"train{j}/{k}"] for j in (a, b) if f"train{j}/{k}" in pm]
            sharp["interp", k] += [pm[f"{c}/{k}"] for c in INTERPOLANT_CELLS if f"{c}/{k}" in pm]
    if ev.code_usage_pairs:
        metrics["code_usage"] = _mean(usages)
    for (group, k), vals in sharp.items():
        if vals:
            metrics[f"sharpness/{group}/{k}"] = _mean(vals)
    if "sharpness/train/mass_to_mesh_area" in metrics and "sharpness/interp/mass_to_mesh_area" in metrics:
        metrics["sharpness/interp_to_train"] = (metrics["sharpness/interp/mass_to_mesh_area"]
                                                / metrics["sharpness/train/mass_to_mesh_area"])
    near = metrics.get("sharpness/interp/mass_near_mesh_share", 0)
    if near > 0 and "sharpness/train/mass_near_mesh_share" in metrics:
        metrics["sharpness/train_to_interp_near_share"] = (metrics["sharpness/train/mass_near_mesh_share"]
                                                           / near)
    if out_dir is not None:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        write_metrics_json(Path(out_dir) / "summary.json", metrics)
    return metrics


def _one_shape(field, dm, i: int):
    """(single-shape field, segments) of training shape i at its own loops."""
    item = dm.items[i]
    return FixedCondition(field, shape_condition(dm, field, i)), loops_to_segments(
        [item["vertices"][lp] for lp in item["loops"]])


def _pair_measures(field, dm, a: int, b: int, decoded: dict, mesh_kw: dict, sharp_n: int, radius: float,
                   domain) -> dict:
    """Code usage of shapes a, b and the sharpness of the training shapes and of three interpolated cells."""
    p = next(field.parameters())
    items = {j: dm.items[j] for j in (a, b)}
    loops = {j: [items[j]["vertices"][lp].to(p) for lp in items[j]["loops"]] for j in (a, b)}
    codes = {j: field.codes.weight.detach()[j] for j in (a, b)}
    bounds = dm.mesh_bounds
    out: dict = {"surface_warnings": []}
    own = {}
    for j in (a, b):
        if j in decoded:
            own[j] = decoded[j]
        else:
            v, f, _, _ = decode_surface(field, codes[j], loops[j], bounds, **mesh_kw)
            own[j] = (v, f)
        if sharp_n:
            one, seg = _one_shape(field, dm, j)
            s = cell_sharpness(one, seg, own[j], domain, sharp_n, radius)
            out.update({f"train{j}/{k}": s[k] for k in SHARPNESS_KEYS})
    data = {j: (items[j]["vertices"].numpy(), items[j]["faces"].numpy()) for j in (a, b)}
    ratios = []
    for g, other in ((a, b), (b, a)):  # at Γ_g: code g (its own shape) against the other code
        v, f, _, _ = decode_surface(field, codes[other], loops[g], bounds, **mesh_kw)
        u = code_usage(own[g], (v, f), data[g], data[other], seed=dm.seed)
        out.update({f"at{g}/{k}": val for k, val in u.items()})
        ratios.append(u["code_usage"])
    out["code_usage"] = _mean(ratios)
    if sharp_n:
        mid_code = 0.5 * (codes[a] + codes[b])
        mid_loops = blend_loops(loops[a], loops[b], 0.5)
        cells = dict(zip(INTERPOLANT_CELLS, ((mid_code, loops[a]), (codes[a], mid_loops), (mid_code, mid_loops))))
        for name, (code, lps) in cells.items():
            v, f, one, seg = decode_surface(field, code, lps, bounds, **mesh_kw)
            s = cell_sharpness(one, seg, (v, f), domain, sharp_n, radius)
            out.update({f"{name}/{k}": s[k] for k in ("mesh_area", "mass_area", "components", *SHARPNESS_KEYS)})
            rims = decoded_rims((v, f), lps, bounds, mesh_kw["resolution"], mesh_kw["adaptive"],
                                f"the interpolant {name} of shapes {a}, {b}")
            out["surface_warnings"] += rims.pop("surface_warnings")
            out.update({f"{name}/{k}": val for k, val in rims.items()})
    return out
