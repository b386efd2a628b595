"""The viewer without a browser: loop edits, the latest-wins worker, the removed parts of the level
set, the views of checkpoints (shape space, reconstruction, minimal surface) against the project's own
meshing, and `src/view.py`'s errors. The browser test is tests/test_viewer_browser.py."""

import importlib.util
import math
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from deepcurrents.errors import ConfigError
from deepcurrents.geometry.curves import circle
from deepcurrents.geometry.loops import LoopEdit, control_indices, edit_loop, hat_weights
from deepcurrents.viewer.loop_colors import direction_colors
from deepcurrents.viewer.views import ViewState, plane_points, slice_colors
from deepcurrents.viewer.worker import LatestWins

REPO = Path(__file__).resolve().parents[1]


def wobbly_loop(n=60):
    """A closed, non-planar, unevenly sampled loop (n, 3)."""
    t = np.sort(np.random.default_rng(0).uniform(0, 2 * np.pi, n))
    return np.stack([0.3 * np.cos(t), 0.2 * np.sin(t), 0.05 * np.sin(3 * t)], 1)


# --- loop edits -------------------------------------------------------------------------------------------------
def test_identity_edit_returns_the_loop():
    lp = wobbly_loop()
    assert LoopEdit().is_identity()
    np.testing.assert_array_equal(edit_loop(lp, LoopEdit()), lp)


def test_hat_weights_are_a_partition_of_unity_equal_to_one_at_their_control_point():
    lp = wobbly_loop()
    ctrl = control_indices(len(lp), 8, lp)
    w = hat_weights(lp, ctrl)
    assert len(set(ctrl.tolist())) == 8
    np.testing.assert_allclose(w.sum(1), 1.0, atol=1e-12)
    np.testing.assert_allclose(w[ctrl], np.eye(8), atol=1e-12)
    assert (w >= 0).all() and ((w > 0).sum(1) <= 2).all()  # each vertex is blended from at most two controls


def test_control_point_moves_exactly_its_vertex_and_leaves_the_far_side_still():
    lp = wobbly_loop()
    ctrl = control_indices(len(lp), 8, lp)
    offsets = np.zeros((8, 3))
    offsets[2] = [0.0, 0.0, 0.1]
    out = edit_loop(lp, LoopEdit(control_offsets=offsets), ctrl)
    np.testing.assert_allclose(out[ctrl[2]] - lp[ctrl[2]], [0, 0, 0.1], atol=1e-12)
    for k in (0, 4, 5, 6):  # controls not adjacent to 2, and everything between them, do not move
        np.testing.assert_allclose(out[ctrl[k]], lp[ctrl[k]], atol=1e-12)
    moved = np.linalg.norm(out - lp, axis=1) > 0
    w = hat_weights(lp, ctrl)
    np.testing.assert_array_equal(moved, w[:, 2] > 0)


def test_a_dragged_handle_is_where_the_edited_loop_goes():
    """The viewer puts handle k at the scaled / rotated / moved loop's control point plus its offset: the edited
    loop passes exactly through the handle."""
    lp = wobbly_loop()
    ctrl = control_indices(len(lp), 8, lp)
    offsets = np.zeros((8, 3))
    offsets[5] = [0.03, -0.02, 0.01]
    rigid = LoopEdit(scale=1.3, rotate_deg=(5.0, 10.0, -15.0), translate=(0.1, 0.0, 0.05))
    full = LoopEdit(rigid.scale, rigid.rotate_deg, rigid.translate, offsets)
    handle = edit_loop(lp, rigid)[ctrl[5]] + offsets[5]
    np.testing.assert_allclose(edit_loop(lp, full, ctrl)[ctrl[5]], handle, atol=1e-12)


def test_moving_every_control_point_alike_translates_the_loop():
    lp = wobbly_loop()
    d = np.array([0.02, -0.01, 0.03])
    out = edit_loop(lp, LoopEdit(control_offsets=np.tile(d, (8, 1))))
    np.testing.assert_allclose(out, lp + d, atol=1e-12)
    np.testing.assert_allclose(edit_loop(lp, LoopEdit(translate=tuple(d))), lp + d, atol=1e-15)


