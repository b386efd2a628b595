"""Shared test helpers: compose the real Hydra configs, shrunk for CPU tests."""

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

CONF_DIR = str(Path(__file__).resolve().parents[1] / "conf")

# Overrides that make any run fit a CPU test: no wandb, quick meshing, few mass samples.
CPU_TEST_OVERRIDES = ["logger=none", "trainer.accelerator=cpu", "trainer.enable_progress_bar=false",
                      "mesh.resolution=48", "mesh.mass_samples=16384"]


def compose_config(overrides, output_dir, config_name="train"):
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return compose(config_name, overrides=[*CPU_TEST_OVERRIDES, f"paths.output_dir={output_dir}", *overrides])


@pytest.fixture
def make_config(tmp_path):
    def _make(overrides=(), name="train"):
        return compose_config(list(overrides), tmp_path, name)
    return _make


@pytest.fixture
def one_thread():
    """torch on one thread for the test: tiny ops on a shared 2-core machine lose more to threading than they gain."""
    import torch

    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)
