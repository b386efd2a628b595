"""The benchmark runner: interleaved timing of every implementation per scenario, matmul peak, memory.

Timing: all implementations of a scenario are built in one process and run in interleaved rounds (each
round: `steps_per_round` steps of every implementation in turn), so that they see the same machine load;
the reported step time is the median over rounds of each round's mean. Process CPU time per step is also
recorded (less sensitive to other jobs on the machine than wall time). Peak memory: on CPU, each
(scenario, implementation) runs a few steps in a fresh subprocess and reports the growth of its maximum
resident set size after setup (`ru_maxrss`); on CUDA, `torch.cuda.max_memory_allocated` in process.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import torch

from deepcurrents.benchmark.common import benchmark_parser, write_result
from deepcurrents.benchmark.steps import IMPLEMENTATIONS, SCENARIOS, Step, check_same_current
from deepcurrents.paths import REPO_ROOT as REPO

MATMUL_SHAPE = (4096, 2048, 256)  # the first decoder layer of §5.1: points × features × width


def loadavg() -> list[float]:
    try:
        return [float(v) for v in open("/proc/loadavg").read().split()[:3]]
    except OSError:
        return []


def sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def matmul_peak(device: torch.device, dtype: torch.dtype, reps: int = 20) -> float:
    """Best FLOP/s of a (4096×2048)·(2048×256) product (the §5.1 first layer) in dtype."""
    m, k, n = MATMUL_SHAPE
    a = torch.randn(m, k, device=device).to(dtype)
    b = torch.randn(k, n, device=device).to(dtype)
    for _ in range(3):
        a @ b
    best = float("inf")
    for _ in range(reps):
        sync(device)
        t = time.perf_counter()
        a @ b
        sync(device)
        best = min(best, time.perf_counter() - t)
    return 2 * m * k * n / best


def time_scenario(scenario: str, impls, device: torch.device, rounds: int, steps_per_round: int,
                  warmup: int) -> dict:
    steps = {}
    for impl in impls:
        try:
            steps[impl] = Step(scenario, impl, device)
        except Exception as e:  # noqa: BLE001 (one implementation failing must not hide the others)
            print(f"  {scenario}/{impl}: setup failed: {e}", file=sys.stderr)
    compile_s, losses = {}, {}
    for impl, st in steps.items():
        t = time.perf_counter()
        for _ in range(warmup):
            st.run()
        sync(device)
        compile_s[impl] = time.perf_counter() - t  # warm-up (includes torch.compile where enabled)
    counted = count_matmul_flops(steps)
    wall = {k: [] for k in steps}
    cpu = {k: [] for k in steps}
    for _ in range(rounds):
        for impl, st in steps.items():
            sync(device)
            t, c = time.perf_counter(), time.process_time()
            for _ in range(steps_per_round):
                losses[impl] = st.run()
            sync(device)
            wall[impl].append((time.perf_counter() - t) / steps_per_round)
            cpu[impl].append((time.process_time() - c) / steps_per_round)
    out = {}
    for impl, st in steps.items():
        out[impl] = {"step_s": statistics.median(wall[impl]), "step_s_min": min(wall[impl]),
                     "step_s_rounds": wall[impl], "cpu_s_per_step": statistics.median(cpu[impl]),
                     "warmup_s": compile_s[impl], "points": st.points, "flops_per_step": st.flops,
                     "matmul_flops_counted": counted.get(impl), "last_loss": losses.get(impl)}
    return out


def count_matmul_flops(steps: dict) -> dict:
    """Matrix-product FLOPs of one step of each implementation, counted as they run (`MatmulFlops`).

    A compiled row runs the same products as its eager twin (only elementwise kernels are compiled), and a
    dispatch mode would force recompilation, so it takes the twin's count.
    """
    from deepcurrents.benchmark.flop_count import MatmulFlops

    counted = {}
    for impl, st in steps.items():
        if impl.endswith("_compiled"):
            continue
        with MatmulFlops() as c:
            st.run()
        counted[impl] = c.flops
    for impl in steps:
        if impl.endswith("_compiled"):
            counted[impl] = counted.get(impl.removesuffix("_compiled"))
    return counted


def row_precision(impl: str) -> str:
    """The matmul precision a row runs at: bf16 rows are named so; every other row is fp32."""
    return "bf16" if "bf16" in impl else "fp32"


def measure_memory(scenario: str, impl: str, device: str, steps: int = 3) -> dict:
    """Peak memory of a few steps: CPU via a fresh subprocess's max RSS growth, CUDA in process."""
    if device.startswith("cuda"):
        st = Step(scenario, impl, device)
        st.run()
        torch.cuda.synchronize()
        torch.cuda.reset_peak_memory_stats()
        base = torch.cuda.memory_allocated()
        for _ in range(steps):
            st.run()
        torch.cuda.synchronize()
        return {"peak_mib": (torch.cuda.max_memory_allocated() - base) / 2**20, "method": "cuda_max_allocated"}
    cmd = [sys.executable, "-m", "deepcurrents.benchmark.run", "--_memory", scenario, impl, str(steps)]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, env=dict(os.environ), check=False)
    try:
        return json.loads(proc.stdout.strip().splitlines()[-1])
    except (IndexError, json.JSONDecodeError):
        return {"error": proc.stderr[-500:]}


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _memory_child(scenario: str, impl: str, steps: int) -> None:
    """Peak RSS above the post-setup RSS, sampled every millisecond by a thread during the steps.

    (ru_maxrss alone is not enough: importing torch/Lightning can peak higher than a training step.)
    """
    import threading

    st = Step(scenario, impl, "cpu")
    base, peak, done = _rss_bytes(), [0], threading.Event()

    def sample():
        while not done.is_set():
            peak[0] = max(peak[0], _rss_bytes())
            time.sleep(0.001)

    th = threading.Thread(target=sample, daemon=True)
    th.start()
    for _ in range(steps):
        st.run()
    done.set()
    th.join()
    print(json.dumps({"peak_mib": (peak[0] - base) / 2**20, "rss_after_setup_mib": base / 2**20,
                      "method": "sampled RSS growth over the RSS after setup (subprocess)"}))


