"""A whole prepared body: data_prep's body config cuts 14 parts of one Anny body whose 13 seams close it up
(the seam table per body), and assembling perfect part "reconstructions" (the prepared parts themselves, as runs)
gives back the body: one closed, manifold, outward surface with χ = 2, no seam gaps and zero Chamfer. Two bodies
are prepared, for the stitched shape space: blending them part by part keeps every seam one curve."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_refused_in_one_line

# one worker runs this module: its module-scoped fixtures train once (pytest-xdist --dist loadgroup);
# a long unit, started first
pytestmark = [pytest.mark.xdist_group("stitching_body"), pytest.mark.long]

ROOT = Path(__file__).resolve().parents[1]
# A body's parts and the seams that join them: neck, 2 shoulders, 2 elbows, 2 wrists, 2 hips, 2 knees, 2 ankles.
N_PARTS, N_SEAMS = 14, 13
# Prepared parts are stored in float32 in frames of their own: taken back to the body's frame (metres), the same
# source vertex agrees between two parts to about this.
F32_ROUND_TRIP = 1e-6
# The mean edge length around Anny's bone seams is 12-24 mm (hips the longest): a snapped vertex is within
# SNAP of that from the plane.
ANNY_SEAM_EDGE = 0.025
# Round the arm at the shoulder the loop is 0.288 m against 0.245 m at the elbow's mitre (rest body): a slit along the arm
# (the staircase's 0.605 m, the least-squares plane's 0.493 m) is more than twice the elbow's.
ROUND_SHOULDER = 1.5


@pytest.fixture(scope="module")
def body_root(tmp_path_factory):
    out = tmp_path_factory.mktemp("body")
    done = subprocess.run([sys.executable, "-m", "data_prep", "--config-name", "body", "source.n_meshes=2",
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


def test_the_bone_seams_are_cut_along_planes_not_along_the_quads(body_root):
    """Shoulders, elbows, hips and knees (seam_cut: mitre): on Anny's rest body each border is shorter than the quad
    staircase it replaces (which is 14-24 % longer than its plane's section) and within a snap of its plane; the
    shoulders and hips are cut across the limb's bone, so the arm's opening is round: at most ROUND_SHOULDER times
    the elbow's (the staircase's was 2.2 times, the least-squares plane's 2.1); the elbows at their mitre, the
    knees along their least-squares plane."""
    from data_prep.seam_cut import SNAP

    cuts = json.loads((body_root / "torsos" / "manifest.json").read_text())["source_info"]["seam_cuts"]
    assert len(cuts) == 8  # 4 bone seams per side
    for c in cuts:
        assert c["new_length"] < 0.9 * c["old_length"], c
        assert c["new_off_plane"] < SNAP * ANNY_SEAM_EDGE, c
        joint = c["seam"].split("|")[0]
        assert c["cut"] == {"torso": "across", "arm": "mitre", "thigh": "plane"}[joint.split(".")[0]], c
        if c["cut"] == "plane":  # the staircase is in its own least-squares plane up to 10-18 mm; another plane is not
            assert c["new_off_plane"] < c["old_off_plane"] / 3, c
    by_seam = {c["seam"]: c for c in cuts}
    for t in "RL":
        assert by_seam[f"torso|arm.{t}"]["new_length"] < ROUND_SHOULDER * by_seam[f"arm.{t}|forearm.{t}"]["new_length"]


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


def test_an_assembled_body_is_written_and_summarised(body_root, tmp_path, capsys):
    """What src/assemble.py runs: body.ply, body.png and report.json under <runs>/assembled, a line per seam."""
    from deepcurrents.stitching.assembly import assemble_and_write

    fake_runs(body_root, tmp_path / "runs", ["forearms_R", "hands_R"])
    r = assemble_and_write([tmp_path / "runs"], samples=2_000)
    out = tmp_path / "runs" / "assembled"
    assert sorted(p.name for p in out.iterdir()) == ["body.ply", "body.png", "report.json"]
    assert list(json.loads((out / "report.json").read_text())["seams"]) == list(r["seams"]) == ["forearms_R-hands_R"]
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"body 0: 2 part runs (forearms_R, hands_R) -> {out}" and len(lines) == 4
    assert lines[1].startswith("  welded: ") and lines[2].startswith("  forearms_R-hands_R: gap forearms_R 0.00 mm")
    assert lines[3].endswith(f"wrote {out / 'body.ply'}, {out / 'body.png'}")


def test_assembly_refuses_what_it_cannot_assemble_in_one_line(body_root, tmp_path):
    from deepcurrents.stitching.assembly import AssemblyError, find_part_runs

    with pytest.raises(AssemblyError, match="no such folder"):
        find_part_runs([tmp_path / "nowhere"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(AssemblyError, match="no part runs"):
        find_part_runs([tmp_path / "empty"])
    fake_runs(body_root, tmp_path / "a", ["heads"])
    fake_runs(body_root, tmp_path / "b", ["heads"])
    with pytest.raises(AssemblyError, match="two part runs of heads"):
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
        (["src/edit_body.py", f"runs={tmp_path / 'runs'}", "seam=forearms_R-hands_R", "towards=0"], "bodies 0..1"),
    ]
    assert_refused_in_one_line(cases)
    assert not (tmp_path / "runs" / "edit_forearms_R-hands_R").exists()  # nothing written by a refused edit


def test_two_bodies_blend_part_by_part_into_frames_and_seams_both_parts_agree_on(body_root):
    from deepcurrents.stitching.seams import BODY_PARTS, read_body_parts, seams_of, to_prepared_frame
    from deepcurrents.stitching.space import blended_frame, blended_loops

    A, B = read_body_parts(body_root, 0, BODY_PARTS), read_body_parts(body_root, 1, BODY_PARTS)
    _, seams = seams_of(A)
    for name in BODY_PARTS:
        for t, own in ((0.0, A[name]), (1.0, B[name])):  # the ends are the bodies themselves, in their own frames
            frame = blended_frame(A[name], B[name], t)
            for lp, idx in zip(blended_loops(A[name], B[name], t), own["loops"]):
                assert np.abs(to_prepared_frame(lp, frame) - own["vertices"][idx]).max() < 1e-9
        half = blended_frame(A[name], B[name], 0.5)
        R = half["rotation"]
        assert np.abs(R @ R.T - np.eye(3)).max() < 1e-12 and np.linalg.det(R) > 0  # still a rotation
        # the geodesic midpoint: as far (in angle) from either end
        ang = [np.degrees(np.arccos(np.clip((np.trace(R @ np.asarray(E["rotation"]).T) - 1) / 2, -1, 1)))
               for E in (A[name], B[name])]
        assert abs(ang[0] - ang[1]) < 1e-6
    for t in (0.3, 0.5):  # a seam is one curve in both its parts, vertex for vertex (to the parts' float32), at every t
        loops = {n: blended_loops(A[n], B[n], t) for n in BODY_PARTS}
        for s in seams:
            a, b = loops[s.part_a][s.loop_a], loops[s.part_b][s.loop_b]
            assert np.abs(a[s.correspondence[:, 0]] - b[s.correspondence[:, 1]]).max() < F32_ROUND_TRIP
        moved = np.abs(loops["hands_R"][0] - blended_loops(A["hands_R"], B["hands_R"], 0.0)[0]).max()
        assert moved > 1e-3  # the bodies differ: the blend moves the seam


TINY_SPACE = ["exp=stitch_space", "debug=tiny", "mesh.resolution=24", "trainer.max_steps=200", "data.num_shapes=2",
              "eval.train_shapes=[0]", "eval.code_usage_pairs=[]", "model.width=32"]


@pytest.fixture(scope="module")
def tiny_spaces(body_root, tmp_path_factory):
    """Shape spaces of the right wrist's two parts over the two prepared bodies, trained for 200 steps (seconds)."""
    import torch
    from conftest import compose_config

    from deepcurrents.training import train

    sweep = tmp_path_factory.mktemp("stitch_space")
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        for part in ("forearms_R", "hands_R"):
            train(compose_config([*TINY_SPACE, f"data.root={body_root}", f"data.category={part}"], sweep / part))
    finally:
        torch.set_num_threads(n)
    return sweep


def test_a_part_shape_space_takes_its_loop_count_from_the_category(body_root, tmp_path):
    from conftest import compose_config

    for part, loops in (("hands_R", 1), ("forearms_R", 2), ("torsos", 5)):
        cfg = compose_config(["exp=stitch_space", f"data.root={body_root}", f"data.category={part}"], tmp_path)
        assert cfg.data.num_loops == loops and cfg.model.num_loops == loops


def test_a_seam_edit_and_a_blend_decode_both_parts_at_the_new_seam(tiny_spaces, tmp_path):
    from deepcurrents.stitching.space import find_part_spaces

    spaces = find_part_spaces([tiny_spaces])
    assert sorted(spaces) == ["forearms_R", "hands_R"] and all(s.num_shapes == 2 for s in spaces.values())
    out = tmp_path / "edit"
    done = subprocess.run([sys.executable, "src/edit_body.py", f"spaces={tiny_spaces}", "seam=forearms_R-hands_R",
                           "scale=1.1", "resolution=32", "samples=2000", f"out={out}"], cwd=ROOT,
                          capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    r = json.loads((out / "report.json").read_text())
    e = r["edit"]
    assert e["parts_from"] == "shape spaces" and e["refit_seconds"] is None
    assert set(e["boundary_gap_to_edited_loop"]) == {"forearms_R", "hands_R"}
    assert e["loop_moved_by"] > 1e-3 and (out / "before_after.png").is_file() and (out / "body.ply").is_file()
    out = tmp_path / "blend"
    done = subprocess.run([sys.executable, "src/blend_bodies.py", f"spaces={tiny_spaces}", "bodies=3", "resolution=32",
                           "samples=2000", f"out={out}"], cwd=ROOT, capture_output=True, text=True, timeout=600,
                          check=False)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    r = json.loads((out / "report.json").read_text())
    assert [row["t"] for row in r["steps"]] == [0.0, 0.5, 1.0]
    assert "chamfer_to_source_body" in r["steps"][0] and "chamfer_to_source_body" not in r["steps"][1]
    assert all(list(row["seams"]) == ["forearms_R-hands_R"] for row in r["steps"])
    assert (out / "blend.png").is_file() and len(list(out.glob("body_t*.ply"))) == 3


def test_the_stitched_space_scripts_refuse_bad_arguments_in_one_line(tiny_spaces, tmp_path):
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "x").write_text("keep me")
    sp = f"spaces={tiny_spaces}"
    cases = [
        (["src/edit_body.py", "seam=forearms_R-hands_R"], "runs=<part reconstructions> (refit after the edit) or spaces="),
        (["src/edit_body.py", sp, f"runs={tiny_spaces}", "seam=forearms_R-hands_R"], "one of the two"),
        (["src/edit_body.py", sp, "seam=forearms_R-hands_R", "body=2"], "codes for bodies 0..1"),
        (["src/edit_body.py", sp, "seam=forearms_R-hands_R", "seconds=30"], "not refit"),
        (["src/edit_body.py", sp, "seam=forearms_R-hands_R", f"out={tmp_path / 'taken'}"], "not empty"),
        (["src/edit_body.py", f"spaces={tmp_path / 'nowhere'}", "seam=forearms_R-hands_R"], "no such folder"),
        (["src/edit_body.py", f"spaces={tmp_path}", "seam=forearms_R-hands_R"], "no part shape spaces"),
        (["src/blend_bodies.py"], "missing spaces"),
        (["src/blend_bodies.py", sp, "a=1", "b=1"], "two different bodies"),
        (["src/blend_bodies.py", sp, "bodies=1"], "at least 2"),
        (["src/blend_bodies.py", sp, "b=5"], "b=5: the part shape spaces have codes for bodies 0..1"),
        (["src/blend_bodies.py", sp, "resolution=-3"], "resolution"),
        (["src/blend_bodies.py", sp, f"out={tmp_path / 'taken'}"], "not empty"),
    ]
    assert_refused_in_one_line(cases)
    assert (tmp_path / "taken" / "x").read_text() == "keep me"