def test_scale_and_rotation_about_the_centroid():
    t = 2 * np.pi * np.arange(64) / 64
    lp = np.stack([0.3 * np.cos(t), 0.3 * np.sin(t), np.zeros(64)], 1)  # planar, in z = 0, centred
    np.testing.assert_allclose(np.linalg.norm(edit_loop(lp, LoopEdit(scale=1.5)), axis=1), 0.45, atol=1e-12)
    rotated = edit_loop(lp, LoopEdit(rotate_deg=(90.0, 0.0, 0.0)))  # about x: the circle stands in the xz plane
    np.testing.assert_allclose(rotated[:, 1], 0.0, atol=1e-15)
    np.testing.assert_allclose(rotated[:, 2], lp[:, 1], atol=1e-12)
    w = wobbly_loop() + [0.1, 0.2, -0.1]
    r = edit_loop(w, LoopEdit(rotate_deg=(10.0, -20.0, 35.0)))
    np.testing.assert_allclose(r.mean(0), w.mean(0), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(r[1:] - r[:-1], axis=1), np.linalg.norm(w[1:] - w[:-1], axis=1),
                               atol=1e-12)


def test_direction_colours_run_from_blue_to_red():
    c = direction_colors(10)
    assert c.shape == (10, 3) and c.dtype == np.uint8
    assert c[0, 2] > c[0, 0] and c[-1, 0] > c[-1, 2]


# --- the worker -------------------------------------------------------------------------------------------------
def test_latest_wins_drops_replaced_jobs_and_runs_coarse_stages_first():
    release = threading.Event()
    delivered, order = [], []
    w = LatestWins()

    def stage(name, block=False):
        def compute():
            order.append(name)
            if block:
                release.wait(10)
            return name
        return compute, delivered.append

    w.submit("surface", [stage("s1-coarse", block=True), stage("s1-fine")])
    time.sleep(0.2)  # s1-coarse is running
    w.submit("surface", [stage("s2-coarse"), stage("s2-fine")])
    w.submit("surface", [stage("s3-coarse"), stage("s3-fine")])
    w.submit("slice", [stage("slice-coarse"), stage("slice-fine")])
    release.set()
    assert w.wait_idle(10)
    w.close()
    assert "s1-coarse" in order and "s2-coarse" not in order and "s1-fine" not in order  # replaced before running
    assert delivered == ["s3-coarse", "slice-coarse", "s3-fine", "slice-fine"]  # s1's result came too late


def test_a_failing_stage_is_reported_and_the_worker_carries_on():
    errors, delivered = [], []
    w = LatestWins(on_error=lambda key, e: errors.append((key, str(e))))

    def boom():
        raise ValueError("no surface")

    w.submit("surface", [(boom, delivered.append), (lambda: "never", delivered.append)])
    assert w.wait_idle(10)
    w.submit("surface", [(lambda: "ok", delivered.append)])
    assert w.wait_idle(10)
    w.close()
    assert errors == [("surface", "no surface")] and delivered == ["ok"]


# --- the removed parts of the level set ---------------------------------------------------------------------------
class PlaneField(torch.nn.Module):
    """f(x) = z: its level sets are horizontal planes; with the unit circle in z = 0 the level is 0."""

    def __init__(self):
        super().__init__()
        self.w = torch.nn.Parameter(torch.ones(()))

    def forward(self, x, condition=None):
        return self.w * x[..., 2]


def test_kept_and_removed_parts_make_up_the_level_set():
    from deepcurrents.geometry.biot_savart import loops_to_segments
    from deepcurrents.meshing import extract_surface

    seg = loops_to_segments(circle(64, radius=0.5))
    full = extract_surface(PlaneField(), seg, 33, (-1, 1), prune_delta=0, trim_outside_boundary=False,
                           keep_removed=True)
    assert full.removed is not None and len(full.removed.faces) == 0
    assert full.mesh.area == pytest.approx(4.0, rel=1e-9)  # the plane z = 0 across the box [-1, 1]²
    # |ω| = |e_z + α| ≥ 1 - |α| on the plane: prune above 1 to cut a real part away
    cut = extract_surface(PlaneField(), seg, 33, (-1, 1), prune_delta=1.05, trim_outside_boundary=True,
                          keep_removed=True)
    assert len(cut.removed.faces) > 0 and len(cut.mesh.faces) > 0
    assert cut.mesh.area + cut.removed.area == pytest.approx(4.0, rel=1e-9)
    plain = extract_surface(PlaneField(), seg, 33, (-1, 1), prune_delta=1.05, trim_outside_boundary=True)
    assert plain.removed is None and plain.mesh.area == pytest.approx(cut.mesh.area, rel=1e-12)


# --- slices -------------------------------------------------------------------------------------------------------
def test_plane_points_span_the_box_with_row_zero_on_top():
    p, (u, v) = plane_points(1, 0.25, (-1.0, 1.0), 4)
    assert (u, v) == (2, 0) and p.shape == (16, 3)
    np.testing.assert_allclose(p[:, 1], 0.25)
    img = p.reshape(4, 4, 3)
    assert img[0, 0, v] == pytest.approx(0.75) and img[-1, 0, v] == pytest.approx(-0.75)  # rows: v from the top
    assert img[0, 0, u] == pytest.approx(-0.75) and img[0, -1, u] == pytest.approx(0.75)  # columns: u rising
    with pytest.raises(ConfigError, match="axis 3"):
        plane_points(3, 0.0, (-1, 1), 4)


