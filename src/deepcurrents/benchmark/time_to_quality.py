"""Time to quality: surface error against seconds of training, for several configurations of one case.

    python -m deepcurrents.benchmark.time_to_quality --case hand0 --configs paper,paper_bf16,fast --budget 1200
    python -m deepcurrents.benchmark.time_to_quality --case disk --configs paper,fast --budget 180 --jobs 2
    python src/bench.py --time-to-quality hand0 ...        (the same, from the benchmark entry)
    python -m deepcurrents.benchmark.time_to_quality --merge a.json b.json --merged-out all.json   (one plot)

Each configuration is one `src/train.py` run of the case's experiment plus the configuration's overrides, with
a training-time budget (`budget.train_seconds`) and evaluations at fixed training times
(`budget.eval_at_seconds`; `deepcurrents.callbacks.TrainingClock`): the evaluation time is excluded from the x
axis and reported apart. Runs go one after another with `--threads` threads each, or `--jobs` at a time with
one thread each (the same load on every run); the thread count is written with the results. Writes
`ttq_<case>_<time>.json` (every curve, the machine, the commands) and `ttq_<case>_<time>.png` (every
configuration on one plot per metric) to `--out`, and keeps every run folder (meshes, pictures, configs) under
`<runs>/ttq_<case>_<time>/<config>/` (`--runs`, default outputs/ttq).

Cases: hand0 / head0 / head2 (reconstruction, `recon_*`: Chamfer Σ→Σ*, symmetric Chamfer, boundary error), disk and
catenoid (minimal surfaces: mesh-area error, mass-derived area error, mean distance to the exact surface).
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from deepcurrents.benchmark.common import benchmark_parser, machine, write_result
from deepcurrents.paths import REPO_ROOT as REPO

# Each case: the experiment's overrides and the metrics of its curve (first = the headline metric).
CASES = {
    "hand0": {"overrides": ["exp=recon_hand", "data.index=0"],
              "metrics": ["chamfer_target_to_recon", "chamfer_symmetric", "boundary_error"]},
    "head0": {"overrides": ["exp=recon_head", "data.index=0"],
              "metrics": ["chamfer_target_to_recon", "chamfer_symmetric", "boundary_error"]},
    "head2": {"overrides": ["exp=recon_head", "data.index=2"],  # the head whose level set can close inside
              "metrics": ["chamfer_target_to_recon", "chamfer_symmetric", "boundary_error"]},
    "disk": {"overrides": ["boundary=circle"],
             "metrics": ["mesh_area_rel_error", "mass_area_rel_error", "mean_distance"]},
    "catenoid": {"overrides": ["boundary=coaxial_circles"],
                 "metrics": ["mesh_area_rel_error", "mass_area_rel_error", "mean_distance"]},
}
RECONSTRUCTION_CASES = ("hand0", "head0", "head2")

# Named configurations: overrides on top of the case. The paper's configuration is the case itself.
# `fast` is the case's fast preset (`exp=recon_<part>_fast` / `exp=minimal_fast`).
CONFIGS = {
    "paper": [],
    "paper_bf16": ["model.precision=bf16"],
    "paper_small_batch": ["data.points_per_step=1000", "data.surface_points_per_step=1000"],
    "grid": ["model=grid"],
    "grid_bf16": ["model=grid", "model.precision=bf16"],
}
FAST_PRESETS = {"hand0": "exp=recon_hand_fast", "head0": "exp=recon_head_fast", "head2": "exp=recon_head_fast", "disk": "exp=minimal_fast",
                "catenoid": "exp=minimal_fast"}
# Every benchmark run: no wandb, no bars, no intermediate checkpoints (last.ckpt stays), no second final export
# (the clock's last evaluation is the final one), no sweep metric.
RUN_OVERRIDES = ["logger=csv", "trainer.enable_progress_bar=false", "callbacks.checkpoint.every_n_train_steps=1000000",
                 "callbacks.surface=null", "optimized_metric=null"]
# Evaluations per run, at these fractions of the budget (denser early, where the curves move fastest).
EVAL_FRACTIONS = (1 / 8, 1 / 4, 1 / 2, 3 / 4, 1.0)


def config_overrides(case: str, name: str) -> list[str]:
    """The overrides of configuration `name` for `case` (a known name, `fast`, or `exp=...`-style 'a b c')."""
    if name == "fast":
        return [FAST_PRESETS[case]]
    if name == "fast_bf16":
        return [FAST_PRESETS[case], "model.precision=bf16"]
    if name in CONFIGS:  # minimal surfaces have no surface loss: its keys are dropped there
        return [o for o in CONFIGS[name] if case in RECONSTRUCTION_CASES or not o.startswith("data.surface_")]
    raise SystemExit(f"unknown configuration {name!r}; known: {', '.join([*CONFIGS, 'fast', 'fast_bf16'])} "
                     "(or give your own with --config NAME='override override ...')")


def case_overrides(case: str, config: list[str]) -> list[str]:
    """The case's experiment, unless the configuration names its own experiment (a fast preset includes it)."""
    base = CASES[case]["overrides"]
    if any(o.startswith(("exp=", "+exp=")) for o in config):
        base = [o for o in base if not o.startswith(("exp=", "+exp="))]
    return [*base, *config]


