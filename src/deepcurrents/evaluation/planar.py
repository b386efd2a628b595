"""Evaluation of the planar case (Figure 1): f, α and ω on a grid of U, the mass-derived length and where the
mass lies (near the segment or the semicircle from a to b); writes the panel of Figure 1."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from deepcurrents.current import evaluate_current
from deepcurrents.data.planar import PlanarPairData, segment_points, semicircle_points
from deepcurrents.evaluation.planar_panels import draw_planar_panel
from deepcurrents.geometry.biot_savart import BIOT_SAVART_SCALE
from deepcurrents.geometry.point_pair import point_pair_form
from deepcurrents.utils.atomic import atomic_path, write_metrics_json
from deepcurrents.utils.modes import eval_mode

# Grid of the evaluation picture and of the mass-weighted distances (per axis over U).
PLANAR_GRID = 256
# Width of the band around a candidate curve inside which mass counts as "on" it (a few grid cells, well
# under the 0.4 separation of the segment and the semicircle's top).
NEAR_BAND = 0.05


def grid(domain, n: int = PLANAR_GRID) -> tuple[np.ndarray, torch.Tensor]:
    """Cell-centred grid of U = [lo, hi]²: coordinates (n,) and points (n·n, 2) (row-major, y outer)."""
    lo, hi = domain
    c = lo + (hi - lo) * (np.arange(n) + 0.5) / n
    yy, xx = np.meshgrid(c, c, indexing="ij")
    return c, torch.tensor(np.stack([xx.ravel(), yy.ravel()], 1), dtype=torch.float32)


def sample_current(data: PlanarPairData, field, n: int = PLANAR_GRID) -> dict[str, np.ndarray]:
    """f, α and ω on the grid of `data`'s U: {coords (n,), f (n, n), alpha (n, n, 2), omega (n, n, 2)}."""
    coords, pts = grid(data.domain, n)
    alpha = point_pair_form(pts, data.start, data.end)
    cs = evaluate_current(field, pts, alpha, None, create_graph=False)
    return {"coords": coords, "f": cs.f.reshape(n, n).numpy(), "alpha": alpha.reshape(n, n, 2).numpy(),
            "omega": cs.omega.reshape(n, n, 2).numpy()}


def evaluate_planar(data: PlanarPairData, field, out_dir, title: str = "", mesh=None, evaluation=None) -> dict:
    """Mass-derived length (Euclidean), and for the segment and the semicircle over [a, b] the mass-weighted
    mean distance of |ω| to each and the fraction of the mass within `NEAR_BAND` of each; writes
    field.npz, planar.png and metrics.json to out_dir. `mesh` (MeshSettings) is unused: nothing is meshed; there are no `eval:` settings."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with eval_mode(field):
        s = sample_current(data, field)
    density = np.linalg.norm(s["omega"], axis=-1)
    lo, hi = data.domain
    cell = ((hi - lo) / density.shape[0]) ** 2
    _, pts = grid(data.domain, density.shape[0])
    pts = pts.numpy()
    weights = density.ravel() / max(float(density.sum()), 1e-30)
    metrics = {"mass_length": float(density.sum() * cell / BIOT_SAVART_SCALE),
               "exact_segment_length": float(torch.dist(data.start, data.end))}
    for name, curve in (("segment", segment_points(data.start, data.end)),
                        ("semicircle", semicircle_points(data.start, data.end))):
        d = _distance_to_polyline(pts, curve)
        metrics[f"mean_distance_to_{name}"] = float((weights * d).sum())
        metrics[f"mass_fraction_near_{name}"] = float(weights[d <= NEAR_BAND].sum())
    with atomic_path(out / "field.npz") as tmp:
        np.savez_compressed(tmp, **s, start=data.start.numpy(), end=data.end.numpy())
    draw_planar_panel(s, data.start.numpy(), data.end.numpy(), out / "planar.png", title=title)
    write_metrics_json(out / "metrics.json", metrics)
    return metrics


def _distance_to_polyline(points: np.ndarray, curve: np.ndarray) -> np.ndarray:
    """Distance of each point (N, 2) to a densely sampled curve (M, 2), by nearest sample (KD-tree)."""
    from scipy.spatial import cKDTree

    d, _ = cKDTree(curve).query(points)
    return d
