"""Quality at each training precision: the disk (and catenoid) trained by the framework at equal steps.

Each run is `python src/train.py boundary=<b> model.precision=<p> ...` in its own process; its metrics.json
(mass-derived area by 2**18 Sobol samples in fp32, extracted mesh area, distances to the exact surface)
is collected. A precision is the default only if its mass area is within 0.5% of fp32's.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

from deepcurrents.benchmark.common import RESULTS_DIR, write_result
from deepcurrents.paths import REPO_ROOT as REPO

# A precision whose mass-derived area differs from fp32's by more than this is not the default.
QUALITY_TOLERANCE = 0.005


def run_training(boundary: str, precision: str, grad: str, steps: int, out_dir: Path, threads: int,
                 extra: tuple[str, ...] = ()) -> dict:
    """One framework run; returns its metrics plus wall time."""
    cmd = [sys.executable, str(REPO / "src" / "train.py"), f"boundary={boundary}", f"trainer.max_steps={steps}",
           f"scheduler.step_size={max(1, steps // 3)}", f"model.precision={precision}", f"model.grad={grad}",
           "logger=csv", "trainer.enable_progress_bar=false", "callbacks.checkpoint=null",
           f"hydra.run.dir={out_dir}", f"paths.output_dir={out_dir}", "task_name=bench_quality", *extra]
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=REPO, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        return {"error": proc.stderr[-2000:], "wall_s": wall}
    metrics = json.loads((out_dir / "metrics.json").read_text())
    return {**metrics, "wall_s": wall}


def precision_quality(boundaries=("circle",), precisions=("fp32", "bf16"), steps: int = 1000,
                      out_root: Path | None = None, parallel: bool = True) -> list[dict]:
    """Train each (boundary, precision) with the explicit path at equal steps; report the areas.

    With `parallel`, the runs of one boundary go side by side, one thread each (same load on both).
    """
    out_root = Path(out_root or REPO / "outputs" / "bench_quality")
    rows = []
    for b in boundaries:
        jobs = [(p, out_root / f"{b}_{p}_{steps}") for p in precisions]
        if parallel:
            from concurrent.futures import ThreadPoolExecutor

            with ThreadPoolExecutor(len(jobs)) as ex:
                res = list(ex.map(lambda j, b=b: run_training(b, j[0], "explicit", steps, j[1], 1), jobs))
        else:
            res = [run_training(b, p, "explicit", steps, d, 2) for p, d in jobs]
        ref = res[0].get("mass_area")
        for (p, _), r in zip(jobs, res):
            row = {"boundary": b, "precision": p, "steps": steps, **{k: r.get(k) for k in (
                "mass_area", "mass_area_rel_error", "mesh_area", "mesh_area_rel_error", "mean_distance",
                "max_distance", "exact_area", "wall_s", "error")}}
            if ref and r.get("mass_area"):
                row["mass_area_vs_fp32"] = r["mass_area"] / ref - 1
                row["within_tolerance"] = abs(row["mass_area_vs_fp32"]) <= QUALITY_TOLERANCE
            rows.append(row)
    return rows


if __name__ == "__main__":
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    bnds = tuple(sys.argv[2].split(",")) if len(sys.argv) > 2 else ("circle",)
    rows = precision_quality(bnds, steps=steps)
    out = RESULTS_DIR / f"quality_{steps}.json"
    out.parent.mkdir(exist_ok=True)
    load = Path("/proc/loadavg").read_text().split()[:3]
    write_result(out, {"rows": rows, "loadavg": load})
    print(json.dumps(rows, indent=2))