def _say(line: str, stream=None) -> None:
    """One whole line in one write: runs going side by side (`--jobs`) do not splice their lines together."""
    stream = stream or sys.stdout
    stream.write(line + "\n")
    stream.flush()


def run_one(case: str, name: str, overrides: list[str], budget: float, threads: int, out: Path,
            resolution: int | None, adaptive: bool = False) -> dict:
    """Train one configuration for `budget` seconds; its curve (quality_curve.json) and wall time."""
    evals = [round(budget * f, 3) for f in EVAL_FRACTIONS]
    run_dir = out / name
    cmd = [sys.executable, str(REPO / "src" / "train.py"), *case_overrides(case, overrides), *RUN_OVERRIDES,
           f"budget.train_seconds={budget}", f"budget.eval_at_seconds=[{','.join(map(str, evals))}]",
           f"num_threads={threads}", f"hydra.run.dir={run_dir}", f"task_name=ttq_{case}_{name}"]
    if resolution:
        cmd.append(f"mesh.resolution={resolution}")
    if adaptive:
        cmd.append("mesh.adaptive=true")
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    t0 = time.perf_counter()
    _say(f"[{name}] {shlex.join(cmd[1:])}")
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    curve_file = run_dir / "quality_curve.json"
    row = {"config": name, "overrides": overrides, "command": shlex.join(cmd[1:]), "threads": threads,
           "wall_s": wall, "returncode": proc.returncode, "run_dir": str(run_dir)}
    if curve_file.is_file():
        row["points"] = json.loads(curve_file.read_text())["points"]
    if proc.returncode != 0:
        row["error"] = proc.stderr.strip().splitlines()[-1:] or ["(no message)"]
        _say(f"[{name}] failed: {row['error'][0]}", sys.stderr)
    else:
        last = (row.get("points") or [{}])[-1]
        headline = CASES[case]["metrics"][0]
        _say(f"[{name}] done in {wall:.0f} s: {headline} {last.get(headline)} at step {last.get('step')}")
    return row


