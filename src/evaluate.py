"""Evaluate a trained current from its checkpoint alone: `python src/evaluate.py ckpt=path/to/last.ckpt`.

The run config saved in the checkpoint rebuilds the network and the datamodule; the application's evaluator
(`deepcurrents.evaluation`) meshes the current and compares it with what its data knows (the target mesh for
reconstruction, the exact surface for minimal surfaces). Options (key=value): out (default: <ckpt dir>/../eval_<ckpt stem>),
resolution, prune_delta, trim_outside_boundary, mass_samples, adaptive, level (default: the run's `mesh` settings;
adaptive=true meshes at full resolution only near the level set, e.g. resolution=256 adaptive=true; level=surface
takes the level s as the mean of f over the target's area samples instead of over Γ, where there is a target;
prune_relative=ρ also drops each piece of the level set whose median |ω| is below ρ × the whole's, reconstructions
only).
"""

import sys
from pathlib import Path

from deepcurrents.cli import parse_key_values, run_script
from deepcurrents.config.mesh import MeshSettings
from deepcurrents.config.rules import TEXT
from deepcurrents.config.settings import argument_rules

KEYS = {"ckpt": TEXT, "out": TEXT, **argument_rules(MeshSettings)}


def parse(argv: list[str]) -> dict:
    return parse_key_values(argv, KEYS, ("ckpt",), "python src/evaluate.py ckpt=path/to/last.ckpt [out=...] [resolution=...]")


def evaluate(argv: list[str]) -> dict:
    from deepcurrents.checkpoint import check_checkpoint_file

    args = parse(argv)
    ckpt = check_checkpoint_file(args["ckpt"])  # before the imports of torch and the evaluators
    import hydra

    from deepcurrents.applications import of_config
    from deepcurrents.checkpoint import load_field
    from deepcurrents.evaluation import evaluate_run

    field, cfg = load_field(ckpt)
    app = of_config(cfg)
    application = app.name if app else f"an application with datamodule {cfg.data.get('_target_', '?')}"
    given = {k: args[k] for k in MeshSettings.__dataclass_fields__ if k in args}
    mesh = MeshSettings.from_config(cfg.get("mesh"), **given)
    out = Path(args.get("out") or ckpt.parent.parent / f"eval_{ckpt.stem}")
    print(f"{ckpt}: a checkpoint of a {application} run ({cfg.get('task_name', '?')}); evaluating into {out}")
    datamodule = hydra.utils.instantiate(cfg.data)
    metrics = evaluate_run(datamodule, field, out, title=f"{ckpt.name}", mesh=mesh, evaluation=cfg.get("eval"))
    for k, v in metrics.items():
        print(f"  {k}: {v:.6g}" if isinstance(v, float) else f"  {k}: {v}")
    return metrics


if __name__ == "__main__":
    run_script(evaluate, sys.argv[1:], __doc__)
