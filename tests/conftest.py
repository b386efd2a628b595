"""Shared test helpers: compose the real Hydra configs, shrunk for CPU tests."""

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

import deepcurrents.resolvers  # noqa: F401  (the configs' ${run_group:...} and ${loops_of:...})
from deepcurrents.cli import canonical_overrides

CONF_DIR = str(Path(__file__).resolve().parents[1] / "conf")

# Overrides that make any run fit a CPU test: no wandb, quick meshing, few mass samples.
CPU_TEST_OVERRIDES = ["logger=none", "trainer.accelerator=cpu", "trainer.enable_progress_bar=false",
                      "mesh.resolution=48", "mesh.mass_samples=16384"]


def compose_config(overrides, output_dir, config_name="train"):
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return compose(config_name, overrides=[*CPU_TEST_OVERRIDES, f"paths.output_dir={output_dir}",
                                                     *canonical_overrides(overrides)])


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


# A shape space trained for 2 steps on 3 hands with a tiny network (seconds): for the tools that read checkpoints.
# debug=tiny's mesh resolution is restated: CPU_TEST_OVERRIDES (command-line overrides) would replace it.
TINY_SHAPE_SPACE = ["exp=hands", "debug=tiny", "mesh.resolution=24", "trainer.max_steps=2", "data.heldout_shapes=[3]",
                    "data.fit_steps=3", "data.code_usage_pairs=[[0,1]]"]


@pytest.fixture(scope="session")
def tiny_shape_space_ckpt(tmp_path_factory):
    """checkpoints/last.ckpt of a `TINY_SHAPE_SPACE` run (skips without data/prepared/hands)."""
    import torch

    repo = Path(CONF_DIR).parent
    if not (repo / "data" / "prepared" / "hands" / "manifest.json").is_file():
        pytest.skip("data/prepared/hands missing: run `python -m data_prep` (make prep)")
    from deepcurrents.training import train

    run = tmp_path_factory.mktemp("tiny_shape_space") / "run"
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        train(compose_config([f"paths.root_dir={repo}", *TINY_SHAPE_SPACE], run))
    finally:
        torch.set_num_threads(n)
    return run / "checkpoints" / "last.ckpt"
