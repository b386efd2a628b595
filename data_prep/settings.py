"""What each value of conf/prep may be (the defaults are the YAML's): checked when the config is composed, before
anything is read or written, with the framework's one rule vocabulary (`deepcurrents.config.rules`)."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from data_prep.errors import DataPrepError
from deepcurrents.config.rules import FINITE, NON_NEGATIVE, SWITCH, TEXT, Choice, Count, Maybe, Rule
from deepcurrents.config.run import MAX_SEED

# The names conf/prep chooses among, apart from the modules that implement them (checking a config imports no
# igl or torch); each implementing module reads its names from here.
# laplacian: harmonic weights from the cotangent Laplacian (igl.cotmatrix) or the intrinsic Delaunay one
# (weights in [0, 1]) (`data_prep.harmonic`).
LAPLACIANS = ("cotangent", "intrinsic_delaunay")
# source.seam_cut: Anny's bodies cut at the bone-group borders on its quads, or as `anny_source.BONE_CUTS` says.
SEAM_CUTS = ("quads", "plane", "across", "mitre", "across_elbows")
# source.side: which limb of each sided part, or both (a whole body, for stitching) (`anny_source.SIDE_LETTERS`).
SIDES = ("R", "L", "both")


RULES: dict[str, Rule] = {
    "out_dir": TEXT, "force": SWITCH, "laplacian": Choice(LAPLACIANS), "contact_sheet_meshes": Count(1),
    "progress": SWITCH, "seam_tables": SWITCH,
    "source.n_meshes": Count(1), "source.seed": Count(0, MAX_SEED), "source.side": Choice(SIDES),
    "source.seam_cut": Choice(SEAM_CUTS), "source.pose_scale": NON_NEGATIVE, "source.batch_size": Count(1),
    "source.max_meshes": Maybe(Count(1)), "source.mesh_glob": TEXT, "source.labels_file": TEXT,
    "source.root": TEXT,
}


def check_settings(cfg: DictConfig) -> None:
    """Refuse the first value of `RULES` a config breaks, and an out_dir that is a file (`DataPrepError`)."""
    for key, rule in RULES.items():
        parent, _, leaf = key.rpartition(".")
        node = OmegaConf.select(cfg, parent) if parent else cfg
        if node is None or leaf not in node or OmegaConf.is_missing(node, leaf):
            continue  # another source's key, or a ??? that `run` names with an example
        value = node[leaf]
        if not rule.ok(value):
            raise DataPrepError(f"{key}={value!r}", f"must be {rule.allowed}")
    up = OmegaConf.select(cfg, "source.up", default=None)
    if up is not None and not (len(up) == 3 and all(FINITE.ok(x) for x in up)):
        raise DataPrepError(f"source.up={list(up)}", "must be three finite numbers x, y, z")
    out = Path(str(cfg.out_dir))
    if out.exists() and not out.is_dir():
        raise DataPrepError(f"out_dir={out}", "is a file; give a folder (each category goes to <out_dir>/<category>/)")
