"""Tests of the data stage (data_prep) and of the prepared-data Dataset, on small synthetic meshes.

Exact answers: harmonic weights (identity on the boundary, partition of unity, linear precision on a
planar mesh), Kabsch alignment of a known rigid motion, loop orientation by the discrete Stokes identity
(the loops' vector area equals the surface's), loop indexing under vertex permutation, one scale per
category. Every bad input must raise DataPrepError naming the file, and leave prepared data untouched.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import igl
import numpy as np
import pytest
import torch
import trimesh
from hydra import compose, initialize_config_dir
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # data_prep is a top-level package of the repository, not installed
    sys.path.insert(0, str(REPO))

from data_prep import DataPrepError
from data_prep.__main__ import run
from data_prep.geometry import boundary_loops, check_manifold, kabsch_rotation
from data_prep.harmonic import harmonic_weights
from data_prep.pipeline import FIT_HALF_EXTENT, RawCategory, SourceMesh, prepare
from data_prep.sources.generic import read_labels, read_mesh
from deepcurrents.data.prepared import PreparedCategory, PreparedDataError, PreparedDataModule

PREP_CONF = str(REPO / "conf" / "prep")


# ---------------------------------------------------------------- synthetic meshes


def grid(n: int = 6, m: int = 5, jitter: float = 0.0, seed: int = 0):
    """Planar triangulated n x m grid in z = 0 (normals +z), interior vertices jittered in the plane."""
    xs, ys = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 0.8, m))
    V = np.c_[xs.ravel(), ys.ravel(), np.zeros(n * m)]
    rng = np.random.default_rng(seed)
    inner = (xs.ravel() > 0) & (xs.ravel() < 1) & (ys.ravel() > 0) & (ys.ravel() < 0.8)
    V[inner, :2] += jitter * rng.uniform(-1, 1, (inner.sum(), 2)) / n
    F = []
    for j in range(m - 1):
        for i in range(n - 1):
            a = j * n + i
            F += [[a, a + 1, a + n + 1], [a, a + n + 1, a + n]]
    return V, np.array(F, dtype=np.int64)


def tube(n: int = 12, m: int = 6, r0: float = 0.3, r1: float = 0.2, bend: float = 0.0):
    """Open frustum along z with radii r0 (bottom) to r1 (top), outward normals: two loops of n."""
    V = []
    for j, z in enumerate(np.linspace(-0.5, 0.5, m)):
        r = r0 + (r1 - r0) * j / (m - 1)
        for t in np.linspace(0, 2 * np.pi, n, endpoint=False):
            V.append([r * np.cos(t) + bend * z * z, r * np.sin(t), z])
    F = []
    for j in range(m - 1):
        for i in range(n):
            a, b = j * n + i, j * n + (i + 1) % n
            F += [[a, b, b + n], [a, b + n, a + n]]
    return np.array(V, dtype=np.float64), np.array(F, dtype=np.int64)


def octahedron():
    V = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)
    F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    return V, F


def random_rotation(rng) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


def raw_category(V_list, F, labels=None, part=("1",), name="part", component=0):
    labels = np.full(len(F), "1") if labels is None else np.asarray(labels, dtype=str)
    meshes = [SourceMesh(f"m{i:02d}", V, f"mesh{i}.ply") for i, V in enumerate(V_list)]
    return RawCategory(name, F, labels, list(part), meshes, component=component)


def vector_area_of_loop(P: np.ndarray) -> np.ndarray:
    return 0.5 * np.cross(P, np.roll(P, -1, axis=0)).sum(axis=0)


def vector_area_of_faces(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    return 0.5 * np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]).sum(axis=0)


# ---------------------------------------------------------------- harmonic weights


def test_harmonic_weights_identity_on_boundary_and_partition_of_unity():
    V, F = tube(n=14, m=7, bend=0.4)
    loops = boundary_loops(V, F, "tube")
    b = np.concatenate(loops)
    W = harmonic_weights(V, F, b)
    assert W.shape == (len(V), len(b))
    np.testing.assert_array_equal(W[b], np.eye(len(b)))
    np.testing.assert_allclose(W.sum(axis=1), 1.0, atol=1e-12)
    interior = np.setdiff1d(np.arange(len(V)), b)
    L = igl.cotmatrix(V, F)
    np.testing.assert_allclose((L @ W)[interior], 0.0, atol=1e-12)  # harmonic inside


def test_harmonic_weights_reproduce_affine_boundary_map_on_planar_mesh():
    V, F = grid(9, 7, jitter=0.3, seed=1)  # irregular interior, planar
    b = np.concatenate(boundary_loops(V, F, "grid"))
    W = harmonic_weights(V, F, b)
    rng = np.random.default_rng(2)
    A, t = rng.normal(size=(3, 3)), rng.normal(size=3)
    target = V @ A.T + t
    np.testing.assert_allclose(W @ target[b], target, atol=1e-12)
    # and a non-affine boundary map is *not* reproduced (the test above is not vacuous)
    bent = V + np.c_[np.zeros(len(V)), np.zeros(len(V)), V[:, 0] ** 2]
    assert np.abs(W @ bent[b] - bent).max() > 1e-3


def test_intrinsic_delaunay_weights_obey_maximum_principle_and_keep_linear_precision():
    V, F = grid(8, 6)
    V[:, 0] += 2.0 * V[:, 1]  # sheared grid: very obtuse triangles, negative cotangent weights
    b = np.concatenate(boundary_loops(V, F, "grid"))
    W_cot = harmonic_weights(V, F, b, laplacian="cotangent")
    W_idt = harmonic_weights(V, F, b, laplacian="intrinsic_delaunay")
    assert W_cot.min() < -1e-3  # the case is not vacuous
    assert W_idt.min() >= -1e-12 and W_idt.max() <= 1 + 1e-12
    np.testing.assert_allclose(W_idt.sum(axis=1), 1.0, atol=1e-12)
    A = np.random.default_rng(5).normal(size=(3, 3))
    np.testing.assert_allclose(W_idt @ (V[b] @ A.T), V @ A.T, atol=1e-12)
    with pytest.raises(DataPrepError, match="unknown laplacian"):
        harmonic_weights(V, F, b, laplacian="uniform")


# ---------------------------------------------------------------- alignment


def test_kabsch_recovers_random_rotation_and_prepare_undoes_rigid_motion():
    rng = np.random.default_rng(3)
    P = rng.normal(size=(50, 3))
    P -= P.mean(axis=0)
    R = random_rotation(rng)
    np.testing.assert_allclose(kabsch_rotation(P, P @ R.T), R, atol=1e-12)

    V, F = tube(bend=0.5)
    R, t = random_rotation(rng), rng.normal(size=3)
    cat = prepare(raw_category([V, V @ R.T + t], F))
    np.testing.assert_allclose(cat.meshes[1].vertices, cat.meshes[0].vertices, atol=1e-12)
    np.testing.assert_allclose(cat.meshes[1].rotation, R.T, atol=1e-12)


def test_one_scale_per_category_over_all_meshes():
    V, F = tube()
    cat = prepare(raw_category([V, 2.0 * V, 0.5 * V], F))
    extents = [np.abs(m.vertices).max() for m in cat.meshes]
    np.testing.assert_allclose(extents, [FIT_HALF_EXTENT / 2, FIT_HALF_EXTENT, FIT_HALF_EXTENT / 4], rtol=1e-12)


# ---------------------------------------------------------------- loops


@pytest.mark.parametrize("mesh", ["grid", "tube", "cap"])
def test_loops_orientation_agrees_with_face_normals(mesh):
    if mesh == "grid":
        V, F = grid(jitter=0.2)
    elif mesh == "tube":
        V, F = tube(bend=0.7)
    else:  # a curved cap: grid lifted onto a paraboloid
        V, F = grid(8, 8, jitter=0.2)
        V[:, 2] = (V[:, 0] - 0.5) ** 2 + (V[:, 1] - 0.4) ** 2
    for faces, sign in [(F, 1.0), (F[:, ::-1].copy(), -1.0)]:
        loops = boundary_loops(V, faces, mesh)
        # discrete Stokes: the loops' vector areas add up to the surface's vector area, exactly
        total = sum(vector_area_of_loop(V[loop]) for loop in loops)
        np.testing.assert_allclose(total, vector_area_of_faces(V, faces), atol=1e-12)
        if mesh != "tube":  # one loop: it turns counter-clockwise seen from the normals' side (+z)
            assert sign * vector_area_of_loop(V[loops[0]])[2] > 0.1


@pytest.mark.parametrize("seed", range(6))
def test_loop_indices_stable_under_vertex_permutation(seed):
    V, F = tube(n=10, m=5, r0=0.3, r1=0.3, bend=0.6)  # two loops of the same size: order by centroid
    rng = np.random.default_rng(seed)
    V2 = V @ random_rotation(rng).T + 0.3  # the second mesh of the category: moved
    perm = rng.permutation(len(V))
    inv = np.argsort(perm)
    # renumber the vertices, and also shuffle the faces and rotate each face's corners (same surface)
    Fb = np.roll(inv[F], 1, axis=1)[rng.permutation(len(F))]
    a = prepare(raw_category([V, V2], F))
    b = prepare(raw_category([V[perm], V2[perm]], Fb))
    assert [len(loop) for loop in a.loops] == [len(loop) for loop in b.loops]
    for la, lb in zip(a.loops, b.loops):
        # same source vertices in the same order (index i of a <-> perm-index of b)
        np.testing.assert_array_equal(a.source_vertex_index[la], perm[b.source_vertex_index[lb]])
        for ma, mb in zip(a.meshes, b.meshes):
            np.testing.assert_allclose(ma.vertices[la], mb.vertices[lb], atol=1e-12)
    # harmonic weights are the same function: rows follow the permutation, columns the loop order
    row_b = np.argsort(perm[b.source_vertex_index])
    row_a = np.argsort(a.source_vertex_index)
    np.testing.assert_allclose(a.meshes[1].harmonic_weights[row_a], b.meshes[1].harmonic_weights[row_b], atol=1e-12)


def test_component_chosen_on_first_mesh_and_reused():
    V, F = tube(n=8, m=4)
    # two equal, disjoint copies: left (x - 2) and right (x + 2); the second mesh swaps their sizes
    V_two = np.concatenate([V - [2, 0, 0], V + [2, 0, 0]])
    F_two = np.concatenate([F, F + len(V)])
    second = V_two.copy()
    second[len(V):] = (V + [2, 0, 0]) * 1.5
    cat0 = prepare(raw_category([V_two, second], F_two))
    cat1 = prepare(raw_category([V_two, second], F_two, component=1))
    assert (cat0.source_vertex_index < len(V)).all()  # tie: the one with the smaller centroid x first
    assert (cat1.source_vertex_index >= len(V)).all()
    with pytest.raises(DataPrepError, match="component 2 requested"):
        prepare(raw_category([V_two], F_two, component=2))


# ---------------------------------------------------------------- the generic source end to end


def write_dataset(root: Path, n_meshes: int = 3, seed: int = 0) -> Path:
    """A tiny generic dataset: bent tubes moved rigidly; lower half labeled 1, upper half 2."""
    rng = np.random.default_rng(seed)
    V, F = tube(n=12, m=9, r0=0.3, r1=0.15, bend=0.4)
    root.mkdir(parents=True, exist_ok=True)
    for i in range(n_meshes):
        Vi = (V * (1 + 0.2 * i)) @ random_rotation(rng).T + rng.normal(size=3)
        trimesh.Trimesh(Vi, F, process=False).export(root / f"shape_{i:02d}.ply")
    zc = V[F].mean(axis=1)[:, 2]
    (root / "labels.txt").write_text("\n".join("1" if z < 0 else "2" for z in zc) + "\n")
    return root


def generic_cfg(src: Path, out: Path, *extra: str):
    with initialize_config_dir(PREP_CONF, version_base="1.3"):
        return compose(
            "prep",
            overrides=[
                "source=generic",
                f"source.root={src}",
                "source.categories={lower: [1], upper: [2]}",
                f"out_dir={out}",
                "progress=false",
                "contact_sheet_meshes=4",
                *extra,
            ],
        )


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def prepared(tmp_path):
    src = write_dataset(tmp_path / "src")
    out = tmp_path / "prepared"
    assert run(generic_cfg(src, out)) == {"lower": "prepared", "upper": "prepared"}
    return src, out


def test_generic_end_to_end_outputs_and_noop_rerun(prepared):
    src, out = prepared
    for cat in ("lower", "upper"):
        folder = out / cat
        manifest = json.loads((folder / "manifest.json").read_text())
        assert manifest["source"] == "generic" and manifest["count"] == 3
        assert manifest["n_loops"] == 2 and manifest["loop_sizes"] == [12, 12]
        assert (folder / "contact_sheet.png").stat().st_size > 10_000
        for name in manifest["meshes"]:
            V, F = read_mesh(folder / f"{name}.ply")
            with np.load(folder / f"{name}.npz") as z:
                np.testing.assert_allclose(V, z["vertices"], atol=1e-6)
                np.testing.assert_array_equal(F, z["faces"])
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporaries left
    before = snapshot(out)
    assert run(generic_cfg(src, out)) == {"lower": "up to date", "upper": "up to date"}
    assert snapshot(out) == before
    # a changed config re-prepares; a changed input file too
    assert run(generic_cfg(src, out, "categories=[upper]", "force=true")) == {"upper": "prepared"}
    os.utime(src / "shape_01.ply", ns=(1, 1))
    assert run(generic_cfg(src, out)) == {"lower": "prepared", "upper": "prepared"}


def test_faust_source_reads_the_sig17_layout(tmp_path):
    """source=faust: meshes/train/faust/*.ply + segs/train/faust/faust_corrected.txt, labels by number."""
    flat = write_dataset(tmp_path / "flat")
    root = tmp_path / "sig17"
    (root / "meshes/train/faust").mkdir(parents=True)
    (root / "segs/train/faust").mkdir(parents=True)
    for p in flat.glob("*.ply"):
        p.rename(root / "meshes/train/faust" / p.name.replace("shape", "tr_reg"))
    (flat / "labels.txt").rename(root / "segs/train/faust/faust_corrected.txt")
    with initialize_config_dir(PREP_CONF, version_base="1.3"):
        cfg = compose("prep", overrides=["source=faust", f"source.root={root}", f"out_dir={tmp_path / 'out'}",
                                         "progress=false", "categories=[heads,hands]"])
    assert run(cfg) == {"heads": "prepared", "hands": "prepared"}  # labels 1 and 2 of the paper's code
    manifest = json.loads((tmp_path / "out/hands/manifest.json").read_text())
    assert manifest["source"] == "faust" and manifest["labels"] == ["2"] and manifest["count"] == 3
    assert manifest["meshes"] == ["tr_reg_00", "tr_reg_01", "tr_reg_02"]


def test_dataset_and_datamodule_over_prepared_data(prepared):
    _, out = prepared
    ds = PreparedCategory(out, "lower")
    assert len(ds) == 3
    item = ds[1]
    V, F, W = item["vertices"], item["faces"], item["harmonic_weights"]
    assert V.dtype == torch.float32 and F.dtype == torch.int64 and W.dtype == torch.float32
    assert [len(loop) for loop in item["loops"]] == ds.loop_sizes == [12, 12]
    b = item["loop_vertices"]
    assert torch.equal(torch.cat(item["loops"]), b)
    assert W.shape == (len(V), len(b))
    torch.testing.assert_close(W[b], torch.eye(len(b)))
    torch.testing.assert_close(W.sum(1), torch.ones(len(V)), atol=1e-5, rtol=0)
    assert (item["vertex_loop"][b] >= 0).all() and (item["vertex_loop"] >= 0).sum() == len(b)
    n = torch.linalg.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    torch.testing.assert_close(item["face_normals"], n / n.norm(dim=1, keepdim=True), atol=1e-5, rtol=0)
    assert V.abs().max() <= FIT_HALF_EXTENT + 1e-6
    assert max(ds[i]["vertices"].abs().max().item() for i in range(3)) == pytest.approx(FIT_HALF_EXTENT, abs=1e-6)
    dm = PreparedDataModule(out, "lower", batch_size=2, val_fraction=0.34, in_memory=True)
    dm.setup()
    assert len(dm.train_set) == 2 and len(dm.val_set) == 1
    batch = next(iter(dm.train_dataloader()))
    assert batch["vertices"].shape == (2, len(V), 3) and batch["loops"][0].shape == (2, 12)
    with pytest.raises(PreparedDataError, match="run `make prep` first"):
        PreparedCategory(out, "nonexistent")


def test_interrupted_write_leaves_previous_category_intact(prepared, monkeypatch):
    src, out = prepared
    before = snapshot(out)
    import data_prep.contact_sheet

    def boom(*args, **kwargs):
        raise KeyboardInterrupt  # as if the user pressed Ctrl-C while the category was being written

    monkeypatch.setattr(data_prep.contact_sheet, "write_contact_sheet", boom)
    with pytest.raises(KeyboardInterrupt):
        run(generic_cfg(src, out, "force=true"))
    assert snapshot(out) == before
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


# ---------------------------------------------------------------- bad input


def _corrupt(kind: str, src: Path) -> Path:
    """Damage the dataset in ``src``; returns the file (or folder) the error must name."""
    target = src / "shape_01.ply"
    V, F = read_mesh(target)
    if kind == "empty":
        target.write_bytes(b"")
    elif kind == "corrupt":
        target.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 99\n\x00\x13garbage")
    elif kind == "nan":
        V[5, 1] = np.nan
        trimesh.Trimesh(V, F, process=False).export(target)
    elif kind == "labels":
        target = src / "labels.txt"
        target.write_text("\n".join(target.read_text().split()[:-3]))
    elif kind == "loops":
        # same number of faces, but the lower part has one extra hole: a third boundary loop
        lower = np.nonzero(read_labels(src / "labels.txt") == "1")[0]
        Vb = np.concatenate([V, [[9, 9, 9], [9, 9, 10], [9, 10, 9]]])
        Fb = F.copy()
        Fb[lower[2 * 24 + 5]] = [len(V), len(V) + 1, len(V) + 2]  # an interior face moved away: a hole
        trimesh.Trimesh(Vb, Fb, process=False).export(target)
    elif kind == "missing":
        target = src.parent / "does_not_exist"
    else:
        raise ValueError(kind)
    return target


@pytest.mark.parametrize(
    "kind, problem",
    [
        ("empty", "empty"),
        ("corrupt", "cannot read mesh"),
        ("nan", "NaN"),
        ("labels", r"\d+ labels, but shape_00.ply has \d+ faces"),
        ("loops", "boundary loops"),
        ("missing", "source folder not found"),
    ],
)
def test_bad_input_names_file_and_damages_nothing(prepared, kind, problem):
    src, out = prepared
    before = snapshot(out)
    target = _corrupt(kind, src)
    root = target if kind == "missing" else src
    with pytest.raises(DataPrepError, match=problem) as err:
        run(generic_cfg(root, out, "force=true"))
    assert str(target) in str(err.value)
    assert snapshot(out) == before
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_part_without_boundary_and_non_manifold_edges_are_named():
    V, F = octahedron()
    with pytest.raises(DataPrepError, match="no boundary") as err:
        prepare(raw_category([V], F))
    assert "mesh0.ply" in str(err.value)
    Vg, Fg = grid(4, 3)
    Vn = np.concatenate([Vg, [[0.2, 0.1, 1.0]]])
    fin = np.concatenate([Fg, [[0, 1, len(Vg)], [1, 0, len(Vg)]]])  # edge (0, 1) in three faces
    with pytest.raises(DataPrepError, match="1 non-manifold edge ") as err:
        check_manifold(fin, "fin.ply")
    assert "fin.ply" in str(err.value)
    with pytest.raises(DataPrepError, match="1 non-manifold edge ") as err:
        prepare(raw_category([Vn], fin))
    assert "mesh0.ply" in str(err.value)


def test_command_line_reports_bad_input_with_exit_status_2(tmp_path):
    out = tmp_path / "prepared"
    cmd = [sys.executable, "-m", "data_prep", "source=generic", f"source.root={tmp_path / 'nowhere'}",
           "source.categories={a: [1]}", f"out_dir={out}"]
    proc = subprocess.run(cmd, check=False, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert f"{tmp_path / 'nowhere'}: source folder not found" in proc.stdout + proc.stderr
    assert not out.exists()


# ---------------------------------------------------------------- property tests: malformed files


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=400), suffix=st.sampled_from([".ply", ".obj", ".off", ".stl"]))
def test_read_mesh_raises_only_dataprep_errors(tmp_path, data, suffix):
    path = tmp_path / f"m{suffix}"
    path.write_bytes(data)
    try:
        V, F = read_mesh(path)
    except DataPrepError as err:
        assert str(path) in str(err)
    else:
        assert V.ndim == 2 and V.shape[1] == 3 and F.shape[1] == 3


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    header=st.sampled_from(["ply\nformat ascii 1.0\n", "ply\nformat binary_little_endian 1.0\n", "OFF\n", ""]),
    body=st.text(alphabet="0123456789 .-\nenaelmtvrxfcpoyidstu", max_size=300),
)
def test_read_mesh_on_malformed_text_raises_only_dataprep_errors(tmp_path, header, body):
    for suffix in (".ply", ".off", ".obj"):
        path = tmp_path / f"t{suffix}"
        path.write_text(header + body)
        try:
            read_mesh(path)
        except DataPrepError as err:
            assert str(path) in str(err)


def _check_prepare_contract(V_list, F):
    """prepare() either raises a DataPrepError naming one of the meshes, or returns a valid category."""
    try:
        cat = prepare(raw_category(V_list, F))
    except DataPrepError as err:
        assert any(f"mesh{i}.ply" in str(err) for i in range(len(V_list)))
        return False
    b = np.concatenate(cat.loops)
    for m in cat.meshes:
        np.testing.assert_allclose(m.harmonic_weights[b], np.eye(len(b)), atol=1e-12)
        np.testing.assert_allclose(m.harmonic_weights.sum(axis=1), 1.0, atol=1e-8)
        assert np.abs(m.vertices).max() <= FIT_HALF_EXTENT + 1e-12
    return True


@settings(max_examples=60, deadline=None)
@given(data=st.data(), n_vertices=st.integers(1, 9), seed=st.integers(0, 2**16))
def test_prepare_on_arbitrary_small_meshes_raises_only_dataprep_errors(data, n_vertices, seed):
    """Random vertex and face arrays (indices mostly in range, sometimes not; sometimes NaN)."""
    V = np.random.default_rng(seed).normal(size=(n_vertices, 3))
    if data.draw(st.booleans()):
        V[data.draw(st.integers(0, n_vertices - 1)), data.draw(st.integers(0, 2))] = np.nan
    index = st.integers(0, n_vertices - 1) if data.draw(st.booleans()) else st.integers(-1, n_vertices)
    faces = data.draw(st.lists(st.tuples(index, index, index), min_size=1, max_size=14))
    _check_prepare_contract([V, V + 1.0], np.array(faces, dtype=np.int64))


@settings(max_examples=60, deadline=None)
@given(keep=st.lists(st.booleans(), min_size=50, max_size=50), seed=st.integers(0, 2**16))
def test_prepare_on_random_pieces_of_a_grid(keep, seed):
    """Random face subsets of a 6 x 6 grid (holes, several components, bow-ties), jittered in 3D."""
    V, F = grid(6, 6)
    F = F[np.array(keep)] if any(keep) else F[:1]
    rng = np.random.default_rng(seed)
    V = V + rng.normal(scale=0.02, size=V.shape)
    _check_prepare_contract([V, V @ random_rotation(rng).T], F)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(max_size=200))
def test_label_file_of_any_content_is_accepted_or_named(tmp_path, text):
    src = tmp_path / "src"
    if not src.exists():
        write_dataset(src, n_meshes=2)
    (src / "labels.txt").write_text(text)
    try:
        run(generic_cfg(src, tmp_path / "out", "force=true"))
    except DataPrepError as err:
        assert str(src / "labels.txt") in str(err) or str(src / "shape_00.ply") in str(err)


# ---------------------------------------------------------------- Anny source (no model build)


def test_anny_sampling_is_seeded_and_within_limits():
    from data_prep.sources.anny_source import FINGER_CURL, FINGER_JITTER, POSE_LIMITS, sample_parameters

    ranges = {"gender": [0.0, 1.0], "age": [0.5, 1.0]}
    p1, r1 = sample_parameters(16, 7, "R", ranges, 1.0)
    p2, r2 = sample_parameters(16, 7, "R", ranges, 1.0)
    p3, _ = sample_parameters(16, 8, "R", ranges, 1.0)
    assert all(torch.equal(p1[k], p2[k]) for k in p1) and all(torch.equal(r1[k], r2[k]) for k in r1)
    assert not torch.equal(p1["age"], p3["age"])
    assert p1["age"].min() >= 0.5 and p1["age"].max() <= 1.0
    for R in r1.values():  # proper rotations
        torch.testing.assert_close(R @ R.transpose(1, 2), torch.eye(3, dtype=R.dtype).expand_as(R))
    # jaw: single-axis rotation about x within [0, 0.25]
    jaw = r1["jaw"]
    angle = torch.atan2(jaw[:, 2, 1], jaw[:, 1, 1])
    lo, hi = POSE_LIMITS[("jaw", "x")]
    assert (angle >= lo - 1e-12).all() and (angle <= hi + 1e-12).all() and angle.std() > 0.01
    # finger 3 middle joint: curl + jitter about x
    f = r1["finger3-2.R"]
    angle = torch.atan2(f[:, 2, 1], f[:, 1, 1])
    assert (angle >= FINGER_CURL[0] - FINGER_JITTER - 1e-12).all()
    assert (angle <= FINGER_CURL[1] + FINGER_JITTER + 1e-12).all()
    _, r0 = sample_parameters(4, 7, "R", ranges, 0.0)  # pose_scale 0: rest pose
    assert all(torch.allclose(R, torch.eye(3, dtype=R.dtype).expand_as(R)) for R in r0.values())


def test_quad_scores_decide_per_quad():
    from data_prep.sources.anny_source import quad_scores

    V, F = grid(4, 4)  # faces 2i, 2i+1 form quad i, like Anny's triangulation
    rng = np.random.default_rng(0)
    per_vertex = rng.uniform(size=(len(V), 3))
    s = quad_scores(F, per_vertex)
    for q in range(len(F) // 2):
        verts = np.unique(F[2 * q : 2 * q + 2])
        assert len(verts) == 4
        np.testing.assert_allclose(s[2 * q], per_vertex[verts].sum(axis=0))
        np.testing.assert_allclose(s[2 * q + 1], per_vertex[verts].sum(axis=0))
    np.testing.assert_allclose(quad_scores(F[:-1], per_vertex), per_vertex[F[:-1]].sum(axis=1))  # odd: per face


@pytest.mark.slow
def test_anny_source_small(tmp_path):
    """Builds the Anny model (about a minute on a machine without Anny's cache, a few seconds with it)."""
    pytest.importorskip("anny")
    with initialize_config_dir(PREP_CONF, version_base="1.3"):
        cfg = compose("prep", overrides=["source.n_meshes=3", f"out_dir={tmp_path}", "progress=false",
                                         "categories=[hands,torsos]", "contact_sheet_meshes=3"])
    assert run(cfg) == {"hands": "prepared", "torsos": "prepared"}
    hands, torsos = PreparedCategory(tmp_path, "hands"), PreparedCategory(tmp_path, "torsos")
    assert len(hands) == 3 and hands.loop_sizes == [20] and hands[0]["vertices"].shape == (1609, 3)
    assert torsos.n_loops == 5
    assert run(cfg) == {"hands": "up to date", "torsos": "up to date"}


def test_the_names_conf_prep_chooses_among_are_the_ones_the_sources_implement():
    from data_prep.settings import SEAM_CUTS, SIDES
    from data_prep.sources.anny_source import BONE_CUTS, SIDE_LETTERS

    assert SEAM_CUTS == ("quads", *BONE_CUTS) and tuple(SIDE_LETTERS) == SIDES
