"""``python -m data_prep [hydra overrides]``: prepare every category of the configured source.

Config: ``conf/prep/prep.yaml`` (+ ``conf/prep/source/*.yaml``). A category whose manifest already has
this config's hash is skipped (a rerun is a no-op); each category is written atomically.
Exit status 2 with a one-line message naming the file and the problem on bad input.
"""

from __future__ import annotations

import json
import logging
import sys
import time
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from data_prep.errors import DataPrepError
from data_prep.pipeline import (
    FIT_HALF_EXTENT,
    MANIFEST,
    config_hash,
    is_up_to_date,
    prepare,
    remove_stale_temporaries,
    write_category,
)
from data_prep.settings import check_settings
from deepcurrents.cli import precheck_overrides, run_reporting_errors

log = logging.getLogger("data_prep")
CONFIG_DIR = str(Path(__file__).resolve().parent.parent / "conf" / "prep")


def _bar(total: int, desc: str, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, disable=not enabled, unit="mesh", leave=True, file=sys.stderr)


def category_configs(cfg: DictConfig) -> dict[str, dict]:
    """Per category: everything its output depends on (the no-op rerun key hashes this)."""
    src = OmegaConf.to_container(cfg.source, resolve=True)
    if src["name"] == "anny":
        from data_prep.sources.anny_source import category_names

        names = category_names(list(src["categories"]), str(src["side"]))
    else:
        names = list(src["categories"].keys())
    if cfg.categories is not None:
        unknown = [c for c in cfg.categories if c not in names]
        if unknown:
            raise DataPrepError(f"source {src['name']}", f"unknown categories {unknown}; it has {names}")
        names = [c for c in names if c in cfg.categories]
    common = {k: v for k, v in src.items() if k not in ("categories", "components")}
    if common.get("seam_cut") == "quads":
        del common["seam_cut"]  # the default, as before the option existed: outputs prepared then stay up to date
    common["fit_half_extent"] = FIT_HALF_EXTENT
    common["contact_sheet_meshes"] = int(cfg.contact_sheet_meshes)
    common["laplacian"] = str(cfg.laplacian)
    if src["name"] == "anny":
        from importlib.metadata import version

        common["anny_version"] = version("anny")
    else:
        from data_prep.sources.generic import fingerprint, list_meshes

        root = Path(src["root"])
        files = list_meshes(root, src["mesh_glob"])
        labels = Path(src["labels_file"])
        labels = labels if labels.is_absolute() else root / labels
        common["inputs"] = fingerprint(files[: src.get("max_meshes")] + ([labels] if labels.is_file() else []))
    out = {}
    for name in names:
        c = dict(common, category=name)
        if src["name"] != "anny":
            c["labels"] = [str(v) for v in src["categories"][name]]
            c["component"] = int(src.get("components", {}).get(name, 0))
        out[name] = c
    return out


def load_source(cfg: DictConfig, names: list[str]):
    """RawCategory objects of the requested categories."""
    src = cfg.source
    if src.name == "anny":
        from data_prep.sources.anny_source import load_anny

        t = time.time()
        logging.getLogger("anny").setLevel(logging.WARNING)  # its cache-building chatter
        log.info("anny: building the full-body model (the first build on a machine fills a cache, ~1 min)")
        with _bar(int(src.n_meshes), "anny: posing bodies", cfg.progress) as bar:
            raws = load_anny(
                categories=names,
                n_meshes=int(src.n_meshes),
                seed=int(src.seed),
                side=str(src.side),
                phenotype_ranges=OmegaConf.to_container(src.phenotypes),
                pose_scale=float(src.pose_scale),
                batch_size=int(src.batch_size),
                progress=bar.update,
                seam_cut=str(src.get("seam_cut", "quads")),
            )
        log.info("anny: %d bodies in %.1f s", int(src.n_meshes), time.time() - t)
        return raws
    if src.name in ("faust", "generic"):
        from data_prep.sources.generic import load_generic

        cats = OmegaConf.to_container(src.categories)
        return load_generic(
            folder=Path(src.root),
            mesh_glob=str(src.mesh_glob),
            labels_file=Path(src.labels_file),
            categories={k: cats[k] for k in names},
            components=OmegaConf.to_container(src.components),
            up=tuple(src.up),
            max_meshes=src.max_meshes,
        )
    raise DataPrepError(f"source {src.name}", "unknown source (anny, faust or generic)")


