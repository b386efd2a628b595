"""The one contract of every entry point, drawn: bad input is one `error:` line, exit status 2, and nothing written.

Hypothesis draws argument values (numbers of every size and sign, non-finite ones, other types, text, missing and
wrong files) for the stitching scripts, the viewer, the result tools and data_prep; each run goes through the
script's own `__main__` in this process (`conftest.run_script_in_process`). The folders a script may be pointed
at are files, missing folders, empty folders and runs of another application, so no drawn run can start work:
each must refuse, name what it refuses, and leave the folder tree as it was. The checkpoint tools and train.py
have the same property in tests/test_cli_properties.py.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from conftest import run_script_in_process
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_cli_properties import WEIRD_NUMBERS, WEIRD_TEXT, values

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = 12


def _tree(folder: Path) -> set[tuple[str, int]]:
    """Every file and folder under `folder` with its size (what a script could have written or changed)."""
    return {(str(p.relative_to(folder)), p.stat().st_size if p.is_file() else -1) for p in folder.rglob("*")}


@pytest.fixture(scope="module")
def places(tmp_path_factory):
    """Paths a user might give where a run folder, a multirun or a checkpoint is expected, none of them right."""
    d = tmp_path_factory.mktemp("places")
    (d / "empty").mkdir()
    (d / "a_file.txt").write_text("not a folder\n")
    other = d / "minimal_run"  # a run of another application: a config without a body part's keys
    other.mkdir()
    (other / "config.yaml").write_text("task_name: demo\ndata:\n  _target_: deepcurrents.data.minimal."
                                       "MinimalSurfaceData\nmesh:\n  resolution: 16\n")
    broken = d / "broken_run"
    broken.mkdir()
    (broken / "config.yaml").write_text("{not: [yaml")
    job = d / "sweep" / "0"  # a multirun whose one job has unreadable metrics
    (job / "surface").mkdir(parents=True)
    (job / "surface" / "metrics.json").write_text("{not json")
    (job / "config.yaml").write_text("task_name: x\n")
    return d


def _folders(places: Path):
    return st.sampled_from([places / "empty", places / "a_file.txt", places / "minimal_run", places / "broken_run",
                            places / "missing", places / "a_file.txt" / "below"])


def _assert_refused(result, argv, places: Path, before: set) -> None:
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert result.returncode == 2, (argv, result.returncode, result.stderr[-1500:])
    assert "Traceback" not in result.stderr and len(lines) == 1 and lines[0].startswith("error: "), \
        (argv, result.stderr[-1500:])
    words = [w for a in argv for w in a.partition("=")[::2] if w] + ["usage"]
    assert any(w in lines[0] for w in words), (argv, lines[0])
    assert _tree(places) == before, (argv, _tree(places) ^ before)


# script: (the key naming its input folder, its other keys)
STITCHING = {
    "assemble.py": ("runs", ("out", "samples")),
    "blend_bodies.py": ("spaces", ("a", "b", "bodies", "resolution", "out", "samples")),
    "edit_body.py": ("spaces", ("body", "resolution", "seam", "scale", "turn", "tilt", "shift", "towards", "t", "out",
                                "samples")),
}


@pytest.mark.parametrize("script", list(STITCHING))
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_the_stitching_scripts_refuse_in_one_line_and_write_nothing(places, script, data):
    folder_key, keys = STITCHING[script]
    chosen = data.draw(st.lists(st.sampled_from(keys), unique=True, max_size=3), label="keys")
    argv = [f"{folder_key}={data.draw(_folders(places), label='folder')}",
            *(f"{k}={data.draw(values(), label=k)}" for k in chosen)]
    if script == "edit_body.py" and "seam" not in chosen:
        argv.append("seam=forearms_R-hands_R")
    if "out" in chosen:  # an output folder inside the watched tree: it must not appear either
        argv = [a for a in argv if not a.startswith("out=")] + [f"out={places / 'out'}"]
    before = _tree(places)
    _assert_refused(run_script_in_process(script, *argv), argv, places, before)


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_the_viewer_refuses_bad_options_and_checkpoints_before_it_serves(places, data):
    """Drawn options with a checkpoint that is not one: refused before any import of the viewer or any port."""
    keys = data.draw(st.lists(st.sampled_from(["host", "port", "coarse", "fine", "out"]), unique=True, max_size=3),
                     label="keys")
    ckpt = data.draw(st.sampled_from([places / "a_file.txt", places / "missing.ckpt", places / "empty"]), label="ckpt")
    argv = [f"ckpt={ckpt}", *(f"{k}={data.draw(values(), label=k)}" for k in keys)]
    before = _tree(places)
    _assert_refused(run_script_in_process("view.py", *argv), argv, places, before)


@pytest.mark.parametrize("value", ["0", "-1", "100000", "257", "abc", "2.5", "nan"])
def test_the_viewer_bounds_its_resolutions(places, value):
    """fine= and coarse= beyond the page's control (or not counts) are refused before the checkpoint is read."""
    for key in ("fine", "coarse"):
        r = run_script_in_process("view.py", f"ckpt={places / 'missing.ckpt'}", f"{key}={value}")
        assert r.returncode == 2 and r.stderr.strip() == f"error: {key}={value!r}: must be an integer in [8, 256]"


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_the_result_tools_refuse_before_writing(places, data):
    """collect_results with a metric, plot or grouping the runs may not have, or no runs; ablation_table without
    a multirun: each finishes (a run of another kind is still a run to list) or refuses with nothing written."""
    tool = data.draw(st.sampled_from(["collect_results.py", "ablation_table.py"]), label="tool")
    folder = data.draw(_folders(places), label="folder")
    if tool == "collect_results.py":
        flags = data.draw(st.lists(st.sampled_from(["--metrics", "--plot", "--x", "--group-by"]), unique=True,
                                   max_size=2), label="flags")
        argv = [str(folder), "--out", str(places / "r"), *(x for f in flags for x in (f, data.draw(
            st.sampled_from(WEIRD_TEXT[1:] + WEIRD_NUMBERS), label=f)))]
    else:
        argv = data.draw(st.sampled_from([[], [str(folder)], [str(folder), str(folder)]]), label="argv")
    before = _tree(places)
    r = run_script_in_process(tool, *argv)
    if r.returncode == 0:
        return
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and "Traceback" not in r.stderr, (argv, r.stderr[-1500:])
    assert len(lines) == 1 and lines[0].startswith("error: "), (argv, r.stderr)
    assert _tree(places) == before, (argv, _tree(places) ^ before)


