"""A Markdown table of time-to-quality results: each configuration's metric at each evaluation time.

    python -m deepcurrents.benchmark.ttq_table bench_results/ttq_hand0_*.json [--metric chamfer_target_to_recon]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from deepcurrents.benchmark.time_to_quality import CASES


def table(results: list[dict], metric: str | None = None) -> str:
    """Rows: configurations (of every file); columns: the evaluation points (training seconds, step)."""
    case = results[0]["case"]
    metric = metric or CASES[case]["metrics"][0]
    mc = results[0]["machine"]
    title = (f"**{case}**, {metric} against training seconds (step in brackets); {mc['cpu']}, "
             f"AMX {'yes' if mc['amx_bf16'] else 'no'}, {results[0]['threads_per_run']} thread(s) per run, "
             f"{results[0]['jobs']} run(s) at a time")
    lines = [title, "",
             "| configuration | " + " | ".join(f"point {i + 1}" for i in range(max(
                 len(r.get("points", [])) for res in results for r in res["runs"]))) + " |"]
    lines.append("|---|" + "---|" * (lines[-1].count("|") - 2))
    for res in results:
        for r in res["runs"]:
            cells = []
            for p in r.get("points", []):
                v = p.get(metric)
                cells.append(f"{v:.4g} ({p['train_seconds']:.0f} s, {p['step']})" if v is not None else "—")
            lines.append(f"| {r['config']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", type=Path)
    ap.add_argument("--metric", default=None)
    a = ap.parse_args(argv)
    print(table([json.loads(f.read_text()) for f in a.files], a.metric))


if __name__ == "__main__":
    main()