# --- views of checkpoints -----------------------------------------------------------------------------------------
def test_shape_space_view_matches_the_project_meshing_and_follows_its_controls(tiny_shape_space_ckpt, one_thread):
    from deepcurrents.evaluation.shape_space import decode_surface
    from deepcurrents.viewer.views import ShapeSpaceView, open_view

    view = open_view(tiny_shape_space_ckpt)
    assert isinstance(view, ShapeSpaceView)
    assert view.shapes == ["shape 0", "shape 1", "shape 2", "held-out 3"] and view.num_loops == 1
    s = view.default_state()
    assert (s.shape_a, s.shape_b, s.code_t, s.boundary_t) == ("shape 0", "shape 1", 0.0, 0.0)
    m = view.mesh(s, 24)
    item = view.item("shape 0")
    loops = [item["vertices"][lp] for lp in item["loops"]]
    v, f, _, _ = decode_surface(view.field, view.field.codes.weight.detach()[0], loops, view.bounds, 24,
                                view.prune_delta, view.trim)
    np.testing.assert_allclose(m.vertices, v, atol=1e-5)
    np.testing.assert_array_equal(m.faces, f)
    # the boundary blend moves Γ vertex by vertex (and so the surface), the code blend moves the surface only
    half = ViewState("shape 0", "shape 2", 0.0, 0.5, [LoopEdit()])
    la, lb = view.shape_loops("shape 0")[0], view.shape_loops("shape 2")[0]
    np.testing.assert_allclose(view.loops(half)[0], 0.5 * (la + lb), atol=1e-12)
    assert view.mesh(half, 24).digest() != m.digest()
    coded = ViewState("shape 0", "shape 2", 1.0, 0.0, [LoopEdit()])
    np.testing.assert_allclose(view.loops(coded)[0], la)
    # an edited loop is what α and the encoder see
    grown = ViewState("shape 0", "shape 1", 0.0, 0.0, [LoopEdit(scale=1.2)])
    np.testing.assert_allclose(view.loops(grown)[0], edit_loop(la, LoopEdit(scale=1.2)))
    mg = view.mesh(grown, 24)
    assert mg.loops[0].shape == la.shape and mg.digest() != m.digest()
    # held-out shapes: the code is fitted once, then kept
    assert not view.is_fitted("held-out 3")
    code = view.code("held-out 3")
    assert view.is_fitted("held-out 3") and code.shape == (8,) and view.code("held-out 3") is code
    tv, _, label = view.target(half)
    assert label == "mesh of shape 0" and tv.shape == item["vertices"].shape
    with pytest.raises(ConfigError, match="not one of"):
        view.code("shape 9")


def test_slice_of_a_shape_space_is_its_field_on_the_plane(tiny_shape_space_ckpt, one_thread):
    from deepcurrents.viewer.views import open_view

    view = open_view(tiny_shape_space_ckpt)
    s = view.default_state()
    img = view.slice(s, 2, 0.1, 8)
    assert img.f.shape == img.omega.shape == (8, 8) and np.isfinite(img.f).all() and (img.omega > 0).all()
    one, _, _, _ = view._current(s)
    pts, _ = plane_points(2, 0.1, view.bounds, 8)
    with torch.no_grad():
        f = one(torch.as_tensor(pts, dtype=torch.float32), None).numpy()
    np.testing.assert_allclose(img.f.ravel(), f, rtol=1e-5, atol=1e-6)
    for q in ("omega", "f"):
        rgb = slice_colors(img, q)
        assert rgb.shape == (8, 8, 3) and rgb.dtype == np.uint8 and rgb.std() > 0
    with pytest.raises(ConfigError, match="quantity"):
        slice_colors(img, "mass")


def untrained_checkpoint(tmp_path, overrides, name):
    """A checkpoint of a config's network at its initialisation (a stand-in for a run, for the views)."""
    import hydra
    from conftest import compose_config

    cfg = compose_config(overrides, tmp_path / name)
    field = hydra.utils.instantiate(cfg.model)
    path = tmp_path / name / "checkpoints" / "last.ckpt"
    path.parent.mkdir(parents=True)
    torch.save({"state_dict": {f"field.{k}": v for k, v in field.state_dict().items()},
                "config": OmegaConf.to_container(cfg, resolve=True)}, path)
    return path


