"""The auto-decoder at test time: fit a new identity code to an unseen mesh with the network frozen (§5.3).

The unseen mesh's boundary loops are given (the boundary is the user's handle); only its identity code is
optimised, by Adam on the training objective (current loss with the mesh's metric + surface loss) over fresh
unaugmented samples of that mesh every step. The code starts at the mean of the training codes.
"""

from __future__ import annotations

import torch

from deepcurrents.data.sampling import step_generator
from deepcurrents.data.shape_space import ShapeSpaceStream
from deepcurrents.objectives import ReconstructionObjective

# Adam on a 256-d code: the codes live at scale 0.1 (N(0, 0.1²) at initialisation), so steps of 1e-2.
DEFAULT_FIT_LR = 1e-2
DEFAULT_FIT_STEPS = 300


def fit_code(field, item: dict, sample_kw: dict, steps: int = DEFAULT_FIT_STEPS, lr: float = DEFAULT_FIT_LR,
             objective=None, seed: int = 0) -> tuple[torch.Tensor, list[float]]:
    """A code (latent_dim,) for prepared mesh `item` (its vertices, faces, loops) and the loss per step.

    Args:
        field: a `ShapeSpaceField`; its parameters are frozen during the fit and restored afterwards.
        sample_kw: per-step sampling (`ReconstructionStream`'s: points_per_step, surface_points_per_step, ...).
        objective: (field, batch) → terms; the paper's reconstruction objective by default.
    """
    objective = objective or ReconstructionObjective()
    params = list(field.parameters())
    was = [p.requires_grad for p in params]
    p0 = params[0]
    code = field.codes.weight.detach().mean(0, keepdim=True).clone().requires_grad_(True)
    stream = ShapeSpaceStream([item], 1, sample_kw, augment=False, seed=seed)
    opt = torch.optim.Adam([code], lr=lr)
    history = []
    try:
        for p in params:
            p.requires_grad_(False)
        with torch.enable_grad():  # also when called from a no-grad evaluation context
            for k in range(steps):
                batch = {key: (v.to(p0.device) if torch.is_tensor(v) else [t.to(p0.device) for t in v])
                         for key, v in stream.sample(step_generator(seed, k)).items()}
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
                  seed: int = 0) -> tuple[torch.Tensor, list[float]]:
    """(condition (1, C), loss history) of mesh `item` (prepared, or `deepcurrents.user_mesh`'s with its
    ``encoder_loops``): `fit_code`'s code with the item's boundary encoded (None: the defaults above)."""
    code, history = fit_code(field, item, sample_kw, steps or DEFAULT_FIT_STEPS, lr or DEFAULT_FIT_LR, seed=seed)
    p = next(field.parameters())
    loops = item.get("encoder_loops") or [item["vertices"][lp] for lp in item["loops"]]
    with torch.no_grad():
        cond = field.condition(code[None], [lp[None].to(p) for lp in loops])
    return cond, history
