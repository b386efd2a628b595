"""Measure a trained shape space: `python src/evaluate_shape_space.py ckpt=path/to/last.ckpt`.

Training fidelity (every training shape decoded from its code: mean and worst Chamfer), generalisation
(held-out meshes fitted by code optimisation with the network frozen: mean and worst, beside the nearest
training mesh moved onto their loops), code usage and the sharpness of interpolants against that of the
training shapes (`deepcurrents.evaluation.shape_space`). The config comes from the checkpoint; the options
override its eval.* settings for this evaluation only.

Options (key=value): shapes (training shapes to decode: all, or e.g. 0,3; default all), heldout (held-out
meshes to fit: all, none, or e.g. 8,9; default: the run's eval.heldout_shapes), pairs (code-usage pairs, e.g.
0:3,1:5, or none; default: the run's), fit_steps (the run's), fit_init (where each fitted code starts: mean or
best_training; the run's), fit_starts (starts of each fit within its steps; the run's), noisy_fits (the first this
many held-out meshes fitted again from a copy with vertex noise of std noise_sigma and scored against the clean
mesh: the prior's strength; the run's), fit_points (points per fitting step for the current loss and for the surface loss
each: the run's data.points_per_shape and data.surface_points_per_shape; set it to compare runs trained on
other batch compositions with the same fits), sharpness_samples (the run's; 0 skips sharpness), resolution
(the run's mesh.resolution), level (the run's mesh.level: boundary, the paper's mean of f over Γ, or surface,
the mean over the target's area samples; it applies to training and held-out shapes, which have a target,
while interpolated cells always use Γ), out (<ckpt_dir>/../shape_space_eval). Writes per-shape folders and
summary.json.
"""

import sys
from pathlib import Path

from deepcurrents.cli import parse_key_values, run_script
from deepcurrents.config.evaluation import ShapeSpaceEval
from deepcurrents.config.mesh import MeshSettings
from deepcurrents.config.rules import TEXT, Count
from deepcurrents.config.settings import argument_rules
from deepcurrents.errors import ConfigError

# The run's eval.* settings an option of the same name overrides.
EVAL_KEYS = ("fit_steps", "fit_init", "fit_starts", "noisy_fits", "noise_sigma", "sharpness_samples")
KEYS = {"ckpt": TEXT, "shapes": TEXT, "heldout": TEXT, "pairs": TEXT,
        **argument_rules(ShapeSpaceEval, *EVAL_KEYS), "fit_points": Count(1),
        **argument_rules(MeshSettings, "resolution", "level"), "out": TEXT}
USAGE = "python src/evaluate_shape_space.py ckpt=path/to/last.ckpt [shapes=all heldout=8,9 pairs=0:3]"
# The summary lines printed at the end (all keys are in summary.json).
HEADLINE = ("chamfer_target_to_recon", "worst/chamfer_target_to_recon", "heldout/chamfer_target_to_recon",
            "heldout_worst/chamfer_target_to_recon", "heldout/lookup_chamfer_target_to_recon",
            "heldout/fit_to_lookup", "noisy/chamfer_target_to_recon", "noisy/to_clean_fit", "code_usage", "sharpness/train/mass_near_mesh_share",
            "sharpness/interp/mass_near_mesh_share", "sharpness/train/mass_to_mesh_area",
            "sharpness/interp/mass_to_mesh_area", "sharpness/interp_to_train", "sharpness/train/stray_area_share",
            "sharpness/interp/stray_area_share", "boundary_error")


def _indices(key: str, text: str):
    """'all', 'none' or comma-separated non-negative integers."""
    if text in ("all", "none"):
        return "all" if text == "all" else []
    try:
        vals = [int(t) for t in text.split(",")]
    except ValueError:
        vals = None
    if not vals or min(vals) < 0:
        raise ConfigError(f"{key}={text!r}: must be all, none or comma-separated mesh indices (e.g. 0,3)")
    return vals


def _pairs(text: str) -> list[list[int]]:
    """'none' or comma-separated a:b pairs of training shapes."""
    if text == "none":
        return []
    out = []
    for part in text.split(","):
        a, sep, b = part.partition(":")
        if not sep or not a.strip().isdigit() or not b.strip().isdigit():
            raise ConfigError(f"pairs={text!r}: must be none or pairs of training shapes a:b, comma-separated "
                              "(e.g. 0:3,1:5)")
        out.append([int(a), int(b)])
    return out


def evaluate_shape_space(argv: list[str]) -> dict:
    from deepcurrents.checkpoint import check_checkpoint_file

    args = parse_key_values(argv, KEYS, ("ckpt",), USAGE)
    ckpt = check_checkpoint_file(args["ckpt"])  # before the imports of torch and the evaluation
    import hydra

    from deepcurrents.applications import eval_settings_of
    from deepcurrents.checkpoint import load_shape_space
    from deepcurrents.evaluation.shape_space import evaluate_shape_space as evaluate_space

    field, cfg = load_shape_space(ckpt)
    changes = {"train_shapes": _indices("shapes", args.get("shapes", "all"))}
    if "heldout" in args:
        changes["heldout_shapes"] = _indices("heldout", args["heldout"])
    if "pairs" in args:
        changes["code_usage_pairs"] = _pairs(args["pairs"])
    changes.update({k: args[k] for k in EVAL_KEYS if k in args})
    over = {"num_workers": 0}
    if "fit_points" in args:  # the fit samples as the training stream does (data.sample_kw), so set both counts
        over["points_per_shape"] = over["surface_points_per_shape"] = args["fit_points"]
    dm = hydra.utils.instantiate(cfg.data, **over)
    evaluation = eval_settings_of(cfg).with_(**changes).checked(dm)
    mesh = MeshSettings.from_config(cfg.get("mesh"), resolution=args.get("resolution"),
                                    level=args.get("level"))
    resolution = mesh.resolution
    out = Path(args.get("out") or ckpt.parent.parent / "shape_space_eval")
    print(f"{ckpt}: {cfg.data.category}, {len(evaluation.train_shapes)} training shapes, "
          f"{len(evaluation.heldout_shapes)} held-out, pairs {[list(p) for p in evaluation.code_usage_pairs]}, "
          f"resolution {resolution}, level {mesh.level} -> {out}")
    metrics = evaluate_space(dm, field, out, title=ckpt.name, mesh=mesh.with_(adaptive=False), evaluation=evaluation)
    for k in HEADLINE:
        if k in metrics:
            print(f"  {k}: {metrics[k]:.6g}")
    for line in metrics.get("surface_warnings", []):  # a decoded shape without a rim on a loop, or closed
        print(f"  warning: {line}")
    return metrics


if __name__ == "__main__":
    run_script(evaluate_shape_space, sys.argv[1:], __doc__)
