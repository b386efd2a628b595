"""Anny source (the default, installable from PyPI): seeded random bodies, identity × pose, like FAUST.

One full-body Anny model is built once; ``n_meshes`` bodies are sampled (phenotypes uniform in configured
ranges, joint rotations uniform within plausible limits), posed in batched forward passes, and every
category is cut out of the same bodies, as FAUST's categories all come from the same scans. Every face
gets one label: Anny's texture segmentation (head, hand.R, foot.R, ...) and, for the ``body`` label, the
group of the bones that skin it most (torso, arm.R, forearm.R, ...). The result is a RawCategory per
category, prepared by the same pipeline as the generic and FAUST sources.

Pose axes (checked by rendering, Anny 0.6 ``local-bone`` parameterization, legacy full-body rig):
finger and thumb bones flex about local +x and spread about z; the jaw opens about +x; the elbow
(lowerarm01) flexes about +x; upperarm01/upperleg01 swing about x and z; forearm twist is about y.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import torch

from data_prep.errors import DataPrepError
from data_prep.pipeline import RawCategory, SourceMesh
from data_prep.settings import SEAM_CUTS, SIDES
from deepcurrents.geometry.rotations import coordinate_rotation

# Segmentation labels (anny/data/segmentation) forming each category; "{s}" is the side (R or L).
# Heads keep the mouth and eye cavities: together with them the head is one surface with one (neck) loop.
CATEGORY_LABELS = {
    "hands": ["hand.{s}"],
    "heads": ["head", "mouth_cavity", "eye_cavity.L", "eye_cavity.R"],
    "feet": ["foot.{s}"],
    "torsos": ["torso"],
    "arms": ["arm.{s}"],
    "forearms": ["forearm.{s}"],
    "thighs": ["thigh.{s}"],
    "shins": ["shin.{s}"],
}
# ``side: both`` (a whole body, for stitching): a sided category c becomes two, c_R and c_L.
SIDE_LETTERS = {"R": ("R",), "L": ("L",), "both": ("R", "L")}

# The ``body`` label (trunk and limbs) is split by bone groups: a face goes to the group with the largest
# skinning weight summed over the four vertices of its quad (see quad_scores).
BONE_GROUPS = [
    ("torso", r"root|spine\d+|pelvis\.[LR]|breast\.[LR]|clavicle\.[LR]|neck\d+"),
    ("arm.{s}", r"(shoulder01|upperarm0\d)\.{s}"),
    ("forearm.{s}", r"(lowerarm0\d|wrist)\.{s}"),
    ("thigh.{s}", r"upperleg0\d\.{s}"),
    ("shin.{s}", r"(lowerleg0\d|foot)\.{s}"),
]

# Borders between bone groups (the only labels that follow the quads; texture labels meet in planar loops):
# ``seam_cut: plane`` cuts each along its plane (data_prep.seam_cut). "{s}": every prepared side.
BONE_SEAMS = [("torso", "arm.{s}"), ("arm.{s}", "forearm.{s}"), ("torso", "thigh.{s}"), ("thigh.{s}", "shin.{s}")]
# Per seam_cut, the bone seams cut otherwise than along their plane (data_prep.seam_cut.cut_seams): ("across",
# joint, tip) across the limb's bone from the joint to the tip, or ("mitre", head, joint, tip) through a bent joint at
# the bisector of its two bones; a point is "bone:head" or "bone:tail" on the rest body.
_ACROSS = {("torso", "arm.{s}"): ("across", "upperarm01.{s}:head", "upperarm02.{s}:tail"),     # shoulder -> elbow
           ("torso", "thigh.{s}"): ("across", "upperleg01.{s}:head", "upperleg02.{s}:tail")}   # hip -> knee
_ELBOW = ("arm.{s}", "forearm.{s}")
BONE_CUTS = {
    "plane": {},
    # shoulders and hips across the limb's bone: round arm and thigh openings
    "across": _ACROSS,
    # and the elbows (bent at rest, so their least-squares plane is oblique to both bones):
    # through the joint at the bisector, or across the forearm's bone past the old border (the arm keeps the elbow)
    "mitre": {**_ACROSS, _ELBOW: ("mitre", "upperarm01.{s}:head", "upperarm02.{s}:tail", "lowerarm02.{s}:tail")},
    "across_elbows": {**_ACROSS, _ELBOW: ("across", "lowerarm01.{s}:head", "lowerarm02.{s}:tail")},
}

# Contact sheet view direction per category (Anny's front faces -y; None: the part's thinnest side).
CATEGORY_VIEWS = {"heads": (0.6, 1.0, 0.0), "torsos": (0.0, 1.0, 0.0)}

# Joint rotation limits in radians, (bone, local axis) -> (low, high), sampled uniformly and scaled by
# ``pose_scale``. "{s}" is expanded to both sides for the torso's shoulders and hips, else to ``side``.
POSE_LIMITS = {
    # hands: wrist, thumb, finger spread (the flexion of fingers 2-5 is FINGER_CURL below)
    ("wrist.{s}", "x"): (-0.5, 0.5),
    ("wrist.{s}", "z"): (-0.3, 0.3),
    ("finger1-1.{s}", "x"): (-0.1, 0.5),
    ("finger1-1.{s}", "z"): (-0.15, 0.3),
    ("finger1-2.{s}", "x"): (-0.1, 0.6),
    ("finger1-3.{s}", "x"): (-0.1, 0.6),
    **{(f"finger{k}-1.{{s}}", "z"): (-0.15, 0.15) for k in range(2, 6)},
    # feet: ankle and toes
    ("foot.{s}", "x"): (-0.4, 0.4),
    ("foot.{s}", "z"): (-0.2, 0.2),
    **{(f"toe{k}-1.{{s}}", "x"): (-0.4, 0.4) for k in range(1, 6)},
    # heads: neck, head, jaw (opens for positive x only)
    **{(f"neck0{k}", a): (-0.15, 0.15) for k in (1, 2, 3) for a in "xyz"},
    **{("head", a): (-0.25, 0.25) for a in "xyz"},
    ("jaw", "x"): (0.0, 0.25),
    # torsos: spine, clavicles, shoulders and hips on both sides
    **{(f"spine0{k}", a): (-0.08, 0.08) for k in range(1, 6) for a in "xyz"},
    **{(f"clavicle.{t}", "z"): (-0.1, 0.1) for t in "LR"},
    **{(f"upperarm01.{t}", a): (-0.5, 0.5) for t in "LR" for a in "xz"},
    **{(f"upperleg01.{t}", "x"): (-0.5, 0.5) for t in "LR"},
    **{(f"upperleg01.{t}", "z"): (-0.25, 0.25) for t in "LR"},
    # arms and forearms: upper-arm twist, elbow flexion, forearm twist
    ("upperarm02.{s}", "y"): (-0.5, 0.5),
    ("lowerarm01.{s}", "x"): (0.0, 1.3),
    ("lowerarm02.{s}", "y"): (-0.7, 0.7),
}
# Fingers 2-5: one curl per finger, shared by its three joints with a small jitter each (fingers curl as
# a whole; independent joints give implausible zig-zags).
FINGER_CURL = (-0.1, 1.1)
FINGER_JITTER = 0.15

def sample_parameters(n: int, seed: int, side: str, phenotype_ranges: dict, pose_scale: float):
    """Seeded phenotypes {label: (n,)} and local bone rotations {bone: (n, 3, 3)}; ``side`` R, L or both
    (both: every sided joint on each side, drawn independently; R and L alone draw as they always have)."""
    g = torch.Generator().manual_seed(int(seed))

    def uniform(lo, hi):
        return lo + (hi - lo) * torch.rand(n, generator=g, dtype=torch.float64)

    phenotypes = {k: uniform(float(lo), float(hi)) for k, (lo, hi) in phenotype_ranges.items()}
    rotations: dict[str, torch.Tensor] = {}

    def rotate(bone: str, axis: str, angle: torch.Tensor):
        R = coordinate_rotation(axis, angle * pose_scale)
        rotations[bone] = rotations[bone] @ R if bone in rotations else R

    sides = SIDE_LETTERS[side]
    for (bone, axis), (lo, hi) in POSE_LIMITS.items():
        for s in sides if "{s}" in bone else sides[:1]:
            rotate(bone.format(s=s), axis, uniform(lo, hi))
    for s in sides:
        for k in range(2, 6):
            curl = uniform(*FINGER_CURL)
            for j in (1, 2, 3):
                rotate(f"finger{k}-{j}.{s}", "x", curl + uniform(-FINGER_JITTER, FINGER_JITTER))
    return phenotypes, rotations


def quad_scores(F: np.ndarray, per_vertex: np.ndarray) -> np.ndarray:
    """Per-face scores summed over the face's vertices, or over its quad's four vertices when the faces
    come in quad pairs (Anny's triangulation: faces 2i and 2i+1 split quad i). Deciding per quad keeps
    cut lines on quad edges: straight loops instead of zig-zags along the quads' diagonals."""
    score = per_vertex[F].sum(axis=1)
    if len(F) % 2:
        return score
    a, b = F[0::2], F[1::2]
    in_a = (b[:, :, None] == a[:, None, :]).any(axis=2)  # (quads, 3): vertex of b already in a
    if not (in_a.sum(axis=1) == 2).all():
        return score  # not quad pairs
    extra = b[np.arange(len(b)), np.argmin(in_a, axis=1)]  # the one vertex of b not in a
    quad = per_vertex[a].sum(axis=1) + per_vertex[extra]
    return np.repeat(quad, 2, axis=0)


def face_labels(model, side: str) -> np.ndarray:
    """One string label per face of the full-body model (see module docstring); ``side`` R, L or both: the
    limb bone groups of those sides (the other side's limbs stay ``body.other``)."""
    import yaml
    from anny.face_segmentation import get_face_segmentation_mask
    from anny.paths import get_anny_root_dir

    with open(get_anny_root_dir() / "data/segmentation/body_parts_segmentation.yaml") as f:
        names = yaml.safe_load(f)["colors"]
    F = model.faces.cpu().numpy()
    labels = np.full(len(F), "", dtype=object)
    for name in names:
        labels[get_face_segmentation_mask(model, [name]).cpu().numpy()] = name
    # split "body" by the dominant bone group of each face
    bone_group = np.full(len(model.bone_labels), -1)
    sided = [(g, p, s) for g, p in BONE_GROUPS for s in (SIDE_LETTERS[side] if "{s}" in g else ("",))]
    groups = [g.format(s=s) for g, _, s in sided]
    for gi, (_, pattern, s) in enumerate(sided):
        rx = re.compile(pattern.replace("{s}", s))
        for bi, bone in enumerate(model.bone_labels):
            if rx.fullmatch(bone):
                bone_group[bi] = gi
    idx = model.vertex_bone_indices.cpu().numpy()
    w = model.vertex_bone_weights.cpu().numpy()
    per_vertex = np.zeros((len(idx), len(groups) + 1))  # last column: bones of no group
    np.add.at(per_vertex, (np.arange(len(idx))[:, None].repeat(idx.shape[1], 1), bone_group[idx]), w)
    per_face = quad_scores(F, per_vertex).argmax(axis=1)
    body = labels == "body"
    split = np.array(groups + ["body.other"], dtype=object)[per_face]
    labels[body] = split[body]
    if (labels == "").any():
        labels[labels == ""] = "unlabeled"
    return labels.astype(str)


def build_model():
    import anny

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the legacy constructor warns that Anny(...) is the newer API
        return anny.create_fullbody_model(triangulate_faces=True)


def _check(categories: list[str], side: str) -> None:
    """The side and the (unsided) category names a source config may give, else `DataPrepError`."""
    if side not in SIDES:
        raise DataPrepError("anny", f"side must be 'R', 'L' or 'both', got {side!r}")
    unknown = [c for c in categories if c not in CATEGORY_LABELS]
    if unknown:
        raise DataPrepError("anny", f"unknown categories {unknown}; known: {sorted(CATEGORY_LABELS)}")


def category_names(categories: list[str], side: str) -> list[str]:
    """The categories a source config prepares: with ``side: both`` each sided category c is c_R and c_L
    (unsided ones, heads and torsos, stay one); with R or L the names as given."""
    _check(categories, side)
    if side != "both":
        return list(categories)
    names = []
    for c in categories:
        names += [f"{c}_{s}" for s in SIDE_LETTERS[side]] if _is_sided(c) else [c]
    return names


def _is_sided(category: str) -> bool:
    return any("{s}" in lab for lab in CATEGORY_LABELS[category])


def _split_name(name: str, side: str) -> tuple[str, str]:
    """(category, side) of a prepared category name (``hands_L`` -> (hands, L) when side is both)."""
    if side == "both" and name not in CATEGORY_LABELS and name[-2:] in ("_R", "_L"):
        return name[:-2], name[-1]
    return name, side


def load_anny(
    categories: list[str],
    n_meshes: int,
    seed: int,
    side: str,
    phenotype_ranges: dict,
    pose_scale: float,
    batch_size: int,
    progress=None,
    seam_cut: str = "quads",
) -> list[RawCategory]:
    """Sample, pose and label ``n_meshes`` bodies; one RawCategory per requested category (names as
    :func:`category_names` gives them: ``hands_L`` with ``side: both``).

    ``seam_cut``: ``quads`` keeps the bone-group borders on Anny's quad edges; ``plane`` cuts each along the
    plane fit to it on the rest body (data_prep.seam_cut), the same cut on every body; ``across`` cuts the
    shoulders and hips across the limb's bone instead, the elbows and knees as ``plane``; ``mitre`` and
    ``across_elbows`` also cut the elbows, through the joint at the bisector of its bones or across the forearm's
    bone (BONE_CUTS)."""
    split = [_split_name(c, side) for c in categories]
    _check([c for c, _ in split], side)
    if seam_cut not in SEAM_CUTS:
        raise DataPrepError("anny", f"seam_cut must be one of {list(SEAM_CUTS)}, got {seam_cut!r}")
    model = build_model()
    phenotypes, rotations = sample_parameters(n_meshes, seed, side, phenotype_ranges, pose_scale)
    bad = [b for b in rotations if b not in model.bone_labels]
    if bad:
        raise DataPrepError("anny", f"bones {bad} are not in this Anny rig")
    vertices = []
    with torch.no_grad():
        for start in range(0, n_meshes, batch_size):
            sl = slice(start, min(start + batch_size, n_meshes))
            pose = {}
            for bone, R in rotations.items():
                T = torch.eye(4, dtype=torch.float64).repeat(sl.stop - sl.start, 1, 1)
                T[:, :3, :3] = R[sl]
                pose[bone] = T
            out = model(pose_parameters=pose, phenotype_kwargs={k: v[sl] for k, v in phenotypes.items()})
            vertices.append(out["vertices"].cpu().numpy())
            if progress is not None:
                progress(sl.stop - sl.start)
    vertices = np.concatenate(vertices)
    F = model.faces.cpu().numpy().astype(np.int64)
    labels = face_labels(model, side)
    info = {}
    if seam_cut != "quads":
        from data_prep.seam_cut import cut_seams

        with torch.no_grad():
            rest = model()
        template = rest["vertices"][0].cpu().numpy().astype(np.float64)
        heads, tails = (rest[k][0].cpu().numpy().astype(np.float64) for k in ("rest_bone_heads", "rest_bone_tails"))
        bones = list(model.bone_labels)

        def point(name: str, t: str) -> np.ndarray:
            bone, end = name.format(s=t).split(":")
            return (heads if end == "head" else tails)[bones.index(bone)]

        def cut(seam, t):
            how = BONE_CUTS[seam_cut].get(seam)
            return None if how is None else (how[0], *(point(name, t) for name in how[1:]))

        seams = [(a.format(s=t), b.format(s=t), cut((a, b), t)) for t in SIDE_LETTERS[side] for a, b in BONE_SEAMS]
        vertices, F, labels, info["seam_cuts"] = cut_seams(template, vertices, F, labels, seams)
    meshes = [SourceMesh(f"anny_{i:04d}", vertices[i], f"anny body {i} (seed {seed})") for i in range(n_meshes)]
    per_mesh = [{k: round(float(v[i]), 6) for k, v in phenotypes.items()} for i in range(n_meshes)]
    return [
        RawCategory(
            name=name,
            faces=F,
            face_labels=labels,
            labels=[lab.format(s=s) for lab in CATEGORY_LABELS[c]],
            meshes=meshes,
            component=0,
            up=(0.0, 0.0, 1.0),  # Anny is z-up
            view=CATEGORY_VIEWS.get(c),
            info={"phenotypes": per_mesh, **info},
        )
        for name, (c, s) in zip(categories, split)
    ]
