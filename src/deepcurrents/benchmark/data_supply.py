"""Does the shape-space augmentation keep up with training? Samples/s of the pipeline against the step's use.

    python -m deepcurrents.benchmark.data_supply [--exp hands] [--workers 1] [--steps 6] [--threads 1]

For the experiment's batch (paper: 8 augmented hands × (4000 + 4000) points), times
1. one batch of the augmentation pipeline alone (harmonic-skinning deformation of every mesh, closest points
   for the metric, boundary weights, surface samples: `ShapeSpaceStream.sample`), in this process;
2. training steps fed by the real DataLoader with `--workers` worker processes, measuring how long each step
   waits in `next()` for its batch (the data wait) besides the step itself.
3. the near-surface band of the first training mesh (its voxels within data.near_surface_radius, built for
   every augmented mesh of every step when data.near_surface_fraction > 0) dilated by `dilate_cube` and by its
   dense max-pool reference, `dilate_cube_dense` (the same voxels, checked).
Writes bench_results/data_supply_<exp>_<time>.json and prints the wait as a share of the step time.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import hydra
import torch
from hydra import compose, initialize_config_dir
from torch.utils.data import DataLoader

from deepcurrents.benchmark.common import benchmark_parser, write_result
from deepcurrents.data.sampling import step_generator
from deepcurrents.paths import REPO_ROOT as REPO
from deepcurrents.systems.current_module import CurrentModule


def build(exp: str, overrides: list[str]):
    with initialize_config_dir(str(REPO / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=[f"exp={exp}", f"paths.root_dir={REPO}", "logger=none", *overrides])
    dm = hydra.utils.instantiate(cfg.data)
    field = hydra.utils.instantiate(cfg.model)
    if getattr(field, "needs_frame_template", False):  # model.frame=loops (the fast presets), as training sets it
        field.set_frame_template(dm.frame_template())
    module = CurrentModule(field, hydra.utils.instantiate(cfg.objective), hydra.utils.instantiate(cfg.optimizer))
    return cfg, dm, module


def band_dilation_ms(item: dict, domain, radius: float, reps: int = 5) -> dict:
    """Milliseconds (median of reps) to find the band of one prepared mesh from its area samples, with the fast
    dilation and with its dense reference; raises if their voxels differ."""
    from deepcurrents.data import importance

    lo, hi = (float(d) for d in domain)
    cell = (hi - lo) / importance.OCCUPANCY_RESOLUTION
    y = importance.surface_samples(item["vertices"], item["faces"], cell)
    out, bands = {}, []
    for name, dilate in (("fast", importance.dilate_cube), ("dense", importance.dilate_cube_dense)):
        times = []
        for _ in range(reps):
            t = time.perf_counter()
            band = importance._occupancy_of_points(y, lo, cell, importance.OCCUPANCY_RESOLUTION, radius, dilate)
            times.append(time.perf_counter() - t)
        out[f"band_{name}_ms"] = 1e3 * statistics.median(times)
        bands.append(band)
    if not (bands[0] == bands[1]).all():
        raise AssertionError("dilate_cube and dilate_cube_dense found different bands")
    out["band_voxels"] = int(bands[0].sum())
    return out


def run(exp: str = "hands", workers: int = 1, steps: int = 6, overrides: list[str] | None = None) -> dict:
    cfg, dm, module = build(exp, overrides or [])
    stream = dm.stream()
    band = band_dilation_ms(stream.items[0], cfg.data.domain, cfg.data.near_surface_radius)
    sample_s = []
    for k in range(3):
        t = time.perf_counter()
        stream.sample(step_generator(dm.seed, k))
        sample_s.append(time.perf_counter() - t)
    opt = module.configure_optimizers()
    loader = iter(DataLoader(stream, batch_size=None, num_workers=workers, persistent_workers=workers > 0))
    wait_s, step_s = [], []
    for k in range(steps + 1):  # the first step warms up (worker start, first batch) and is not counted
        t0 = time.perf_counter()
        batch = next(loader)
        t1 = time.perf_counter()
        loss, _ = module.total_loss(batch)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        t2 = time.perf_counter()
        if k:
            wait_s.append(t1 - t0)
            step_s.append(t2 - t1)
    sample, step, wait = statistics.median(sample_s), statistics.median(step_s), statistics.median(wait_s)
    d = cfg.data
    return {"exp": exp, "workers": workers, "threads": torch.get_num_threads(), "batch_shapes": d.shapes_per_batch,
            "points_per_shape": d.points_per_shape, "surface_points_per_shape": d.surface_points_per_shape,
            "augmentation_batch_s": sample, "augmented_shapes_per_s": d.shapes_per_batch / sample,
            "train_step_s": step, "data_wait_s": wait, "data_wait_share_of_step": wait / step,
            "supply_over_demand": workers * step / sample if workers else None,
            "sample_s_all": sample_s, "step_s_all": step_s, "wait_s_all": wait_s, **band}


def main(argv=None) -> dict:
    ap = benchmark_parser(__doc__)
    ap.add_argument("--exp", default="hands")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("overrides", nargs="*", help="Hydra overrides, e.g. data.shapes_per_batch=4")
    a = ap.parse_args(argv)
    if a.threads:
        torch.set_num_threads(a.threads)
    from deepcurrents.benchmark.run import loadavg

    load0 = loadavg()
    r = run(a.exp, a.workers, a.steps, a.overrides)
    r.update(loadavg_start=load0, loadavg_end=loadavg(), torch=torch.__version__, overrides=a.overrides)
    print(f"[data] {a.exp}: {r['batch_shapes']} shapes × ({r['points_per_shape']} + {r['surface_points_per_shape']}) "
          f"points; augmentation {r['augmentation_batch_s']:.2f} s/batch ({r['augmented_shapes_per_s']:.1f} shapes/s), "
          f"step {r['train_step_s']:.2f} s, data wait {r['data_wait_s'] * 1e3:.0f} ms = "
          f"{100 * r['data_wait_share_of_step']:.1f}% of the step with {a.workers} worker(s); near-surface band "
          f"{r['band_fast_ms']:.1f} ms ({r['band_dense_ms']:.1f} ms by the dense max-pool)")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"data_supply_{a.exp}_{time.strftime('%Y%m%d_%H%M%S')}.json"
    write_result(path, r)
    print(f"[data] wrote {path}")
    return r


if __name__ == "__main__":
    main()
