"""Rigid fits between corresponding point sets."""

from __future__ import annotations

import numpy as np


def kabsch_rotation(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Proper rotation R (det +1) minimizing sum ||R p_i - q_i||^2 for centered point sets P, Q (n, 3)."""
    H = P.T @ Q
    U, _, Wt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Wt.T @ U.T))
    D = np.diag([1.0, 1.0, d if d != 0 else 1.0])
    return Wt.T @ D @ U.T
