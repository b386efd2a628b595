"""Where the repository is, for the tools that write into it (benchmarks → bench_results/, docs figures)."""

from pathlib import Path

# src/deepcurrents/paths.py → the repository root (an editable install; a wheel has no repository around it).
REPO_ROOT = Path(__file__).resolve().parents[2]
