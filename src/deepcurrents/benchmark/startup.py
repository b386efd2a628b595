"""How long each entry point takes to refuse a bad value, and whether it imported torch before it did.

    python src/bench.py --startup [--repeats 5]

Each case is a whole `python src/<script> <bad value>` process, timed over `repeats` runs (median, min, max of
the wall time), then run once more under `python -X importtime` to list the heaviest imports it made before the
error. A refusal should cost an interpreter and the config check, not torch, Lightning or the viewer. Results:
bench_results/startup_<time>.json and a table on stdout.
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import time

from deepcurrents.benchmark.common import RESULTS_DIR, machine, write_result
from deepcurrents.paths import REPO_ROOT

# (script, arguments): one refused value per entry point, each answered by the script's first check.
CASES = (
    ("train.py", ("model.width=0",)),
    ("train.py", ("budget.train_seconds=-5",)),
    ("evaluate.py", ("ckpt=no_such.ckpt",)),
    ("interpolate.py", ("ckpt=no_such.ckpt", "grid=0")),
    ("fit_shape.py", ("ckpt=no_such.ckpt",)),
    ("evaluate_shape_space.py", ("ckpt=no_such.ckpt",)),
    ("view.py", ("ckpt=no_such.ckpt", "port=-1")),
    ("figures.py", ("fig2",)),
    ("assemble.py", ("runs=no_such_folder",)),
    ("edit_body.py", ("seam=wrist",)),
    ("blend_bodies.py", ("bodies=1",)),
)
# Imports that a refusal should not pay for (each takes seconds).
HEAVY = ("torch", "pytorch_lightning", "lightning_fabric", "viser", "trimesh", "skimage", "matplotlib", "igl")


def _run(script: str, args: tuple[str, ...], *flags: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *flags, str(REPO_ROOT / "src" / script), *args], cwd=REPO_ROOT,
                          capture_output=True, text=True, timeout=300, check=False)


def heavy_imports(importtime_stderr: str) -> list[str]:
    """The HEAVY top-level packages a `-X importtime` log shows as imported."""
    names = {m.group(1).split(".")[0] for m in re.finditer(r"^import time:\s+\d+ \|\s+\d+ \|\s*(\S+)",
                                                           importtime_stderr, re.MULTILINE)}
    return sorted(names & set(HEAVY))


def measure(repeats: int) -> list[dict]:
    rows = []
    for script, args in CASES:
        times, last = [], None
        for _ in range(repeats):
            t0 = time.perf_counter()
            last = _run(script, args)
            times.append(time.perf_counter() - t0)
        traced = _run(script, args, "-X", "importtime")
        error = next((ln for ln in last.stderr.splitlines() if ln.startswith("error:")), last.stderr.strip()[-200:])
        rows.append({"command": f"python src/{script} {' '.join(args)}", "exit": last.returncode,
                     "error": error, "median_s": statistics.median(times), "min_s": min(times),
                     "max_s": max(times), "heavy_imports": heavy_imports(traced.stderr)})
    return rows


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeats", type=int, default=5, help="timed runs per case (default 5)")
    a = p.parse_args(argv)
    if a.repeats < 1:
        p.error(f"--repeats={a.repeats}: must be at least 1")
    rows = measure(a.repeats)
    print("| command | exit | median s | min–max s | heavy imports before the error |")
    print("|---|---:|---:|---:|---|")
    for r in rows:
        print(f"| `{r['command']}` | {r['exit']} | {r['median_s']:.2f} | {r['min_s']:.2f}–{r['max_s']:.2f} | "
              f"{', '.join(r['heavy_imports']) or 'none'} |")
    stamp = time.strftime("%Y%m%d_%H%M%S")
    path = write_result(RESULTS_DIR / f"startup_{stamp}.json", {"machine": machine(), "repeats": a.repeats,
                                                                "cases": rows})
    print(f"results: {path}")


if __name__ == "__main__":
    main()