def run(cfg: DictConfig) -> dict[str, str]:
    """Prepare what is out of date. Returns {category: 'prepared' | 'up to date'}."""
    from omegaconf import OmegaConf

    missing = sorted(OmegaConf.missing_keys(cfg.source))
    if missing:
        raise DataPrepError(f"source={cfg.source.name}", f"needs {', '.join(missing)} (e.g. "
                            "python -m data_prep source=generic source.root=/my/meshes "
                            "'source.categories={hands: [2]}')")
    out_root = Path(cfg.out_dir)
    remove_stale_temporaries(out_root)
    configs = category_configs(cfg)
    hashes = {name: config_hash(c) for name, c in configs.items()}
    status = {}
    todo = []
    for name in configs:
        if not cfg.force and is_up_to_date(out_root / name, hashes[name]):
            log.info("%s: up to date (config hash %s), skipped", name, hashes[name])
            status[name] = "up to date"
        else:
            todo.append(name)
    for raw in load_source(cfg, todo) if todo else []:
        t = time.time()
        with _bar(len(raw.meshes), f"{raw.name}: weights", cfg.progress) as bar:
            cat = prepare(raw, progress=bar.update, laplacian=str(cfg.laplacian))
        manifest = {
            "source": cfg.source.name,
            "seed": int(cfg.source.seed) if "seed" in cfg.source else None,
            "config_hash": hashes[raw.name],
            "config": configs[raw.name],
            "labels": raw.labels,
            "component": raw.component,
            "source_info": raw.info,
        }
        path = write_category(cat, out_root, manifest, contact_sheet_meshes=int(cfg.contact_sheet_meshes))
        log.info(
            "%s: %d meshes, %d vertices, %d faces, loops %s, scale %.4g -> %s (%.1f s)",
            raw.name, len(cat.meshes), len(cat.source_vertex_index), len(cat.faces),
            [len(loop) for loop in cat.loops], cat.scale, path, time.time() - t,
        )
        status[raw.name] = "prepared"
    if cfg.get("seam_tables", False):
        write_body_seams(out_root, list(configs))
    return status


def write_body_seams(out_root: Path, categories: list[str]) -> None:
    """The seam table of every body, from the prepared categories (all cut from the same bodies)."""
    from data_prep.seam_table import write_seam_tables

    manifests = {c: json.loads((out_root / c / MANIFEST).read_text()) for c in categories}
    meshes = manifests[categories[0]]["meshes"]
    for c, m in manifests.items():
        if m["meshes"] != meshes:
            raise DataPrepError(str(out_root / c), f"holds meshes {m['meshes'][:3]}..., {categories[0]} holds "
                                f"{meshes[:3]}...: seam tables need every part cut from the same bodies")
    path = write_seam_tables(out_root, categories, meshes)
    log.info("seam tables of %d bodies -> %s", len(meshes), path)


def checked_run(cfg: DictConfig) -> dict[str, str]:
    """`run`, after the config's values are checked (`data_prep.settings`)."""
    check_settings(cfg)
    return run(cfg)


@hydra.main(config_path=CONFIG_DIR, config_name="prep", version_base="1.3")
def main(cfg: DictConfig) -> None:
    run_reporting_errors(checked_run, cfg)


if __name__ == "__main__":
    # a value Hydra cannot compose, or one the rules refuse: one line and exit status 2, before Hydra starts
    precheck_overrides(Path(CONFIG_DIR), "prep", sys.argv[1:], check_settings)
    main()
