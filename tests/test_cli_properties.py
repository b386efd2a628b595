"""Every entry point refuses bad input with one line and leaves nothing that looks finished.

Property tests draw argument values (negative, zero, huge, non-finite, wrong type, empty, garbage and missing
files) for the entry scripts and check the one contract: the script either finishes (exit 0, strict-JSON
metrics) or exits 2 with a single `error: ...` line naming the key or the file, never a traceback.

- train.py's values: in process, every drawn override is composed, validated and built (data, network,
  objective) as `src/train.py` does before training: it must build or be refused by a `DeepCurrentsError`
  naming the key (TRAIN_COMPOSE_EXAMPLES); a few drawn runs go through the real command line as subprocesses
  (CLI_PROPERTY_EXAMPLES, default 3, without shrinking: each example is a process).
- the checkpoint tools (evaluate, interpolate, fit_shape), in process (TOOL_EXAMPLES each). The fixture's
  checkpoint is a minimal surface, so interpolate and fit_shape are exercised up to the checkpoint check
  (their shape-space paths are tested in tests/test_shape_space.py).
- `pytest -m slow` runs the long profile of both.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

# one worker runs this module: its module-scoped fixtures train once (pytest-xdist --dist loadgroup);
# a long unit, started first
pytestmark = [pytest.mark.xdist_group("cli_properties"), pytest.mark.long]

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

TRAIN_EXAMPLES = int(os.environ.get("CLI_PROPERTY_EXAMPLES", "3"))
TRAIN_COMPOSE_EXAMPLES = 20
# Memory the in-process builds may believe they have: drawn sizes that pass are built in this process, one after
# another, and the test must not take the CI machine's memory (it was OOM-killed once with the real figure).
TEST_MEMORY_BYTES = 2 * 2**30
TOOL_EXAMPLES = 25
LONG_EXAMPLES = 60
# Each example of a subprocess property is a whole process: a failure is reported as drawn, not shrunk.
NO_SHRINK = (Phase.explicit, Phase.reuse, Phase.generate)
TINY = ["logger=none", "model=tiny", "trainer.max_steps=2", "data.points_per_step=64", "mesh.resolution=16",
        "mesh.mass_samples=0", "trainer.enable_progress_bar=false", "callbacks.checkpoint.every_n_train_steps=1"]
# A drawn value that is valid but large (trainer.max_steps=1347974) makes a real run: the budget ends it.
BUDGET = ["budget.train_seconds=10"]


def _strict_json(path: Path):
    def refuse(name):
        raise ValueError(f"{path}: non-standard JSON constant {name}")
    return json.loads(path.read_text(), parse_constant=refuse)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A trained tiny checkpoint and a zoo of files that are not what they claim."""
    d = tmp_path_factory.mktemp("cli_files")
    run = d / "run"
    r = subprocess.run([sys.executable, str(ROOT / "src" / "train.py"), *TINY, f"hydra.run.dir={run}"],
                       capture_output=True, text=True, cwd=ROOT, timeout=300, check=False)
    assert r.returncode == 0, r.stderr[-2000:]
    (d / "random.ckpt").write_bytes(os.urandom(4096))
    (d / "empty.ckpt").write_bytes(b"")
    good = (run / "checkpoints" / "last.ckpt").read_bytes()
    (d / "truncated.ckpt").write_bytes(good[: len(good) // 3])
    (d / "random.txt").write_bytes(os.urandom(512))
    (d / "folder.ckpt").mkdir()
    return {"ckpt": run / "checkpoints" / "last.ckpt", "garbage": [d / "random.ckpt", d / "empty.ckpt",
            d / "truncated.ckpt", d / "random.txt", d / "folder.ckpt", d / "missing.ckpt"], "dir": d}


# Values a new user might type: numbers of every size and sign, non-finite ones, other types, nothing.
WEIRD_NUMBERS = ["-3", "0", "1", "7", "16", "1e400", "-1e-300", "nan", "inf", "-inf", "1000000000", "2.5", "-0"]
WEIRD_TEXT = ["", "abc", "true", "[1,2]", "null", "0x10", " ", "é", "16,32"]


def values():
    # no NUL (no process argument can hold one) and no lone surrogates (not text)
    text = st.text(st.characters(blacklist_characters="\x00", blacklist_categories=("Cs",)), max_size=5)
    return st.one_of(st.sampled_from(WEIRD_NUMBERS + WEIRD_TEXT), st.integers(-10**12, 10**12).map(str), text)


def _run_in_process(fn, argv, doc=""):
    """(exit code, stderr, result) of a key=value script's entry run in this process."""
    from deepcurrents.cli import run_script

    err = io.StringIO()
    code, result = 0, None
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            result = run_script(fn, argv, doc)
        except SystemExit as e:
            code = e.code
    return code, err.getvalue(), result


def _assert_contract(code, stderr, argv):
    if code == 0:
        return
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert code == 2, (argv, code, stderr[-1500:])
    assert "Traceback" not in stderr, (argv, stderr[-1500:])
    assert len(lines) == 1 and lines[0].startswith("error: "), (argv, stderr[-1500:])
    keys = [a.partition("=")[0] for a in argv] + [a.partition("=")[2] for a in argv]
    assert any(k and k in lines[0] for k in keys) or "usage" in lines[0], (argv, lines[0])


TOOLS = {
    "evaluate": ("resolution", "prune_delta", "trim_outside_boundary", "mass_samples", "adaptive", "prune_relative"),
    "interpolate": ("a", "b", "grid", "resolution", "loop", "scales", "view"),
    "fit_shape": ("index", "steps", "lr", "resolution"),
}


def _tool(name):
    """The entry function of src/<name>.py (loaded from its file: the script names are not package names)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"_entry_{name}", ROOT / "src" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, name)


def _check_tool(files, data, name):
    fn = _tool(name)
    ckpt = data.draw(st.sampled_from([files["ckpt"], *files["garbage"]]), label="ckpt")
    keys = data.draw(st.lists(st.sampled_from(TOOLS[name]), unique=True, max_size=3), label="keys")
    argv = [f"ckpt={ckpt}", *(f"{k}={data.draw(values(), label=k)}" for k in keys)]
    if name != "interpolate":  # keep the successful evaluations quick and inside the test's folder
        argv.append(f"out={files['dir'] / 'out'}")
    if name == "evaluate" and data.draw(st.booleans(), label="small grid"):
        argv = [a for a in argv if not a.startswith("resolution=")] + ["resolution=16"]
    code, stderr, _ = _run_in_process(fn, argv)
    _assert_contract(code, stderr, argv)
    if code == 0 and name == "evaluate":
        _strict_json(files["dir"] / "out" / "metrics.json")


@pytest.mark.parametrize("name", list(TOOLS))
@settings(max_examples=TOOL_EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_checkpoint_tools_finish_or_refuse_in_one_line(files, name, data):
    _check_tool(files, data, name)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(TOOLS))
@settings(max_examples=LONG_EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_checkpoint_tools_long_profile(files, name, data):
    _check_tool(files, data, name)


TRAIN_KEYS = ("trainer.max_steps", "data.points_per_step", "model.width", "model.hidden_layers", "optimizer.lr",
              "mesh.resolution", "num_threads", "boundary.radius", "budget.train_seconds", "seed",
              "model.encoding.sigma", "data.domain", "scheduler.gamma", "ckpt_path", "boundary.path", "nokey",
              "boundary.n", "mesh.mass_samples", "mesh.prune_delta", "model.encoding.num_frequencies",
              "callbacks.checkpoint.every_n_train_steps", "budget.eval_at_seconds", "model.activation")


def _draw_train_override(files, data):
    """(key, value, extra overrides): one drawn train.py override (a file for the path keys)."""
    key = data.draw(st.sampled_from(TRAIN_KEYS), label="key")
    if key in ("ckpt_path", "boundary.path"):
        value = str(data.draw(st.sampled_from(files["garbage"] + [files["ckpt"]]), label="file"))
    else:
        value = data.draw(values(), label="value")
    return key, value, (["boundary=file"] if key == "boundary.path" else [])


def _check_composed(files, data, tmp_path):
    """One drawn override, composed / validated / built in process as train.py does before its first step."""
    from conftest import compose_config
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from deepcurrents.cli import hydra_error_line, user_error_in
    from deepcurrents.training import build

    key, value, extra = _draw_train_override(files, data)
    try:
        cfg = compose_config([*TINY, *extra, f"{key}={value}"], tmp_path)
    except (HydraException, OmegaConfBaseException) as e:  # train.py prints these as one line
        line = hydra_error_line(e)
        assert "\n" not in line and line.strip(), (key, value, str(e))
        return
    from deepcurrents.utils import memory

    real = memory.available_memory_bytes
    memory.available_memory_bytes = lambda: TEST_MEMORY_BYTES  # a drawn size that passes builds at most this much
    try:
        build(cfg)
    except Exception as raised:  # noqa: BLE001 - what train.py would print, or a bug
        e = user_error_in(raised)  # the project's error, unwrapped from Hydra's InstantiationException as train.py does
        assert e is not None, (key, value, repr(raised))
        line = str(e).splitlines()[0]
        assert len(str(e).splitlines()) == 1, (key, value, str(e))
        assert key in line or (value.strip() and value.strip() in line) or key.split(".")[-1] in line, (key, value, line)
    finally:
        memory.available_memory_bytes = real


@settings(max_examples=TRAIN_COMPOSE_EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_every_drawn_train_value_builds_or_is_refused_naming_its_key(files, tmp_path, data):
    _check_composed(files, data, tmp_path)


@pytest.mark.slow
@settings(max_examples=10 * TRAIN_COMPOSE_EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_drawn_train_values_long_profile(files, tmp_path, data):
    _check_composed(files, data, tmp_path)


def _check_train(files, data, tmp_path):
    key, value, extra = _draw_train_override(files, data)
    arg = f"{key}={value}"
    out = tmp_path / f"run{time.monotonic_ns()}"
    r = subprocess.run([sys.executable, str(ROOT / "src" / "train.py"), *TINY, *BUDGET, *extra, arg,
                        f"hydra.run.dir={out}"],
                       capture_output=True, text=True, cwd=ROOT, timeout=300, check=False)
    if r.returncode == 0:
        metrics = _strict_json(out / "metrics.json")
        # the one non-finite result a finished run may report: the distances of an empty surface (a δ that prunes
        # everything, a current without a level set), null in strict JSON, named, and warned about (in Hydra's job
        # log, which is written to stdout)
        if "nonfinite" in metrics:
            assert metrics["mesh_faces"] == 0 and "extracted surface is empty" in r.stdout + r.stderr, (arg, metrics)
            assert all(k.split("=")[0] in ("mean_distance", "max_distance") for k in metrics["nonfinite"]), metrics
        assert not (out / "error.txt").exists()
        return
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("error: ")]
    assert r.returncode == 2 and "Traceback" not in r.stderr, (arg, r.returncode, r.stderr[-1500:])
    # one error line, the last thing printed (a failure after training started follows Lightning's log lines)
    assert len(errors) == 1 and lines[-1] == errors[0], (arg, r.stderr[-1500:])
    assert key in errors[0] or (value and value.strip() and value.strip() in errors[0]), (arg, errors[0])
    assert not (out / "metrics.json").exists()  # a refused run leaves no result that looks finished


@settings(max_examples=TRAIN_EXAMPLES, deadline=None, phases=NO_SHRINK,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_train_finishes_or_refuses_in_one_line(files, tmp_path, data):
    _check_train(files, data, tmp_path)


@pytest.mark.slow
@settings(max_examples=LONG_EXAMPLES, deadline=None, phases=NO_SHRINK,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_train_long_profile(files, tmp_path, data):
    _check_train(files, data, tmp_path)


def test_a_non_utf8_path_is_one_line(tmp_path):
    """A boundary path that is not valid UTF-8 (as a shell passes raw bytes): Hydra's override parser refuses the
    unquoted value; train.py reports that as one line naming the override."""
    bad = os.fsencode(str(tmp_path)) + b"/loop\xff.txt"
    r = subprocess.run([sys.executable, os.fsencode(str(ROOT / "src" / "train.py")), *map(os.fsencode, TINY),
                        b"boundary=file", b"boundary.path=" + bad, os.fsencode(f"hydra.run.dir={tmp_path / 'run'}")],
                       capture_output=True, cwd=ROOT, timeout=300, check=False)
    err = r.stderr.decode(errors="replace")
    assert r.returncode == 2 and "Traceback" not in err, err[-1500:]
    assert err.strip().startswith("error: ") and "loop" in err and len(err.strip().splitlines()) == 1, err


def test_a_refused_value_creates_no_run_folder(tmp_path):
    """Values are checked when the config is composed: nothing is created for a run that cannot start."""
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, str(ROOT / "src" / "train.py"), *TINY, "model.width=0", f"hydra.run.dir={out}"],
                       capture_output=True, text=True, cwd=ROOT, timeout=300, check=False)
    assert r.returncode == 2 and r.stderr.strip().splitlines()[-1] == "error: model.width=0: must be a positive integer", \
        r.stderr
    assert not out.exists()


def test_an_evaluation_key_named_where_it_was_is_refused_with_where_it_is(tmp_path):
    """The evaluation settings left `data:` for `eval:`: the old key is one line naming the new one, no folder."""
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, str(ROOT / "src" / "train.py"), "exp=hands", "data.heldout_shapes=[97]",
                        f"hydra.run.dir={out}"], capture_output=True, text=True, cwd=ROOT, timeout=300, check=False)
    expected = ("error: data.heldout_shapes is now eval.heldout_shapes (the evaluation's settings left data:); use "
                "eval.heldout_shapes=[97]")
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [expected], r.stderr
    assert not out.exists()


def test_a_run_refused_by_its_data_leaves_no_folder_and_one_that_fails_after_starting_writes_error_txt(tmp_path):
    """A refusal past composition but before the run writes anything (here: a boundary outside U, found when the
    datamodule is built) leaves no run folder; a failure once training has started (a loss weight that makes
    every loss non-finite) leaves error.txt with the one line, and the results collector lists it as failed."""
    refused = tmp_path / "nested" / "refused"
    r = subprocess.run([sys.executable, str(ROOT / "src" / "train.py"), *TINY, "boundary.radius=5",
                        f"hydra.run.dir={refused}"], capture_output=True, text=True, cwd=tmp_path, timeout=300,
                       check=False)
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [r.stderr.strip().splitlines()[-1]], r.stderr
    assert "outside data.domain" in r.stderr and not (tmp_path / "nested").exists()
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, str(ROOT / "src" / "train.py"), *TINY, "trainer.max_steps=40",
                        "+loss_weights.current=1e300", f"hydra.run.dir={out}"], capture_output=True, text=True, cwd=ROOT,
                       timeout=300, check=False)
    assert r.returncode == 2 and "non-finite loss" in r.stderr, r.stderr[-1500:]
    assert "non-finite loss" in (out / "error.txt").read_text()
    assert not (out / "metrics.json").exists()
    from deepcurrents.results import FAILED, read_run

    row = read_run(out)
    assert row["status"] == FAILED and "non-finite loss" in row["error"]


def test_sigkill_mid_evaluation_leaves_nothing_that_looks_finished(files, tmp_path):
    """evaluate.py killed while it meshes: its output folder holds no metrics, mesh or picture (at most hidden
    partial files), so the killed evaluation cannot pass for a finished one."""
    out = tmp_path / "eval"
    proc = subprocess.Popen([sys.executable, str(ROOT / "src" / "evaluate.py"), f"ckpt={files['ckpt']}",
                             "resolution=256", "mass_samples=2000000", f"out={out}"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    line = proc.stdout.readline()  # "…: a checkpoint of a … run; evaluating into …" is printed before meshing
    assert "evaluating into" in line, line
    time.sleep(1.0)
    assert proc.poll() is None, "the evaluation finished before it could be killed; raise its resolution"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = [p.name for p in out.rglob("*") if p.is_file() and not p.name.startswith(".")] if out.exists() else []
    assert finished == [], finished


def test_a_partial_write_never_replaces_a_finished_file(tmp_path):
    """The atomic writers: an exception while writing leaves the previous file and no partial one."""
    from deepcurrents.utils.atomic import atomic_path, write_metrics_json

    path = tmp_path / "metrics.json"
    write_metrics_json(path, {"a": 1.0, "b": float("nan")})
    assert _strict_json(path) == {"a": 1.0, "b": None, "nonfinite": ["b=nan"]}
    with pytest.raises(RuntimeError), atomic_path(path) as tmp:
        tmp.write_text('{"a": ')
        raise RuntimeError("killed while writing")
    assert _strict_json(path)["a"] == 1.0 and [p.name for p in tmp_path.iterdir()] == ["metrics.json"]


def test_an_evaluation_that_fails_between_its_files_writes_no_metrics(tmp_path, monkeypatch):
    """metrics.json is the evaluation's last file, its mark of completion: a failure after the mesh is written
    (here the picture) leaves a complete mesh.ply and no metrics.json."""
    from deepcurrents.evaluation import minimal as evaluation
    from deepcurrents.geometry.curves import Boundary
    from deepcurrents.models.field import build_field
    from deepcurrents.models.fourier import RandomFourierFeatures

    def broken_picture(*args, **kwargs):
        raise OSError("disk full while drawing")

    monkeypatch.setattr(evaluation, "render_surface", broken_picture)
    field = build_field(RandomFourierFeatures(3, 16, 2.0, seed=0), 16, 1, "softplus")
    with pytest.raises(OSError, match="disk full"):
        evaluation.evaluate_surface(field, Boundary.from_config("circle"), out_dir=tmp_path, resolution=16,
                                    mass_samples=0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mesh.ply"]
    import trimesh

    assert len(trimesh.load(tmp_path / "mesh.ply", process=False).faces) > 0


def test_only_a_folder_holding_hydra_files_alone_is_discarded(tmp_path):
    from deepcurrents.cli import discard_hydra_folder

    def job(name, *files):
        d = tmp_path / "outputs" / name
        (d / ".hydra").mkdir(parents=True)
        (d / ".hydra" / "config.yaml").write_text("a: 1\n")
        for f in files:
            (d / f).write_text("x")
        return d

    kept = job("kept", "train.log", "config.yaml")  # a file of the run's own: the folder stays whole
    assert not discard_hydra_folder(kept, cwd=tmp_path) and (kept / "config.yaml").exists()
    gone = job("gone", "train.log")
    assert discard_hydra_folder(gone, cwd=tmp_path) and not gone.exists() and (tmp_path / "outputs").is_dir()
    assert not discard_hydra_folder(tmp_path, cwd=tmp_path) and tmp_path.is_dir()  # never the working folder
    only = tmp_path / "a" / "b"
    (only / ".hydra").mkdir(parents=True)
    assert discard_hydra_folder(only, cwd=tmp_path) and not (tmp_path / "a").exists()  # empty parents go too
