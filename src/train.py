"""Train a neural current: `python src/train.py exp=minimal_trefoil` (see conf/ and the README)."""

import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig

from deepcurrents.cli import canonical_overrides, precheck_overrides, run_reporting_errors
from deepcurrents.validation import validate_run_config

CONFIG_DIR = Path(__file__).resolve().parent.parent / "conf"
# What a bare `python src/train.py` runs: the few-minute disk of `make disk`, not the 10⁵-step default.
BARE_RUN = "exp=disk"
BARE_RUN_NOTE = ("python src/train.py with no arguments runs the short disk (exp=disk: the disk spanning a circle, a "
                 "few minutes on 2 cores). The published experiments: exp=minimal_trefoil, exp=recon_hand, "
                 "exp=hands, ...; python src/train.py exp=does_not_exist lists them all.")


def with_default_run(argv: list[str]) -> list[str]:
    """The arguments a run starts with: `BARE_RUN` when none are given (said on stderr), else argv unchanged."""
    if argv:
        return argv
    print(BARE_RUN_NOTE, file=sys.stderr)
    return [BARE_RUN]


@hydra.main(version_base="1.3", config_path="../conf", config_name="train")
def main(cfg: DictConfig):
    """Train; return `optimized_metric` of the final metrics (what a sweeper such as Optuna minimises)."""
    from deepcurrents.training import train_for_sweep  # torch and Lightning: only once the config has passed

    return run_reporting_errors(train_for_sweep, cfg)


if __name__ == "__main__":
    sys.argv[1:] = canonical_overrides(with_default_run(sys.argv[1:]))
    precheck_overrides(CONFIG_DIR, "train", sys.argv[1:], validate_run_config)
    main()
