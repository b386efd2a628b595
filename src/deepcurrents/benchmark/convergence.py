"""Convergence of minimal surfaces against exact solutions: the disk and the catenoid.

Trains (or takes) a run that saved checkpoints every k steps, then evaluates each checkpoint with the
same extraction as training: mass-derived area (2**18 Sobol samples), extracted mesh area, and mean/max
distance of the mesh to the exact surface. Writes a JSON and a Markdown table.

    python -m deepcurrents.benchmark.convergence --boundary circle --steps 3000 --every 500
    python -m deepcurrents.benchmark.convergence --boundary coaxial_circles --checkpoints RUN/checkpoints
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

from deepcurrents.benchmark.common import benchmark_parser, write_result
from deepcurrents.checkpoint import load_field
from deepcurrents.evaluation.minimal import evaluate_surface
from deepcurrents.geometry.curves import Boundary
from deepcurrents.geometry.exact import exact_surface_for
from deepcurrents.paths import REPO_ROOT as REPO

# The targets: mesh area within 2% of the exact area and mean distance to the exact surface ≤ 0.01.
AREA_TOLERANCE, DISTANCE_TOLERANCE = 0.02, 0.01


def train_with_checkpoints(boundary: str, steps: int, every: int, out: Path) -> Path:
    cmd = [sys.executable, str(REPO / "src" / "train.py"), f"boundary={boundary}", f"trainer.max_steps={steps}",
           f"scheduler.step_size={max(1, steps // 3)}", "logger=csv", "trainer.enable_progress_bar=false",
           f"callbacks.checkpoint.every_n_train_steps={every}", "callbacks.checkpoint.save_top_k=-1",
           r"+callbacks.checkpoint.filename=c\{step\}", f"hydra.run.dir={out}", "task_name=bench_convergence"]
    subprocess.run(cmd, cwd=REPO, check=True)
    return out / "checkpoints"


def _step_of(p: Path) -> int:
    m = re.search(r"step=(\d+)", p.name)
    return int(m.group(1)) if m else 10**12


def evaluate_checkpoints(ckpt_dir: Path, resolution: int = 128, out: Path | None = None) -> list[dict]:
    rows = []
    for ck in sorted(Path(ckpt_dir).glob("c*step=*.ckpt"), key=_step_of):
        field, cfg = load_field(ck)
        boundary = Boundary.from_config(**cfg.boundary)
        exact = exact_surface_for(dict(cfg.boundary))
        t0 = time.perf_counter()
        m = evaluate_surface(field, boundary, tuple(cfg.data.domain), exact,
                             (out / f"step{_step_of(ck)}") if out else None, resolution=resolution,
                             title=f"{cfg.boundary.name}, step {_step_of(ck)}")
        rows.append({"step": _step_of(ck), "eval_s": time.perf_counter() - t0,
                     **{k: float(v) for k, v in m.items() if isinstance(v, (int, float))}})
        print(json.dumps(rows[-1]), flush=True)
    return rows


def table(rows: list[dict]) -> str:
    lines = ["| step | mass area (rel. err.) | mesh area (rel. err.) | mean dist | max dist | targets met |",
             "|---:|---:|---:|---:|---:|:---:|"]
    for r in rows:
        ok = abs(r["mesh_area_rel_error"]) <= AREA_TOLERANCE and r["mean_distance"] <= DISTANCE_TOLERANCE
        lines.append(f"| {r['step']} | {r['mass_area']:.4f} ({r['mass_area_rel_error']:+.1%}) | "
                     f"{r['mesh_area']:.4f} ({r['mesh_area_rel_error']:+.2%}) | {r['mean_distance']:.4f} | "
                     f"{r['max_distance']:.4f} | {'yes' if ok else 'no'} |")
    return "\n".join(lines)


def main(argv=None):
    ap = benchmark_parser(__doc__, full_doc=True)
    ap.add_argument("--boundary", default="circle", choices=["circle", "coaxial_circles"])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--every", type=int, default=500)
    ap.add_argument("--checkpoints", type=Path, help="evaluate this folder instead of training")
    ap.add_argument("--resolution", type=int, default=128)
    args = ap.parse_args(argv)
    run = args.out / f"convergence_{args.boundary}"
    ckpts = args.checkpoints or train_with_checkpoints(args.boundary, args.steps, args.every, run / "run")
    rows = evaluate_checkpoints(ckpts, args.resolution, run)
    write_result(args.out / f"convergence_{args.boundary}.json",
                 {"boundary": args.boundary, "resolution": args.resolution, "loadavg": os.getloadavg(), "rows": rows})
    print(table(rows))


if __name__ == "__main__":
    main()
