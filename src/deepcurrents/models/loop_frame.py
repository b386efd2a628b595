"""A rigid frame per shape from its boundary loops: rotated or shifted copies of a shape seen in one frame.

The §5.3 augmentation rotates and shifts every training mesh as a whole (`deepcurrents.data.augmentation`). A
field of world coordinates has to learn that a rotated loop means a rotated surface, from examples. With
``frame="loops"`` the shape-space field instead reads its points in the frame that best aligns the shape's
loops to the category's mean loops (Kabsch over corresponding loop vertices):

    (R, t) = argmin_{R ∈ SO(3), t} Σ_k |R T_k + t − P_k|²,    f(x) = g(Rᵀ(x − t)),    ∇f(x) = R ∇g(Rᵀ(x − t))

for the shape's loop vertices P (n, 3) (loops concatenated) and the template T (n, 3). A rigid motion M of the
loops moves the frame by M (Kabsch is equivariant: kabsch(M P) = M ∘ kabsch(P)), so g sees a rotated and
shifted copy of a shape in exactly the coordinates of the original; only the loops' non-rigid changes (the
augmentation's rescaling of each loop) remain for the network to learn. A rescaling of a loop along its own
principal axes leaves the frame of that loop against itself at the identity (its cross-covariance with the
original is symmetric positive definite).
"""

from __future__ import annotations

import torch


def to_frame(x: torch.Tensor, r: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    """Rᵀ(x − t) for points x (Bt, N, 3) and a frame R (Bt, 3, 3), t (Bt, 3) (a frame of Bt = 1 is shared)."""
    return (x - t.to(x)[:, None]) @ r.to(x)  # row k: Σ_j (x − t)_j R_ji


def gradient_to_world(grad: torch.Tensor, r: torch.Tensor) -> torch.Tensor:
    """R ∇g: a gradient (Bt, N, 3) taken in the frame, back in world coordinates."""
    return grad @ r.to(grad).transpose(-1, -2)