def test_single_current_views_use_the_run_boundary(tmp_path):
    from deepcurrents.viewer.views import SingleCurrentView, open_view

    disk = open_view(untrained_checkpoint(tmp_path, ["exp=disk", "model=tiny"], "disk"))
    assert isinstance(disk, SingleCurrentView) and disk.kind == "minimal surface" and disk.target(None) is None
    (lp,) = disk.loops(disk.default_state())
    np.testing.assert_allclose(np.linalg.norm(lp[:, :2], axis=1), np.linalg.norm(lp[0, :2]), rtol=1e-6)  # a circle
    m = disk.mesh(disk.default_state(), 20)
    assert m.resolution == 20 and (len(m.faces) > 0 or m.note)
    if not (REPO / "data" / "prepared" / "hands" / "manifest.json").is_file():
        return
    recon = open_view(untrained_checkpoint(tmp_path, ["exp=recon_hand_quick", "model=tiny"], "recon"))
    assert recon.kind == "single-surface reconstruction"
    tv, _, _ = recon.target(None)
    t = recon.dm.target
    np.testing.assert_array_equal(tv, t.vertices.numpy())
    np.testing.assert_allclose(recon.loops(None)[0], t.vertices[t.loops[0]].double().numpy())


def test_open_view_refuses_what_it_cannot_show(tmp_path):
    from deepcurrents.checkpoint import CheckpointError
    from deepcurrents.viewer.views import open_view

    with pytest.raises(CheckpointError, match="does not exist"):
        open_view(tmp_path / "nope.ckpt")
    (tmp_path / "junk.ckpt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a loadable checkpoint"):
        open_view(tmp_path / "junk.ckpt")
    planar = untrained_checkpoint(tmp_path, ["exp=planar_semicircle"], "planar")
    with pytest.raises(ConfigError, match="planar"):
        open_view(planar)


def load_script():
    spec = importlib.util.spec_from_file_location("view_script", REPO / "src" / "view.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    return script


@pytest.mark.parametrize("args,match", [
    ([], "missing ckpt"),
    (["ckpt=x.ckpt", "port=-1"], "port"),
    (["ckpt=x.ckpt", "port=70000"], "port"),
    (["ckpt=x.ckpt", "port=http"], "port"),
    (["ckpt=x.ckpt", "coarse=0"], "coarse"),
    (["ckpt=x.ckpt", "fine=abc"], "fine"),
    (["ckpt=x.ckpt", "resolution=64"], "unknown argument"),
    (["ckpt=x.ckpt"], "does not exist"),
])
def test_view_script_rejects_bad_arguments(args, match):
    from deepcurrents.errors import DeepCurrentsError

    with pytest.raises(DeepCurrentsError, match=match):
        load_script().view(args)


def test_view_script_prints_one_line_for_a_bad_checkpoint(tmp_path):
    (tmp_path / "last.ckpt").write_text("")
    r = subprocess.run([sys.executable, str(REPO / "src" / "view.py"), f"ckpt={tmp_path / 'last.ckpt'}"],
                       check=False, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0 and "not a loadable checkpoint" in r.stderr
    assert not (tmp_path / "view").exists()  # nothing written


@pytest.mark.parametrize("host", ["256.1.1.1", "no-such-host.invalid", "8.8.8.8"])
def test_a_host_this_machine_cannot_serve_on_is_one_error(host):
    from deepcurrents.viewer.app import check_host

    with pytest.raises(ConfigError, match=f"host={host}: cannot serve on it"):
        check_host(host)
    check_host("127.0.0.1")


def test_viewer_serves_on_the_next_port_when_one_is_taken(tiny_shape_space_ckpt):
    import socket

    from deepcurrents.viewer.app import Viewer
    from deepcurrents.viewer.views import open_view

    view = open_view(tiny_shape_space_ckpt)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        taken = s.getsockname()[1]
        viewer = Viewer(view, "127.0.0.1", taken, coarse=16, fine=16)
        try:
            assert viewer.port != taken and viewer.port > 0
            assert viewer.worker.wait_idle(60)
            assert viewer.shown is not None and viewer.mesh_count == 1  # fine ≤ coarse: one stage
            assert math.isfinite(viewer.shown.seconds)
            # the removed parts are sent only while their toggle is on
            assert viewer._removed is None and len(viewer.shown.removed_faces) > 0
            viewer.show_removed.value = True
            viewer._apply_visibility()
            assert viewer._removed is not None
            viewer.show_removed.value = False
            viewer._apply_visibility()
            assert viewer._removed is None
        finally:
            viewer.close()
