"""Quantities that tell a correct current from a wrong one, used by the tests and the benchmarks."""

from __future__ import annotations

import math

import torch

from deepcurrents.current import evaluate_current
from deepcurrents.geometry.biot_savart import BIOT_SAVART_SCALE


def flux_through(field, alpha_fn, foot: torch.Tensor, direction: torch.Tensor, half_length: float,
                 n: int = 801, scale: float = BIOT_SAVART_SCALE) -> torch.Tensor:
    """∫ ω·d along segments foot ± half_length·d, in units of the converged jump 4π·scale.

    A converged current is 4π·scale·n δ_Σ, so a segment that crosses Σ once gives ±1 (sign = orientation);
    a current that is not concentrated on Σ gives less. Shapes: foot (K, 3), direction (3,) → (K,).
    """
    d = direction / direction.norm()
    s = torch.linspace(-half_length, half_length, n, dtype=foot.dtype)
    x = (foot[:, None, :] + s[None, :, None] * d).reshape(-1, 3)
    cs = evaluate_current(field, x, alpha_fn(x), None, create_graph=False)
    w = (cs.omega @ d).reshape(len(foot), n)
    integral = torch.trapezoid(w, s, dim=1)
    return integral / (4 * math.pi * scale)
