"""A whole prepared body (issue 19): data_prep's body config cuts 14 parts of one Anny body whose 13 seams close it up
(the seam table per body), and assembling perfect part "reconstructions" (the prepared parts themselves, as runs)
gives back the body: one closed, manifold, outward surface with χ = 2, no seam gaps and zero Chamfer."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
# A body's parts and the seams that join them: neck, 2 shoulders, 2 elbows, 2 wrists, 2 hips, 2 knees, 2 ankles.
N_PARTS, N_SEAMS = 14, 13


@pytest.fixture(scope="module")
def body_root(tmp_path_factory):
    out = tmp_path_factory.mktemp("body")
    done = subprocess.run([sys.executable, "-m", "data_prep", "--config-name", "body", "source.n_meshes=1",
                           f"out_dir={out}", "progress=false", "contact_sheet_meshes=1"], cwd=ROOT,
                          capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return out


def test_a_body_is_fourteen_parts_joined_by_thirteen_seams_that_close_it(body_root):
    from deepcurrents.stitching.seams import BODY_PARTS, prepared_body
    from deepcurrents.stitching.weld import mesh_report, weld_parts

    table = json.loads((body_root / "seams" / "anny_0000.json").read_text())
    assert sorted(table["parts"]) == sorted(BODY_PARTS) and len(table["parts"]) == N_PARTS
    assert len(table["seams"]) == N_SEAMS and table["open_loops"] == []  # every loop is one seam: nothing open
    names = {s["name"] for s in table["seams"]}
    for side in "RL":
        assert {f"forearms_{side}-hands_{side}", f"arms_{side}-forearms_{side}", f"thighs_{side}-shins_{side}",
                f"shins_{side}-feet_{side}"} <= names
    assert "heads-torsos" in names
    for s in table["seams"]:  # the correspondence pairs loop positions of the same source vertex
        assert len(s["correspondence"]) == len(s["source_vertices"]) and s["length"] > 0
    parts, _, polylines = prepared_body(body_root, 0, list(BODY_PARTS))
    welded = weld_parts(parts, polylines)
    rep = mesh_report(welded.vertices, welded.faces)
    assert rep["watertight"] and rep["winding_consistent"] and rep["edge_manifold"]
    assert rep["euler_characteristic"] == 2 and max(max(g.values()) for g in welded.seam_gaps.values()) < 1e-6
    import trimesh

    assert trimesh.Trimesh(welded.vertices, welded.faces, process=False).volume > 0  # outward


def fake_runs(root: Path, runs_dir: Path, parts) -> None:
    """A run folder per part whose reconstruction is the prepared part itself, as exp=stitch_part writes it."""
    import trimesh
    from omegaconf import OmegaConf

    for part in parts:
        run = runs_dir / part
        (run / "surface").mkdir(parents=True)
        with np.load(root / part / "anny_0000.npz") as z:
            trimesh.Trimesh(z["vertices"], z["faces"], process=False).export(run / "surface" / "mesh.ply")
        OmegaConf.save({"data": {"category": part, "body": 0, "index": 0, "root": str(root),
                                 "mesh_bounds": [-0.6, 0.6]}, "mesh": {"resolution": 128}}, run / "config.yaml")
        (run / "surface" / "metrics.json").write_text(json.dumps({"chamfer_target_to_recon": 0.0}))


def test_assembling_the_parts_themselves_gives_back_the_body(body_root, tmp_path):
    from deepcurrents.stitching.assembly import assemble_body, find_part_runs
    from deepcurrents.stitching.seams import BODY_PARTS

    fake_runs(body_root, tmp_path / "runs", BODY_PARTS)
    runs = find_part_runs([tmp_path / "runs"])
    assert sorted(runs) == sorted(BODY_PARTS)
    a = assemble_body(runs, eval_samples=20_000)
    r = a.report
    assert r["welded"]["watertight"] and r["welded"]["euler_characteristic"] == 2 and r["missing_parts"] == []
    assert r["body_chamfer"]["chamfer_target_to_recon"] < 1e-6 and r["body_chamfer"]["chamfer_recon_to_target"] < 1e-6
    for s in r["seams"].values():
        assert s["gap_within_grid_spacing"] and max(s["gap_before_welding"].values()) < 1e-6
        assert s["normal_angle"] == s["normal_angle_source_body"]  # the same meshes: the same angles
    # a part left out leaves its seams open and is named
    runs.pop("hands_L")
    r = assemble_body(runs, eval_samples=2_000).report
    assert r["missing_parts"] == ["hands_L"] and not r["welded"]["watertight"]


def test_assembly_refuses_what_it_cannot_assemble_in_one_line(body_root, tmp_path):
    from deepcurrents.stitching.assembly import AssemblyError, find_part_runs

    with pytest.raises(AssemblyError, match="no such folder"):
        find_part_runs([tmp_path / "nowhere"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(AssemblyError, match="no part runs"):
        find_part_runs([tmp_path / "empty"])
    fake_runs(body_root, tmp_path / "a", ["heads"])
    fake_runs(body_root, tmp_path / "b", ["heads"])
    with pytest.raises(AssemblyError, match="two runs of heads"):
        find_part_runs([tmp_path / "a", tmp_path / "b"])
    (tmp_path / "a" / "heads" / "surface" / "mesh.ply").unlink()
    with pytest.raises(AssemblyError, match="did not finish"):
        find_part_runs([tmp_path / "a"])
    (tmp_path / "b" / "heads" / "config.yaml").write_text("{not: [yaml")
    with pytest.raises(AssemblyError, match="not the config of a body-part run"):
        find_part_runs([tmp_path / "b"])


def test_assemble_and_edit_body_scripts_refuse_bad_arguments_in_one_line(body_root, tmp_path):
    fake_runs(body_root, tmp_path / "runs", ["forearms_R", "hands_R"])
    cases = [
        (["src/assemble.py"], "missing runs"),
        (["src/assemble.py", f"runs={tmp_path / 'nowhere'}"], "no such folder"),
        (["src/assemble.py", f"runs={tmp_path / 'runs'}", "samples=0"], "samples='0'"),
        (["src/edit_body.py", f"runs={tmp_path / 'runs'}", "seam=wrist"], "seams: forearms_R-hands_R"),
        (["src/edit_body.py", f"runs={tmp_path / 'runs'}", "seam=forearms_R-hands_R", "scale=-1"], "scale='-1'"),
        (["src/edit_body.py", f"runs={tmp_path / 'runs'}", "seam=forearms_R-hands_R", "shift=1,2"], "three numbers"),
        (["src/edit_body.py", f"runs={tmp_path / 'runs'}", "seam=forearms_R-hands_R", "scale=3"], "out of its box"),
        (["src/edit_body.py", f"runs={tmp_path / 'runs'}", "seam=forearms_R-hands_R", "t=0.5"], "give towards="),
        (["src/edit_body.py", f"runs={tmp_path / 'runs'}", "seam=forearms_R-hands_R", "towards=0"], "bodies 0..0"),
    ]
    for argv, expected in cases:
        done = subprocess.run([sys.executable, *argv], cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)
        assert done.returncode != 0 and expected in done.stderr, (argv, done.stderr[-800:])
        assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 1, (argv, done.stderr)
    assert not (tmp_path / "runs" / "edit_forearms_R-hands_R").exists()  # nothing written by a refused edit