def main(argv=None) -> dict:
    ap = benchmark_parser(__doc__)
    ap.add_argument("--quick", action="store_true", help="few steps, minimal scenario + shape (< 2 min)")
    ap.add_argument("--device", default="cpu", help="cpu or cuda")
    ap.add_argument("--scenarios", default=None, help=f"comma list of {', '.join(SCENARIOS)}")
    ap.add_argument("--impls", default=None, help=f"comma list of {', '.join(IMPLEMENTATIONS)}")
    ap.add_argument("--rounds", type=int, default=None)
    ap.add_argument("--steps-per-round", type=int, default=None)
    ap.add_argument("--warmup", type=int, default=None)
    ap.add_argument("--no-memory", action="store_true")
    ap.add_argument("--quality-steps", type=int, default=0,
                    help="also train the disk at fp32 and bf16 for this many steps (minutes; see quality.py)")
    ap.add_argument("--_memory", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a._memory:
        return _memory_child(a._memory[0], a._memory[1], int(a._memory[2]))
    device = torch.device(a.device)
    if device.type == "cuda":
        torch.backends.cuda.matmul.allow_tf32 = True  # fp32 rows on CUDA use TF32 (matmul_precision high)
        torch.backends.cudnn.allow_tf32 = True
    quick = a.quick
    scenarios = (a.scenarios.split(",") if a.scenarios else (["minimal"] if quick else list(SCENARIOS)))
    impls = a.impls.split(",") if a.impls else [i for i in IMPLEMENTATIONS if not (quick and "compiled" in i)]
    rounds = a.rounds or (3 if quick else 7)
    spr = a.steps_per_round or (2 if quick else 5)
    warmup = a.warmup if a.warmup is not None else (1 if quick else 3)

    result = {"command": " ".join([Path(sys.argv[0]).name, *(argv if argv is not None else sys.argv[1:])]),
              "device": str(device), "torch": torch.__version__, "threads": torch.get_num_threads(),
              "platform": platform.platform(), "processor": platform.processor(),
              "cuda_device": torch.cuda.get_device_name(device) if device.type == "cuda" else None,
              "loadavg_start": loadavg(), "rounds": rounds, "steps_per_round": spr,
              "sanity": check_same_current(device), "scenarios": {}}
    peaks = {"fp32": [], "bf16": []}

    def measure_peaks():
        peaks["fp32"].append(matmul_peak(device, torch.float32))
        peaks["bf16"].append(matmul_peak(device, torch.bfloat16))

    measure_peaks()
    for sc in scenarios:
        print(f"[bench] {sc}: {', '.join(impls)}  (load {loadavg()})", flush=True)
        rows = time_scenario(sc, impls, device, rounds, spr, warmup)
        if not a.no_memory:
            for impl in rows:
                rows[impl]["memory"] = measure_memory(sc, impl, a.device)
        result["scenarios"][sc] = rows
        measure_peaks()
    result["matmul_peak_flops"] = {k: max(v) for k, v in peaks.items()}
    result["matmul_peak_flops_all"] = peaks
    result["matmul_shape"] = MATMUL_SHAPE
    result["loadavg_end"] = loadavg()
    _annotate(result)
    if a.quality_steps:
        from deepcurrents.benchmark.quality import precision_quality

        result["quality"] = precision_quality(("circle",), steps=a.quality_steps)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    name = f"bench_{device.type}_{'quick' if quick else 'full'}_{time.strftime('%Y%m%d_%H%M%S')}.json"
    write_result(out / name, result)  # before printing: a display bug loses nothing
    print_table(result)
    print(f"[bench] wrote {out / name}")
    return result


def _annotate(result: dict) -> None:
    """Throughput, FLOP/s, fraction of the matmul peaks, speed-ups over framework and literal."""
    pk = result["matmul_peak_flops"]
    for rows in result["scenarios"].values():
        for impl, r in rows.items():
            r["points_per_s"] = r["points"] / r["step_s"]
            r["flop_per_s"] = r["flops_per_step"] / r["step_s"]
            r["fraction_of_fp32_peak"] = r["flop_per_s"] / pk["fp32"]
            r["fraction_of_bf16_peak"] = r["flop_per_s"] / pk["bf16"]
            if r.get("matmul_flops_counted"):  # the bound by the peak of the row's own precision
                r["precision"] = row_precision(impl)
                r["matmul_bound_s"] = r["matmul_flops_counted"] / pk[r["precision"]]
                r["counted_fraction_of_peak"] = r["matmul_bound_s"] / r["step_s"]
                if "framework" in rows:
                    r["ceiling_vs_framework"] = rows["framework"]["step_s"] / r["matmul_bound_s"]
            for base in ("framework", "literal"):
                if base in rows:
                    r[f"speedup_vs_{base}"] = rows[base]["step_s"] / r["step_s"]
                    r[f"cpu_speedup_vs_{base}"] = rows[base]["cpu_s_per_step"] / r["cpu_s_per_step"]


def print_table(result: dict) -> None:
    pk = result["matmul_peak_flops"]
    print(f"\ndevice {result['device']} ({result.get('cuda_device') or result['processor']}), torch "
          f"{result['torch']}, {result['threads']} threads, load {result['loadavg_start']} → "
          f"{result['loadavg_end']}")
    print(f"matmul peak {MATMUL_SHAPE}: fp32 {pk['fp32'] / 1e9:.0f} GFLOP/s, bf16 {pk['bf16'] / 1e9:.0f} GFLOP/s")
    print("GFLOP/s and %pk: the paper's FLOP count per step; mm GFLOP: products counted as run; %own: their "
          "time at the row's own peak over the step; ceiling: framework step / that time (the most this row "
          "could gain at its precision on this device)")
    hdr = (f"{'scenario':8} {'implementation':20} {'step ms':>8} {'cpu ms':>8} {'kpts/s':>8} {'GFLOP/s':>8} "
           f"{'%fp32pk':>7} {'%bf16pk':>7} {'mm GFLOP':>8} {'%own':>5} {'ceiling':>7} {'×frame':>6} {'×lit':>6} "
           f"{'mem MiB':>8}")
    print(hdr)
    print("-" * len(hdr))
    for sc, rows in result["scenarios"].items():
        for impl, r in rows.items():
            mem = r.get("memory", {}).get("peak_mib")
            print(f"{sc:8} {impl:20} {1e3 * r['step_s']:8.1f} {1e3 * r['cpu_s_per_step']:8.1f} "
                  f"{r['points_per_s'] / 1e3:8.1f} {r['flop_per_s'] / 1e9:8.1f} "
                  f"{100 * r['fraction_of_fp32_peak']:7.1f} {100 * r['fraction_of_bf16_peak']:7.1f} "
                  f"{(r.get('matmul_flops_counted') or float('nan')) / 1e9:8.1f} "
                  f"{100 * r.get('counted_fraction_of_peak', float('nan')):5.0f} "
                  f"{r.get('ceiling_vs_framework', float('nan')):7.2f} "
                  f"{r.get('speedup_vs_framework', float('nan')):6.2f} {r.get('speedup_vs_literal', float('nan')):6.2f} "
                  f"{'-' if mem is None else round(mem):>8}")
    for q in result.get("quality", []):
        print(f"quality {q['boundary']} {q['precision']} {q['steps']} steps: mass area {q.get('mass_area')} "
              f"(vs fp32 {q.get('mass_area_vs_fp32')}), mesh area {q.get('mesh_area')}")


if __name__ == "__main__":
    main()
