"""Fit an unseen mesh with a trained shape space: `python src/fit_shape.py ckpt=path/to/last.ckpt index=96`,
or any triangle mesh of the checkpoint's category: `python src/fit_shape.py ckpt=... mesh=path/to/scan.ply`.

The network is frozen and only a new identity code is optimised (`deepcurrents.code_fitting`); the fitted shape
is then meshed and compared with the mesh like a reconstruction. A prepared mesh (`index`) comes with its loops;
a file (`mesh`) of any vertex count and triangulation is checked (manifold, open, the category's loop count),
aligned to the category's mean training mesh (`deepcurrents.user_mesh`), its loops ordered and resampled for the
boundary encoders; its distances are also reported in the file's own units.

Options (key=value): index or mesh (one of them), units (mesh only: the factor from the file's units to the
category's source units, metres for Anny, e.g. 0.001 for millimetres; default: the mesh's area is matched to the
mean training mesh), steps (the run's eval.fit_steps), lr (the run's eval.fit_lr), init (where the code starts: mean or best_training; default the
run's eval.fit_init), starts (how many starts share the steps, the best going on; the run's eval.fit_starts), out (<ckpt dir>/../fit_<index or file name>), resolution (the
run's mesh.resolution), category (the mesh's category; default and only allowed value: the checkpoint's).
Writes mesh.ply, comparison.png, metrics.json (and for a file: aligned.ply, the aligned input).
"""

import sys
from pathlib import Path

from deepcurrents.cli import parse_key_values, run_script
from deepcurrents.config.evaluation import ShapeSpaceEval
from deepcurrents.config.mesh import MeshSettings
from deepcurrents.config.rules import POSITIVE, TEXT, Count
from deepcurrents.config.settings import argument_rules
from deepcurrents.errors import ConfigError

# steps, lr, init and starts: the fit settings of `eval:` under short names.
FIT_KEYS = {"steps": "fit_steps", "lr": "fit_lr", "init": "fit_init", "starts": "fit_starts"}
KEYS = {"ckpt": TEXT, "category": TEXT, "index": Count(0), "mesh": TEXT, "units": POSITIVE,
        **{k: argument_rules(ShapeSpaceEval)[v] for k, v in FIT_KEYS.items()}, "out": TEXT,
        **argument_rules(MeshSettings, "resolution")}
USAGE = "python src/fit_shape.py ckpt=path/to/last.ckpt (index=<held-out mesh> | mesh=path/to/mesh.ply) [steps=300]"
# Distances of metrics.json that are also given in the user's units for a mesh file.
LENGTH_METRICS = ("chamfer_target_to_recon", "chamfer_recon_to_target", "chamfer_symmetric", "boundary_error")


def fit_shape(argv: list[str]) -> dict:
    from deepcurrents.checkpoint import check_checkpoint_file

    args = parse_key_values(argv, KEYS, ("ckpt",), USAGE)
    if ("index" in args) == ("mesh" in args):
        raise ConfigError(f"give exactly one of index= and mesh=; usage: {USAGE}")
    if "units" in args and "mesh" not in args:
        raise ConfigError("units= applies to a mesh file (mesh=...), not to a prepared mesh")
    ckpt = check_checkpoint_file(args["ckpt"])  # before the imports of torch and the fitting
    import hydra
    import trimesh

    from deepcurrents.applications import eval_settings_of
    from deepcurrents.checkpoint import load_shape_space
    from deepcurrents.evaluation.shape_space import compare_item, fit_item
    from deepcurrents.user_mesh import prepare_user_mesh
    from deepcurrents.utils.atomic import export_mesh_atomic, write_metrics_json

    field, cfg = load_shape_space(ckpt, args.get("category"))
    dm = hydra.utils.instantiate(cfg.data, num_workers=0)
    evaluation = eval_settings_of(cfg).with_(**{v: args.get(k) for k, v in FIT_KEYS.items()})
    if "index" in args:
        index = args["index"]
        if index < field.num_shapes:
            raise ConfigError(f"index={index} is a training shape (0..{field.num_shapes - 1}) with its own code, not "
                              f"a held-out mesh: pick index >= {field.num_shapes}")
        if index >= len(dm.category):
            raise ConfigError(f"index={index} is out of range: {cfg.data.category} has {len(dm.category)} meshes")
        item, label, similarity = dm.category[index], str(index), None
    else:
        path = Path(args["mesh"])
        item, similarity, align_err = prepare_user_mesh(path, dm.category, field.num_shapes, args.get("units"))
        label = path.stem
        print(f"{path}: {len(item['vertices'])} vertices, {len(item['loops'])} loop(s); aligned to the mean "
              f"{cfg.data.category} mesh (scale {similarity.scale:.6g}, mean distance {align_err:.4f})")
    cond, history = fit_item(dm, field, item, evaluation)
    out = Path(args.get("out") or ckpt.parent.parent / f"fit_{label}")
    mesh = MeshSettings(resolution=MeshSettings.from_config(cfg.get("mesh"), resolution=args.get("resolution")).resolution)
    m, _ = compare_item(dm, field, item, cond, f"{'held out' if similarity is None else 'user mesh'}, code fitted in "
                        f"{len(history)} steps", out, title=f"{ckpt.name}", mesh=mesh, evaluation=evaluation)
    m.update(fit_loss_first=history[0], fit_loss_last=history[-1])
    if similarity is not None:
        m.update(alignment_error=align_err, alignment_scale=similarity.scale, source_mesh=str(path))
        m.update({f"{k}_user_units": m[k] / similarity.scale for k in LENGTH_METRICS})
        export_mesh_atomic(trimesh.Trimesh(item["vertices"].numpy(), item["faces"].numpy(), process=False),
                           out / "aligned.ply")
        write_metrics_json(out / "metrics.json", {"target": item["name"], **m})
    print(f"{ckpt}: {cfg.data.category} mesh {label} fitted in {len(history)} steps (loss {history[0]:.5f} -> "
          f"{history[-1]:.5f}) -> {out}")
    for k in ("chamfer_target_to_recon", "chamfer_recon_to_target", "fscore@0.01", "boundary_error"):
        extra = f" ({m[k + '_user_units']:.6g} in the file's units)" if f"{k}_user_units" in m else ""
        print(f"  {k}: {m[k]:.6g}{extra}")
    return m


if __name__ == "__main__":
    run_script(fit_shape, sys.argv[1:], __doc__)
