"""Table and picture grid of a reconstruction multirun (e.g. the §5.4 ablation, sweeps/ablation_recon.yaml).

    python src/ablation_table.py multirun/recon_ablation/<time>

Reads every job folder <dir>/<n>/ (its Hydra overrides and surface/metrics.json), writes <dir>/ablation.csv,
<dir>/ablation.md (one row per job, named by its overrides) and <dir>/ablation.png (each job's
comparison.png, one per row). A job that failed or has not finished appears with its status, not silently.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from deepcurrents.results import override_lines
from deepcurrents.utils.atomic import atomic_path, save_figure_atomic, write_text_atomic

# Columns of the table, in order (the metrics SurfaceExport writes for reconstruction).
COLUMNS = ("chamfer_target_to_recon", "chamfer_recon_to_target", "chamfer_symmetric", "normal_consistency",
           "oriented_normal_consistency", "fscore@0.01", "boundary_error", "mesh_area_rel_error")


def collect(root: Path) -> list[dict]:
    rows = []
    jobs = sorted((p for p in root.iterdir() if p.is_dir() and p.name.isdigit()), key=lambda p: int(p.name))
    overrides = {job: override_lines(job) for job in jobs}
    shared = set.intersection(*(set(o) for o in overrides.values())) if len(jobs) > 1 else set()
    for job in jobs:
        m = job / "surface" / "metrics.json"
        name = " ".join(o for o in overrides[job] if o not in shared) or job.name  # what this job changes
        row = {"job": job.name, "run": name, "status": "ok" if m.is_file() else "no metrics"}
        if m.is_file():
            metrics = json.loads(m.read_text())
            row.update({k: metrics.get(k) for k in COLUMNS})
        row["png"] = str(job / "surface" / "comparison.png")
        rows.append(row)
    return rows


def write(root: Path, rows: list[dict]) -> None:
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


def main(argv: list[str]) -> int:
    if len(argv) != 1 or not Path(argv[0]).is_dir():
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    root = Path(argv[0])
    rows = collect(root)
    if not rows:
        print(f"{root}: no job folders (0/, 1/, ...)", file=sys.stderr)
        return 2
    write(root, rows)
    print((root / "ablation.md").read_text())
    print(f"wrote {root / 'ablation.csv'}, {root / 'ablation.md'}, {root / 'ablation.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