def test_an_ablation_table_shows_a_job_with_unreadable_metrics_as_such(places, tmp_path):
    import shutil

    sweep = tmp_path / "sweep"
    shutil.copytree(places / "sweep", sweep)
    r = run_script_in_process("ablation_table.py", str(sweep))
    assert r.returncode == 0, r.stderr
    assert "metrics.json unreadable" in (sweep / "ablation.md").read_text()


PREP_KEYS = {"out_dir": None, "force": None, "laplacian": None, "contact_sheet_meshes": None, "progress": None,
             "source.n_meshes": None, "source.seed": None, "source.side": None, "source.seam_cut": None,
             "source.pose_scale": None, "source.batch_size": None}


@settings(max_examples=3 * EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_every_drawn_data_prep_value_is_allowed_or_refused_naming_its_key(places, data):
    """conf/prep composed with a drawn value: `check_settings` passes it or refuses it in one line naming the key,
    before anything is read (a value it passes is one the pipeline takes: checked by test_data_prep's runs)."""
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from data_prep.errors import DataPrepError
    from data_prep.settings import check_settings

    key = data.draw(st.sampled_from(sorted(PREP_KEYS)), label="key")
    value = data.draw(st.one_of(values(), st.just(str(places / "a_file.txt"))), label="value")
    try:
        with initialize_config_dir(str(ROOT / "conf" / "prep"), version_base="1.3"):
            cfg = compose("prep", overrides=[f"{key}={value}"])
    except (HydraException, OmegaConfBaseException):
        return  # not an override Hydra can parse: `python -m data_prep` answers it in one line (below)
    try:
        check_settings(cfg)
    except DataPrepError as e:
        assert "\n" not in str(e) and key in str(e), (key, value, str(e))


@pytest.mark.parametrize("argv, expected", [
    (["contact_sheet_meshes=0"], "contact_sheet_meshes=0: must be a positive integer"),
    (["laplacian=bogus"], "laplacian='bogus': must be one of cotangent, intrinsic_delaunay"),
    (["source.n_meshes=abc"], "source.n_meshes='abc': must be a positive integer"),
    (["+source.max_meshes=abc"], "source.max_meshes"),
    (["out_dir=<file>"], "is a file; give a folder"),
    (["categories=[tails]"], "unknown categories ['tails']"),
])
def test_python_m_data_prep_refuses_in_one_line_before_reading_anything(places, argv, expected):
    import subprocess
    import sys

    argv = [a.replace("<file>", str(places / "a_file.txt")) for a in argv]
    before = _tree(places)
    r = subprocess.run([sys.executable, "-m", "data_prep", *argv], cwd=places, capture_output=True, text=True,
                       timeout=300, check=False, env={**os.environ, "PYTHONPATH": str(ROOT)})
    lines = [ln for ln in r.stderr.splitlines() if ln.strip() and "Warp" not in ln]
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: ") and expected in lines[0], \
        (argv, r.stderr)
    assert _tree(places) == before and not (places / "data").exists()
