"""Train a neural current: `python src/train.py +exp=minimal_trefoil` (see conf/ and the README)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the package lives beside this script

import hydra
from omegaconf import DictConfig

from deepcurrents.cli import precheck_overrides, run_reporting_errors
from deepcurrents.training import train_for_sweep, validate_run_config

CONFIG_DIR = Path(__file__).resolve().parent.parent / "conf"


@hydra.main(version_base="1.3", config_path="../conf", config_name="train")
def main(cfg: DictConfig):
    """Train; return `optimized_metric` of the final metrics (what a sweeper such as Optuna minimises)."""
    return run_reporting_errors(train_for_sweep, cfg)


if __name__ == "__main__":
    precheck_overrides(CONFIG_DIR, "train", sys.argv[1:], validate_run_config)
    main()