def plot(result: dict, path: Path) -> None:
    """One panel per metric: each configuration's curve against training seconds (log y)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metrics = CASES[result["case"]]["metrics"]
    fig, axes = plt.subplots(1, len(metrics), figsize=(5 * len(metrics), 4), squeeze=False)
    for ax, m in zip(axes[0], metrics):
        for row in result["runs"]:
            pts = [(p["train_seconds"], p.get(m)) for p in row.get("points", []) if p.get(m) is not None]
            if pts:
                xs, ys = zip(*pts)
                ys = [abs(y) for y in ys]
                ax.plot(xs, ys, "o-", ms=3, label=row["config"])
        for t in result.get("targets", {}).get(m, []):
            ax.axhline(t, color="0.5", ls=":", lw=1)
        ax.set_xlabel("training seconds (evaluation excluded)")
        ax.set_ylabel(("|" + m + "|") if "rel_error" in m else m)
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=8)
    mc = result["machine"]
    fig.suptitle(f"{result['case']}: time to quality — {mc['cpu']} ({'AMX' if mc['amx_bf16'] else 'no AMX'}), "
                 f"{result['threads_per_run']} thread(s) per run, {result['jobs']} run(s) at a time", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def final_sheet(result: dict, path: Path, width: int = 800) -> bool:
    """Every configuration's final surface (its last evaluation's picture, target beside it for reconstruction)
    stacked in one PNG, each under a line naming the configuration and its headline metric. False if none."""
    from PIL import Image, ImageDraw

    headline = CASES[result["case"]]["metrics"][0]
    tiles = []
    for row in result["runs"]:
        folder = Path(row["run_dir"]) / "surface_budget"
        pic = next((folder / n for n in ("comparison.png", "surface.png") if (folder / n).is_file()), None)
        if pic is None:
            continue
        im = Image.open(pic).convert("RGB")
        im = im.resize((width, round(im.height * width / im.width)))
        last = (row.get("points") or [{}])[-1]
        v = last.get(headline)
        label = f"{row['config']}: {headline} {v:.4g}" if isinstance(v, float) else row["config"]
        label += f" at {last.get('train_seconds', 0):.0f} s of training, step {last.get('step', '?')}"
        tile = Image.new("RGB", (width, im.height + 28), "white")
        ImageDraw.Draw(tile).text((10, 6), label, fill="black")
        tile.paste(im, (0, 28))
        tiles.append(tile)
    if not tiles:
        return False
    sheet = Image.new("RGB", (width, sum(t.height for t in tiles)), "white")
    y = 0
    for t in tiles:
        sheet.paste(t, (0, y))
        y += t.height
    sheet.save(path)
    return True


# The time-to-quality targets, drawn as dotted lines (hand: Chamfer; disk: area within 0.5 %, distance).
TARGETS = {"hand0": {"chamfer_target_to_recon": [0.0015, 0.0011]},
           "disk": {"mesh_area_rel_error": [0.005], "mean_distance": [0.003]}}


def merge(files: list[Path], out: Path) -> dict:
    """Several result files of one case (e.g. batches run one after another on the same machine) as one result,
    written as `out` (.json) with its plot and final sheet. Refuses different cases or protocols."""
    results = [json.loads(Path(f).read_text()) for f in files]
    first = results[0]
    for r in results[1:]:
        for key in ("case", "threads_per_run", "jobs", "budget_s"):
            if r[key] != first[key]:
                raise SystemExit(f"cannot merge: {key} differs ({first[key]} vs {r[key]})")
        if r["machine"]["cpu"] != first["machine"]["cpu"]:
            raise SystemExit("cannot merge results of different CPUs")
    merged = {**first, "runs": [row for r in results for row in r["runs"]], "merged_from": [str(f) for f in files]}
    write_result(out, merged)
    plot(merged, out.with_suffix(".png"))
    final_sheet(merged, out.with_name(out.stem + "_final.png"))
    return merged


def main(argv=None) -> dict:
    ap = benchmark_parser(__doc__, full_doc=True)
    ap.add_argument("--merge", nargs="+", type=Path, metavar="JSON",
                    help="combine earlier result files of one case into --merged-out (no training)")
    ap.add_argument("--merged-out", type=Path, default=None)
    ap.add_argument("--case", choices=sorted(CASES), default="disk")
    ap.add_argument("--configs", default="paper,fast", help="comma-separated configuration names")
    ap.add_argument("--config", action="append", default=[], metavar="NAME='OVERRIDES'",
                    help="an extra configuration: a name and its overrides separated by spaces")
    ap.add_argument("--budget", type=float, default=180.0, help="seconds of training per configuration")
    ap.add_argument("--threads", type=int, default=2, help="threads per run when runs go one after another")
    ap.add_argument("--jobs", type=int, default=1, help="runs at a time (then one thread each)")
    ap.add_argument("--resolution", type=int, default=None, help="marching-cubes resolution of every evaluation")
    ap.add_argument("--adaptive", action="store_true", help="mesh at full resolution only near the level set")
    ap.add_argument("--runs", type=Path, default=REPO / "outputs" / "ttq", help="where the run folders go")
    args = ap.parse_args(argv)
    if args.merge:
        return merge(args.merge, args.merged_out or args.merge[0].with_name(args.merge[0].stem + "_merged.json"))
    if not args.budget > 0 or args.threads < 1 or args.jobs < 1:
        raise SystemExit("--budget, --threads and --jobs must be positive")
    configs = [(n, config_overrides(args.case, n)) for n in args.configs.split(",") if n]
    for spec in args.config:
        name, _, rest = spec.partition("=")
        if not name or not rest:
            raise SystemExit(f"--config {spec!r}: expected NAME='override override ...'")
        configs.append((name, shlex.split(rest)))
    stamp = time.strftime("%Y%m%d_%H%M%S")
    out = args.runs / f"ttq_{args.case}_{stamp}"
    threads = 1 if args.jobs > 1 else args.threads
    result = {"case": args.case, "budget_s": args.budget, "threads_per_run": threads, "jobs": args.jobs,
              "machine": machine(), "eval_fractions": list(EVAL_FRACTIONS), "targets": TARGETS.get(args.case, {}),
              "resolution": args.resolution, "adaptive": args.adaptive}
    from deepcurrents.models.field import describe_precision

    result["precision_auto"] = describe_precision("auto", __import__("torch").device("cpu"))
    print(f"{result['machine']['cpu']}, {threads} thread(s) per run, {args.jobs} at a time; "
          f"{result['precision_auto']}", flush=True)
    with ThreadPoolExecutor(args.jobs) as ex:
        runs = list(ex.map(lambda c: run_one(args.case, c[0], c[1], args.budget, threads, out, args.resolution,
                                                   args.adaptive),
                           configs))
    result["runs"] = runs
    result["machine"]["loadavg_end"] = list(os.getloadavg())
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"ttq_{args.case}_{stamp}.json"
    write_result(path, result)
    plot(result, path.with_suffix(".png"))
    sheet = path.with_name(path.stem + "_final.png")
    wrote_sheet = final_sheet(result, sheet)
    print(f"wrote {path}, {path.with_suffix('.png')}" + (f" and {sheet}" if wrote_sheet else ""))
    return result


if __name__ == "__main__":
    main()
