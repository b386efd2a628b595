"""Boundary curves: the paper's parametric loops, circles, and validated polyline files.

A boundary is a list of closed loops, each a (V, 3) float tensor whose last vertex connects back to the
first (no repeated closing vertex in memory). Orientation matters: it fixes the sign of α and the
orientation of the learned surface (right-hand rule).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from deepcurrents.errors import DeepCurrentsError
from deepcurrents.geometry.biot_savart import biot_savart_peak_bytes, loops_to_segments
from deepcurrents.utils.memory import require_memory

# The paper samples each analytic loop at t = 2πk/100, k = 0..99 (§5.1).
PAPER_VERTICES_PER_LOOP = 100


class BoundaryError(DeepCurrentsError, ValueError):
    """A boundary curve (name, file or array) that cannot be used; the message names the problem."""


def _t(n: int) -> torch.Tensor:
    return torch.arange(n, dtype=torch.float64) * (2 * math.pi / n)


def circle(n: int = PAPER_VERTICES_PER_LOOP, radius: float = 0.5, z: float = 0.0,
           clockwise: bool = False) -> list[torch.Tensor]:
    """One circle in the plane z = const, counter-clockwise seen from +z unless ``clockwise``."""
    t = _t(n)
    if clockwise:
        t = -t
    return [torch.stack([radius * torch.cos(t), radius * torch.sin(t), torch.full_like(t, z)], -1)]


def coaxial_circles(n: int = PAPER_VERTICES_PER_LOOP, radius: float = 0.5, half_height: float = 0.25
                    ) -> list[torch.Tensor]:
    """Two circles at z = ±half_height, oppositely oriented, so that they bound a catenoid (or two disks)."""
    return circle(n, radius, -half_height) + circle(n, radius, half_height, clockwise=True)


def trefoil(n: int = PAPER_VERTICES_PER_LOOP) -> list[torch.Tensor]:
    """(1/6)(sin t + 2 sin 2t, cos t − 2 cos 2t, −sin 3t) (§5.1)."""
    t = _t(n)
    return [torch.stack([torch.sin(t) + 2 * torch.sin(2 * t), torch.cos(t) - 2 * torch.cos(2 * t),
                         -torch.sin(3 * t)], -1) / 6]


def hopf_link(n: int = PAPER_VERTICES_PER_LOOP) -> list[torch.Tensor]:
    """(0.6 cos t − 0.3, 0.6 sin t, 0) and (0.6 cos t + 0.3, 0, 0.6 sin t) (§5.1)."""
    t = _t(n)
    z = torch.zeros_like(t)
    return [torch.stack([0.6 * torch.cos(t) - 0.3, 0.6 * torch.sin(t), z], -1),
            torch.stack([0.6 * torch.cos(t) + 0.3, z, 0.6 * torch.sin(t)], -1)]


def borromean_rings(n: int = PAPER_VERTICES_PER_LOOP) -> list[torch.Tensor]:
    """Three orthogonal ellipses with semi-axes 0.6 and 0.3 (§5.1)."""
    t = _t(n)
    z = torch.zeros_like(t)
    c, s = torch.cos(t), torch.sin(t)
    return [torch.stack([z, 0.6 * c, 0.3 * s], -1),
            torch.stack([0.3 * c, z, 0.6 * s], -1),
            torch.stack([0.6 * c, 0.3 * s, z], -1)]


NAMED_BOUNDARIES: dict[str, Callable[..., list[torch.Tensor]]] = {
    "circle": circle,
    "coaxial_circles": coaxial_circles,
    "trefoil": trefoil,
    "hopf": hopf_link,
    "borromean": borromean_rings,
}


def named_boundary(name: str, **kwargs) -> list[torch.Tensor]:
    """A boundary from `NAMED_BOUNDARIES` by name; unknown names list the known ones."""
    if name not in NAMED_BOUNDARIES:
        raise BoundaryError(f"unknown boundary {name!r}; known: {', '.join(sorted(NAMED_BOUNDARIES))}, "
                            f"or a polyline file (boundary=file boundary.path=...)")
    build = NAMED_BOUNDARIES[name]
    n = kwargs.get("n")
    if isinstance(n, int) and n > PAPER_VERTICES_PER_LOOP:  # refused before anything of size n is allocated
        loops = len(build(**{**kwargs, "n": 3}))
        require_memory(biot_savart_peak_bytes(loops * n), f"a boundary of {loops} loop(s) of boundary.n={n} vertices "
                       "(its Biot–Savart field's temporaries)", "lower boundary.n")
    return build(**kwargs)


# Two consecutive vertices closer than this (relative to the loop's bounding-box diagonal) are "repeated".
_REPEAT_TOL = 1e-9
# A coordinate beyond this is no curve of a domain of the method's size (U is about [-1, 1]³): a unit or
# scale mistake. Checked before the repeated-vertex test, whose tolerance such a vertex would blow up, and
# long before α ~ 1/r² over- or underflows in float32.
MAX_ABS_COORDINATE = 1e3
# Every .npy file starts with these bytes (numpy's format, version-independent).
NPY_MAGIC = b"\x93NUMPY"


def validate_loop(v: np.ndarray, where: str, close: bool = False) -> np.ndarray:
    """Check one loop read from a file and return it as (V, 3) float64 without the closing vertex.

    A loop in a file must be *explicitly closed*: its last vertex repeats its first. With ``close=True`` an
    open loop is closed by the segment from its last vertex back to its first.
    """
    if v.ndim != 2 or v.shape[1] != 3:
        raise BoundaryError(f"{where}: expected rows of 3 coordinates (x y z), got an array of shape {v.shape}")
    if not np.isfinite(v).all():
        bad = int(np.argwhere(~np.isfinite(v).all(1))[0, 0])
        raise BoundaryError(f"{where}: vertex {bad} has a NaN or infinite coordinate: {v[bad].tolist()}")
    if len(v) and np.abs(v).max() > MAX_ABS_COORDINATE:
        bad = int(np.argmax(np.abs(v).max(1)))
        raise BoundaryError(f"{where}: vertex {bad} lies at {v[bad].tolist()}, far outside the domain (a coordinate "
                            f"beyond ±{MAX_ABS_COORDINATE:g}); check the file's units, or scale the curve into "
                            "data.domain")
    diag = float(np.linalg.norm(v.max(0) - v.min(0))) if len(v) else 0.0
    tol = _REPEAT_TOL * max(diag, 1.0)
    if len(v) >= 2 and np.linalg.norm(v[-1] - v[0]) <= tol:
        v = v[:-1]
    elif not close:
        raise BoundaryError(f"{where}: the loop is not closed (its last vertex {v[-1].tolist()} differs from "
                            f"its first {v[0].tolist()}); repeat the first vertex at the end, or set "
                            f"boundary.close_loops=true to close it with a straight segment")
    if len(v) < 3:
        raise BoundaryError(f"{where}: a closed loop needs at least 3 distinct vertices, got {len(v)}")
    step = np.linalg.norm(np.diff(np.concatenate([v, v[:1]]), axis=0), axis=1)
    if (step <= tol).any():
        i = int(np.argmax(step <= tol))
        raise BoundaryError(f"{where}: vertices {i} and {(i + 1) % len(v)} are repeated (identical "
                            f"consecutive vertices make a zero-length segment)")
    return v


def _read_txt(path: Path) -> list[np.ndarray]:
    """Whitespace-separated x y z rows; blank lines separate loops; '#' starts a comment."""
    loops, cur = [], []
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise BoundaryError(f"{path}: not a text file of x y z rows (byte {e.start} is not UTF-8 text)") from None
    for lineno, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            if cur:
                loops.append(cur)
                cur = []
            continue
        parts = line.replace(",", " ").split()
        try:
            row = [float(p) for p in parts]
        except ValueError:
            raise BoundaryError(f"{path}:{lineno}: not a row of numbers: {line!r}") from None
        if len(row) != 3:
            raise BoundaryError(f"{path}:{lineno}: expected 3 coordinates, got {len(row)}: {line!r}")
        cur.append(row)
    if cur:
        loops.append(cur)
    return [np.asarray(lp, dtype=np.float64) for lp in loops]


def load_polyline_file(path: str | Path, close: bool = False) -> list[torch.Tensor]:
    """Read closed loops from a .txt (rows x y z, blank line between loops) or .npy file.

    A .npy file holds one loop (V, 3) or several loops of equal length (L, V, 3). Each loop repeats its
    first vertex at the end unless ``close`` is set. Raises `BoundaryError` naming the file and the problem.
    """
    path = Path(path)
    if not path.is_file():
        raise BoundaryError(f"boundary file {path} does not exist")
    if path.suffix == ".txt":
        raw = _read_txt(path)
    elif path.suffix == ".npy":
        with open(path, "rb") as fh:
            if fh.read(len(NPY_MAGIC)) != NPY_MAGIC:
                raise BoundaryError(f"{path}: not a readable numeric .npy array (no .npy header: another format, "
                                    "or corrupt)")
        try:
            arr = np.load(path, allow_pickle=False)
        except ValueError as e:
            if "pickled" in str(e) or "Object arrays" in str(e):  # object arrays are never unpickled
                raise BoundaryError(f"{path}: not a numeric .npy array (it holds Python objects, which are never "
                                    "loaded)") from None
            raise BoundaryError(f"{path}: not a readable .npy array ({e})") from None
        except Exception as e:  # noqa: BLE001 - any unreadable file becomes one clear error
            raise BoundaryError(f"{path}: not a readable .npy array ({e})") from None
        if not np.issubdtype(arr.dtype, np.number):
            raise BoundaryError(f"{path}: expected a numeric array, got dtype {arr.dtype}")
        arr = arr.astype(np.float64)
        raw = [arr] if arr.ndim == 2 else list(arr) if arr.ndim == 3 else [arr]
    else:
        raise BoundaryError(f"{path}: unsupported boundary file type {path.suffix!r} (use .txt or .npy)")
    if not raw:
        raise BoundaryError(f"{path}: no vertices found")
    return [torch.from_numpy(validate_loop(v, f"{path} (loop {i})", close)) for i, v in enumerate(raw)]


def save_polyline_txt(loops: list[torch.Tensor], path: str | Path) -> None:
    """Write loops in the .txt format `load_polyline_file` reads (explicitly closed)."""
    with open(path, "w") as fh:
        for i, v in enumerate(loops):
            if i:
                fh.write("\n")
            fh.writelines(f"{p[0]:.9g} {p[1]:.9g} {p[2]:.9g}\n" for p in torch.cat([v, v[:1]]).tolist())


class Boundary:
    """A set of closed, oriented loops Γ = ∪ Γ_i (a boundary of a surface).

    Attributes:
        loops: list of (V_i, 3) float64 tensors.
    """

    def __init__(self, loops: list[torch.Tensor]):
        if not loops:
            raise BoundaryError("a boundary needs at least one loop")
        self.loops = [torch.as_tensor(v, dtype=torch.float64) for v in loops]

    @classmethod
    def from_config(cls, name: str, path: str | None = None, close_loops: bool = False, **kwargs) -> Boundary:
        if name == "file":
            if not path:
                raise BoundaryError("boundary=file needs boundary.path=<file.txt|file.npy>")
            return cls(load_polyline_file(path, close=close_loops))
        return cls(named_boundary(name, **kwargs))

    def segments(self, dtype: torch.dtype = torch.float32) -> torch.Tensor:
        """(S, 2, 3) segment endpoints of all loops."""
        return loops_to_segments(self.loops).to(dtype)

    def vertices(self) -> torch.Tensor:
        """(ΣV_i, 3) all loop vertices."""
        return torch.cat(self.loops, 0)

    def total_length(self) -> float:
        seg = self.segments(torch.float64)
        return float((seg[:, 1] - seg[:, 0]).norm(dim=-1).sum())

    def __len__(self) -> int:
        return len(self.loops)


# f is free on ∂U, so a surface ending on the walls competes with one spanning Γ: a saddle square reaching 0.8
# in [-1, 1]³ gave a band to the walls of area 1.55 instead of its 3.19 minimal surface. A loop is flagged when
# the band from it straight to its nearest walls (area ≈ ∫_Γ d_wall ds) is smaller than the vector area
# |½∮ γ × dγ|, a lower bound of every surface spanning it, or when it comes closer to a wall than this share
# of the domain's width (0.08 in the paper's U; the paper's Hopf link comes to 0.1, its band 1.61 > 1.13).
WALL_MARGIN_FRACTION = 0.04


def wall_band(v: torch.Tensor, lo: float, hi: float) -> tuple[float, float, float]:
    """(closest distance to a wall, area of the band from the loop to its nearest walls, vector area) of one
    closed loop (V, 3) in [lo, hi]³."""
    w = torch.roll(v, -1, 0)
    mid, length = (v + w) / 2, (w - v).norm(dim=1)
    d = torch.minimum(mid - lo, hi - mid).min(1).values
    vector_area = 0.5 * torch.linalg.cross(v, w, dim=1).sum(0).norm()
    return float(torch.minimum(v - lo, hi - v).min()), float((d * length).sum()), float(vector_area)


def check_inside_domain(boundary: Boundary, domain) -> float:
    """Refuse loops that leave U = [lo, hi]³ (the mass is only sampled there); warn when a surface ending on the
    walls may be cheaper than one spanning a loop (see `WALL_MARGIN_FRACTION`). Returns Γ's smallest distance
    to the walls."""
    import logging

    lo, hi = float(domain[0]), float(domain[1])
    margin = WALL_MARGIN_FRACTION * (hi - lo)
    closest = math.inf
    for i, v in enumerate(boundary.loops):
        outside = ((v < lo) | (v > hi)).any(1)
        if outside.any():
            k = int(torch.nonzero(outside)[0, 0])
            raise BoundaryError(f"boundary loop {i}: vertex {k} at {[round(x, 4) for x in v[k].tolist()]} lies "
                                f"outside data.domain=[{lo:g}, {hi:g}] (U, where the mass is sampled); scale the "
                                "curve into it or widen data.domain")
        d, band, vector_area = wall_band(v, lo, hi)
        closest = min(closest, d)
        if d < margin or band < vector_area:
            logging.getLogger(__name__).warning(
                "boundary loop %d comes within %.3f of the domain's wall (a band to the walls of area ~%.3f, a "
                "spanning surface at least %.3f): a surface ending on the walls may cost less mass than one "
                "spanning the loop; widen data.domain or scale the curve down", i, d, band, vector_area)
    return closest
