"""How the cost of a training step grows: against points per step, boundary segments, loops and meshes per batch.

    python -m deepcurrents.benchmark.growth [--threads 1] [--impl fast_fp32] [--out bench_results]

Each sweep varies one size around the §5.1/§5.3 configuration (4096 points, one 100-segment loop, one mesh)
and times full training steps of the paper's network (median of rounds, after a warm-up). The Biot–Savart
field is also timed on its own for each size, reference form against the fused form, since it scales with
points × segments while the network scales with points only. Writes growth_<time>.json and growth_<time>.png.
"""

from __future__ import annotations

import functools
import math
import statistics
import time
from pathlib import Path

import torch

from deepcurrents.benchmark.common import benchmark_parser, write_result
from deepcurrents.benchmark.steps import PAPER_LR, CodedField
from deepcurrents.geometry.biot_savart import biot_savart, loops_to_segments, pad_segments
from deepcurrents.models.field import build_field
from deepcurrents.models.fourier import RandomFourierFeatures
from deepcurrents.objectives import CurrentObjective
from deepcurrents.systems.current_module import CurrentModule

# The sizes of each sweep; the others stay at the base point.
BASE = {"points": 4096, "segments": 100, "loops": 1, "meshes": 1}
SWEEPS = {"points": [1024, 2048, 4096, 8192, 16384], "segments": [25, 50, 100, 200, 400],
          "loops": [1, 2, 3, 4], "meshes": [1, 2, 4, 8]}
# A shape-space step conditions on a code of this size per mesh (a stand-in for z and z_Γ, §5.3).
CODE_DIM = 256


def boundary(segments: int, loops: int) -> torch.Tensor:
    """`loops` coaxial circles of radius 0.5 with `segments` segments each, stacked in z: (loops·segments, 2, 3)."""
    t = torch.arange(segments) * (2 * math.pi / segments)
    rings = [torch.stack([0.5 * t.cos(), 0.5 * t.sin(), torch.full_like(t, z)], 1)
             for z in torch.linspace(-0.3, 0.3, loops).tolist()]
    return loops_to_segments(rings).float()


def make_step(size: dict, impl: str):
    """A closure running one training step at the given sizes (fresh samples each call)."""
    grad = "autograd" if impl == "framework" else "explicit"
    precision = "bf16" if "bf16" in impl else "fp32"
    enc = RandomFourierFeatures(3, 1024, 2.0, seed=0)
    meshes = size["meshes"]
    if meshes > 1:
        from deepcurrents.models.mlp import MLP

        field = CodedField(enc, MLP(enc.out_dim + CODE_DIM, 256, 4, 1, "softplus"), CODE_DIM, grad=grad,
                           precision=precision, num_shapes=meshes)
    else:
        field = build_field(enc, 256, 4, "softplus", 0, grad=grad, precision=precision)
    module = CurrentModule(field, CurrentObjective(), functools.partial(torch.optim.Adam, lr=PAPER_LR))
    opt = module.configure_optimizers()
    seg = pad_segments([boundary(size["segments"], size["loops"])] * meshes)
    g = torch.Generator().manual_seed(0)

    def step():
        batch = {"points": torch.rand(meshes, size["points"], 3, generator=g) * 2 - 1, "segments": seg,
                 "index": torch.arange(meshes)}
        loss, _ = module.total_loss(batch)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()

    return step, seg


def median_time(fn, rounds: int, warmup: int = 1) -> float:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(rounds):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def run(impl: str = "fast_fp32", rounds: int = 3) -> dict:
    results = {}
    for name, values in SWEEPS.items():
        rows = []
        for v in values:
            size = {**BASE, name: v}
            step, seg = make_step(size, impl)
            x = torch.rand(size["meshes"], size["points"], 3) * 2 - 1
            field_time = {m: median_time(functools.partial(biot_savart, x, seg, method=m), rounds)
                          for m in ("reference", "fused")}
            row = {"size": v, "step_s": median_time(step, rounds),
                   "biot_savart_reference_s": field_time["reference"], "biot_savart_fused_s": field_time["fused"]}
            print(f"[growth] {name}={v}: step {row['step_s'] * 1e3:.1f} ms, Biot–Savart reference "
                  f"{row['biot_savart_reference_s'] * 1e3:.1f} ms, fused {row['biot_savart_fused_s'] * 1e3:.1f} ms",
                  flush=True)
            rows.append(row)
        results[name] = rows
    return results


def plot(results: dict, path: Path, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from deepcurrents.render import save_figure

    fig, axes = plt.subplots(1, len(results), figsize=(4 * len(results), 3.6))
    for ax, (name, rows) in zip(axes, results.items()):
        xs = [r["size"] for r in rows]
        ax.plot(xs, [1e3 * r["step_s"] for r in rows], "o-", label="training step")
        ax.plot(xs, [1e3 * r["biot_savart_reference_s"] for r in rows], "s--", label="Biot–Savart, reference")
        ax.plot(xs, [1e3 * r["biot_savart_fused_s"] for r in rows], "^--", label="Biot–Savart, fused")
        ax.set_xlabel(f"{name} ({', '.join(f'{k}={v}' for k, v in BASE.items() if k != name)})", fontsize=8)
        ax.set_ylabel("ms")
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7)
    return save_figure(fig, path, title)


def main(argv=None) -> dict:
    ap = benchmark_parser(__doc__)
    ap.add_argument("--impl", default="fast_fp32", help="framework | fast_fp32 | fast_bf16")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args(argv)
    if a.threads:
        torch.set_num_threads(a.threads)
    from deepcurrents.benchmark.run import loadavg

    load0 = loadavg()
    results = run(a.impl, a.rounds)
    stamp = time.strftime("%Y%m%d_%H%M%S")
    meta = {"impl": a.impl, "threads": torch.get_num_threads(), "torch": torch.__version__,
            "loadavg_start": load0, "loadavg_end": loadavg(), "base": BASE, "results": results}
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    write_result(out / f"growth_{stamp}.json", meta)
    png = plot(results, out / f"growth_{stamp}.png",
               f"step cost growth ({a.impl}, {meta['threads']} thread(s), load {load0[0]:.1f})")
    print(f"[growth] wrote {out / f'growth_{stamp}.json'} and {png}")
    return meta


if __name__ == "__main__":
    main()
