"""Table and picture grid of a reconstruction multirun (e.g. the §5.4 ablation, sweeps/ablation_recon.yaml).

    python src/ablation_table.py multirun/recon_ablation/<time>

Reads every job folder <dir>/<n>/ (its Hydra overrides and surface/metrics.json), writes <dir>/ablation.csv,
<dir>/ablation.md (one row per job, named by its overrides) and <dir>/ablation.png (each job's
comparison.png, one per row). A job that failed or has not finished appears with its status, not silently.
"""

import sys
from pathlib import Path

from deepcurrents.cli import run_script
from deepcurrents.errors import ConfigError

USAGE = "python src/ablation_table.py multirun/recon_ablation/<time>"


def main(argv: list[str]) -> list[dict]:
    if len(argv) != 1:
        raise ConfigError(f"give one multirun folder; usage: {USAGE}")
    from deepcurrents.ablation_table import ablation_table

    return ablation_table(Path(argv[0]))


if __name__ == "__main__":
    run_script(main, sys.argv[1:], __doc__)
