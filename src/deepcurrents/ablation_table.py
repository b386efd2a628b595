"""The table and picture grid of a reconstruction multirun (e.g. the §5.4 ablation, sweeps/ablation_recon.yaml):
one row per job folder, named by the overrides that set it apart, with its status and metrics."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from deepcurrents.errors import ConfigError
from deepcurrents.results import override_lines
from deepcurrents.utils.atomic import atomic_path, save_figure_atomic, write_text_atomic

# Columns of the table, in order (the metrics SurfaceExport writes for reconstruction).
COLUMNS = ("chamfer_target_to_recon", "chamfer_recon_to_target", "chamfer_symmetric", "normal_consistency",
           "oriented_normal_consistency", "fscore@0.01", "boundary_error", "mesh_area_rel_error")


def collect(root: Path) -> list[dict]:
    """One row per job folder <root>/<n>/: its overrides that differ between jobs, status, metrics, picture."""
    rows = []
    jobs = sorted((p for p in root.iterdir() if p.is_dir() and p.name.isdigit()), key=lambda p: int(p.name))
    overrides = {job: override_lines(job) for job in jobs}
    shared = set.intersection(*(set(o) for o in overrides.values())) if len(jobs) > 1 else set()
    for job in jobs:
        m = job / "surface" / "metrics.json"
        name = " ".join(o for o in overrides[job] if o not in shared) or job.name  # what this job changes
        row = {"job": job.name, "run": name, "status": "ok" if m.is_file() else "no metrics"}
        if m.is_file():
            try:
                metrics = json.loads(m.read_text())
            except (json.JSONDecodeError, UnicodeDecodeError):
                row["status"] = "metrics.json unreadable"  # shown as such in the table, not a crash
            else:
                row.update({k: metrics.get(k) for k in COLUMNS})
        row["png"] = str(job / "surface" / "comparison.png")
        rows.append(row)
    return rows


def write(root: Path, rows: list[dict]) -> list[Path]:
    """ablation.csv, ablation.md and ablation.png (each job's comparison.png, one per row) under root."""
    fields = ["job", "run", "status", *COLUMNS]
    with atomic_path(root / "ablation.csv") as tmp, open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    fmt = lambda v: "" if v is None else (f"{v:.5f}" if isinstance(v, float) else str(v))
    lines = ["| " + " | ".join(fields) + " |", "|" + "---|" * len(fields)]
    lines += ["| " + " | ".join(fmt(r.get(k)) for k in fields) + " |" for r in rows]
    write_text_atomic(root / "ablation.md", "\n".join(lines) + "\n")
    pngs = [(r["run"], Path(r["png"])) for r in rows if Path(r["png"]).is_file()]
    if pngs:
        fig, axes = plt.subplots(len(pngs), 1, figsize=(12, 8 * len(pngs)), squeeze=False)
        for ax, (name, png) in zip(axes[:, 0], pngs):
            ax.imshow(plt.imread(png))
            ax.set_title(name, fontsize=12)
            ax.set_axis_off()
        fig.tight_layout()
        save_figure_atomic(fig, root / "ablation.png", dpi=80)
        plt.close(fig)
    return [root / "ablation.csv", root / "ablation.md"] + ([root / "ablation.png"] if pngs else [])


def ablation_table(root: Path) -> list[dict]:
    """Collect and write the table of the multirun folder `root` (`ConfigError` for a folder without jobs)."""
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(f"{root}: no such folder (give a multirun folder, e.g. multirun/recon_ablation/<time>)")
    rows = collect(root)
    if not rows:
        raise ConfigError(f"{root}: no job folders (0/, 1/, ...)")
    written = write(root, rows)
    print((root / "ablation.md").read_text())
    print(f"wrote {', '.join(map(str, written))}")
    return rows
