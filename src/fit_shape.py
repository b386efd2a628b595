"""Fit an unseen mesh with a trained shape space: `python src/fit_shape.py ckpt=path/to/last.ckpt index=96`.

The network is frozen and only a new identity code is optimised (`deepcurrents.code_fitting`) against prepared
mesh `index` of the checkpoint's category (its boundary loops are given); the fitted shape is then meshed and
compared with the mesh like a reconstruction. Options (key=value): index (required), steps (300), lr (1e-2),
out (<ckpt dir>/../fit_<index>), resolution (the run's mesh.resolution), category (the mesh's category;
default and only allowed value: the checkpoint's).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the package lives beside this script

from deepcurrents.cli import parse_key_values, run_script
from deepcurrents.errors import ConfigError

KEYS = {"ckpt": "text", "category": "text", "index": "index", "steps": "count", "lr": "rate", "out": "text",
        "resolution": "resolution"}


def fit_shape(argv: list[str]) -> dict:
    import hydra

    from deepcurrents.checkpoint import load_shape_space

    args = parse_key_values(argv, KEYS, ("ckpt", "index"),
                            "python src/fit_shape.py ckpt=path/to/last.ckpt index=<held-out mesh> [steps=300]")
    ckpt, index = Path(args["ckpt"]), args["index"]
    field, cfg = load_shape_space(ckpt, args.get("category"))
    if index < field.num_shapes:
        raise ConfigError(f"index={index} is a training shape (0..{field.num_shapes - 1}) with its own code, not a "
                          f"held-out mesh: pick index >= {field.num_shapes}")
    dm = hydra.utils.instantiate(cfg.data, heldout_shapes=[index], num_workers=0)
    cond, history = dm.fit_heldout(field, index, args.get("steps", dm.fit_steps), args.get("lr", dm.fit_lr))
    out = Path(args.get("out") or ckpt.parent.parent / f"fit_{index}")
    resolution = int(args.get("resolution", (cfg.get("mesh") or {}).get("resolution", 128)))
    m = dm.compare(field, dm.category[index], cond, f"held out, code fitted in {len(history)} steps", out,
                   title=f"{ckpt.name}", resolution=resolution)
    m.update(fit_loss_first=history[0], fit_loss_last=history[-1])
    print(f"{ckpt}: {cfg.data.category} mesh {index} fitted in {len(history)} steps (loss {history[0]:.5f} -> "
          f"{history[-1]:.5f}) -> {out}")
    for k in ("chamfer_target_to_recon", "chamfer_recon_to_target", "fscore@0.01", "boundary_error"):
        print(f"  {k}: {m[k]:.6g}")
    return m


if __name__ == "__main__":
    run_script(fit_shape, sys.argv[1:], __doc__)
