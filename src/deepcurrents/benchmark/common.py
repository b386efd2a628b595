"""What every benchmark shares: where results go, the machine they were measured on, one argument parser with
`--out`, and one atomic JSON writer (a killed benchmark leaves no half-written result)."""

from __future__ import annotations

import argparse
import json
import os
import platform
from pathlib import Path

from deepcurrents.paths import REPO_ROOT

# Every benchmark writes its JSON (and PNGs) here unless told otherwise (`make bench`'s results, in git).
RESULTS_DIR = REPO_ROOT / "bench_results"


def machine() -> dict:
    """What the figures depend on: CPU model and flags that matter (AMX), cores, torch."""
    import torch

    from deepcurrents.models.field import _cpu_has_amx_bf16

    cpu = ""
    try:
        cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                    if line.startswith("model name")), "")
    except OSError:
        pass
    return {"cpu": cpu or platform.processor(), "amx_bf16": _cpu_has_amx_bf16(), "cores": os.cpu_count(),
            "torch": torch.__version__, "loadavg_start": list(os.getloadavg())}


def benchmark_parser(doc: str, full_doc: bool = False, out_help: str = "where the results go") -> argparse.ArgumentParser:
    """An argument parser described by the module docstring (its first line, or all of it), with `--out`."""
    if full_doc:
        ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    else:
        ap = argparse.ArgumentParser(description=(doc or "").strip().splitlines()[0])
    ap.add_argument("--out", type=Path, default=RESULTS_DIR, help=out_help)
    return ap


def write_result(path: str | Path, result, indent: int = 2) -> Path:
    """`result` as JSON at `path` (folders created, written atomically)."""
    from deepcurrents.utils.atomic import write_text_atomic

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(path, json.dumps(result, indent=indent))
    return path
