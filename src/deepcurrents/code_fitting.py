"""The auto-decoder at test time: fit a new identity code to an unseen mesh with the network frozen (§5.3).

The unseen mesh's boundary loops are given (the boundary is the user's handle); only its identity code is
optimised, by Adam on the training objective (current loss with the mesh's metric + surface loss) over fresh
unaugmented samples of that mesh every step. The code starts at the mean of the training codes (``init="mean"``,
the default) or at the training code whose decoded current already fits the mesh best (``init="best_training"``:
the objective averaged over a few fresh samples of the mesh at every training code, the lowest taken).
"""

from __future__ import annotations

import torch

from deepcurrents.choices import FIT_INITS
from deepcurrents.config.evaluation import DEFAULT_FIT_LR, DEFAULT_FIT_STEPS
from deepcurrents.data.sampling import step_generator
from deepcurrents.data.shape_space import ShapeSpaceStream
from deepcurrents.objectives import ReconstructionObjective

# Batches the objective is averaged over when ranking training codes: one batch's spread is 2–7 % of the loss
# (hands_fast, 1000 + 1000 points), about the gap between the two best codes; 4 batches picked the code 8 did in
# all 24 held-out fits measured (docs/results.md).
INIT_RANKING_BATCHES = 4


def _batch(stream, seed: int, k: int, device) -> dict:
    return {key: (v.to(device) if torch.is_tensor(v) else [t.to(device) for t in v])
            for key, v in stream.sample(step_generator(seed, k)).items()}


def initial_code(field, stream, objective, init: str = "mean", seed: int = 0) -> torch.Tensor:
    """The code (1, latent_dim) a fit starts from: the mean training code, or the best-fitting training code."""
    codes = field.codes.weight.detach()
    if init == "mean":
        return codes.mean(0, keepdim=True).clone()
    if init != "best_training":
        raise ValueError(f"fit init={init!r}: must be one of {', '.join(FIT_INITS)}")
    device = codes.device
    # Ranking batches come from a seed apart from the fit's own (its steps use step_generator(seed, k)).
    batches = [_batch(stream, seed + 1, k, device) for k in range(INIT_RANKING_BATCHES)]
    losses = []
    with torch.enable_grad():  # the objective differentiates the field with respect to the points
        for j in range(codes.shape[0]):
            total = 0.0
            for batch in batches:
                batch = dict(batch, codes=codes[j:j + 1])
                total += float(sum(objective(field, batch).values()).detach())
            losses.append(total / len(batches))
    return codes[int(torch.tensor(losses).argmin())][None].clone()


def fit_code(field, item: dict, sample_kw: dict, steps: int = DEFAULT_FIT_STEPS, lr: float = DEFAULT_FIT_LR,
             objective=None, seed: int = 0, init: str = "mean") -> tuple[torch.Tensor, list[float]]:
    """A code (latent_dim,) for prepared mesh `item` (its vertices, faces, loops) and the loss per step.

    Args:
        field: a `ShapeSpaceField`; its parameters are frozen during the fit and restored afterwards.
        sample_kw: per-step sampling (`ReconstructionStream`'s: points_per_step, surface_points_per_step, ...).
        objective: (field, batch) → terms; the paper's reconstruction objective by default.
        init: where the code starts, one of `FIT_INITS` (see the module docstring).
    """
    objective = objective or ReconstructionObjective()
    params = list(field.parameters())
    was = [p.requires_grad for p in params]
    p0 = params[0]
    stream = ShapeSpaceStream([item], 1, sample_kw, augment=False, seed=seed)
    history = []
    try:
        for p in params:
            p.requires_grad_(False)
        code = initial_code(field, stream, objective, init, seed).requires_grad_(True)
        opt = torch.optim.Adam([code], lr=lr)
        with torch.enable_grad():  # also when called from a no-grad evaluation context
            for k in range(steps):
                batch = _batch(stream, seed, k, p0.device)
                batch["codes"] = code
                loss = sum(objective(field, batch).values())
                opt.zero_grad()
                loss.backward()
                opt.step()
                history.append(float(loss.detach()))
    finally:
        for p, w in zip(params, was):
            p.requires_grad_(w)
    return code.detach()[0], history


def fit_condition(field, item: dict, sample_kw: dict, steps: int | None = None, lr: float | None = None,
                  seed: int = 0, init: str = "mean") -> tuple[torch.Tensor, list[float]]:
    """(condition (1, C), loss history) of mesh `item` (prepared, or `deepcurrents.user_mesh`'s with its
    ``encoder_loops``): `fit_code`'s code with the item's boundary encoded (None: the defaults above)."""
    code, history = fit_code(field, item, sample_kw, steps or DEFAULT_FIT_STEPS, lr or DEFAULT_FIT_LR, seed=seed,
                             init=init)
    p = next(field.parameters())
    loops = item.get("encoder_loops") or [item["vertices"][lp] for lp in item["loops"]]
    with torch.no_grad():
        cond = field.condition(code[None], [lp[None].to(p) for lp in loops])
    return cond, history
