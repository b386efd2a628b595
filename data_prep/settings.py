"""What each value of conf/prep may be (the defaults are the YAML's): checked when the config is composed, before
anything is read or written, with the framework's one rule vocabulary (`deepcurrents.config.rules`)."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from data_prep.errors import DataPrepError
from deepcurrents.config.rules import FINITE, NON_NEGATIVE, SWITCH, TEXT, Choice, Count, Rule

# Harmonic weights: the cotangent Laplacian (igl.cotmatrix) or the intrinsic Delaunay one (weights in [0, 1]).
LAPLACIANS = ("cotangent", "intrinsic_delaunay")
# Anny's bodies are cut at the bone-group borders in one of these ways (data_prep/README.md).
SEAM_CUTS = ("quads", "plane", "across", "mitre", "across_elbows")
SIDES = ("R", "L", "both")
# numpy's seeds are 32-bit.
MAX_SEED = 2**32 - 1


class _OptionalCount(Rule):
    """null (every mesh), or a positive count."""

    allowed = "a positive integer or null"

    def ok(self, v) -> bool:
        return v is None or Count(1).ok(v)


RULES: dict[str, Rule] = {
    "out_dir": TEXT, "force": SWITCH, "laplacian": Choice(LAPLACIANS), "contact_sheet_meshes": Count(1),
    "progress": SWITCH, "seam_tables": SWITCH,
    "source.n_meshes": Count(1), "source.seed": Count(0, MAX_SEED), "source.side": Choice(SIDES),
    "source.seam_cut": Choice(SEAM_CUTS), "source.pose_scale": NON_NEGATIVE, "source.batch_size": Count(1),
    "source.max_meshes": _OptionalCount(), "source.mesh_glob": TEXT, "source.labels_file": TEXT,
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
