"""Shared test helpers: compose the real Hydra configs, shrunk for CPU tests."""

import contextlib
import io
import os
import runpy
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

import deepcurrents.resolvers  # noqa: F401  (the configs' ${run_group:...} and ${loops_of:...})
from deepcurrents.cli import canonical_overrides

CONF_DIR = str(Path(__file__).resolve().parents[1] / "conf")


def pytest_configure(config):
    """Under pytest-xdist (`make test` runs one worker per core) each worker and the processes it starts compute on
    one thread: two workers with torch's default of one thread per core would each fight the other for both."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        os.environ["OMP_NUM_THREADS"] = "1"
        import torch

        torch.set_num_threads(1)


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist the `long` tests go first (in their order, a module's together): the workers take the
    longest units first and end together, instead of one finishing a long test while the other waits."""
    if not os.environ.get("PYTEST_XDIST_WORKER"):  # the workers' order is the one the scheduler deals out
        return
    items.sort(key=lambda item: item.get_closest_marker("long") is None)  # stable: False (long) first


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
TINY_SHAPE_SPACE = ["exp=hands", "debug=tiny", "mesh.resolution=24", "trainer.max_steps=2", "eval.heldout_shapes=[3]",
                    "eval.fit_steps=3", "eval.code_usage_pairs=[[0,1]]"]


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


@dataclass
class ScriptResult:
    """What a script run reports: like `subprocess.CompletedProcess` with text output."""

    returncode: int
    stdout: str
    stderr: str


def run_script_in_process(script: str, *args: str) -> ScriptResult:
    """`python src/<script> args...` run in this process as `__main__` (runpy): the script's own code path, without
    a new interpreter's seconds of imports. For refusals, which end before any run starts; one subprocess test per
    entry point keeps the real exit status and stderr contract. An uncaught exception is returned as status 1 with
    its traceback on stderr, as the interpreter would print it."""
    repo = Path(CONF_DIR).parent
    path = repo / "src" / script
    out, err = io.StringIO(), io.StringIO()
    argv, syspath, cwd = sys.argv[:], sys.path[:], os.getcwd()
    sys.argv = [str(path), *args]
    os.chdir(repo)  # where the subprocess tests run the scripts
    code = 0
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                runpy.run_path(str(path), run_name="__main__")
            except SystemExit as e:
                code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
                if e.code is not None and not isinstance(e.code, int):
                    print(e.code, file=sys.stderr)
            except Exception:  # noqa: BLE001 - reported as the interpreter would, for the test to see
                code = 1
                traceback.print_exc()
    finally:
        sys.argv, sys.path[:] = argv, syspath
        os.chdir(cwd)
    return ScriptResult(code, out.getvalue(), err.getvalue())


def assert_refused_in_one_line(cases) -> None:
    """Each (argv with the script first, expected text) exits non-zero with one stderr line holding the text and no
    traceback. Each script's first case runs as a real subprocess (the exit status and stderr a shell sees), its
    others in this process (`run_script_in_process`)."""
    import subprocess

    repo = Path(CONF_DIR).parent
    seen = set()
    for argv, expected in cases:
        script = Path(argv[0]).name
        if script not in seen:
            seen.add(script)
            r = subprocess.run([sys.executable, str(repo / "src" / script), *argv[1:]], cwd=repo, capture_output=True,
                               text=True, timeout=300, check=False)
        else:
            r = run_script_in_process(script, *argv[1:])
        assert r.returncode != 0 and expected in r.stderr, (argv, r.stderr[-800:])
        assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, (argv, r.stderr)
