"""The auto-decoder at test time: fit a new identity code to an unseen mesh with the network frozen (§5.3).

The unseen mesh's boundary loops are given (the boundary is the user's handle); only its code is optimised, by
Adam on the training objective (current loss with the mesh's metric + surface loss) over fresh unaugmented
samples of that mesh every step. The code starts at the mean of the training codes (``init="mean"``, the
default) or at the training code whose decoded current already fits the mesh best (``init="best_training"``:
the objective averaged over a few fresh samples of the mesh at every training code, the lowest taken).

With ``starts`` = k > 1 the fit looks for the right basin within the same total budget of steps: the first
start and the next k − 1 best-ranked training codes each take ⌊steps / 2k⌋ steps (on the same samples), the
one of lowest objective on the ranking samples goes on for the rest (its Adam state kept). With k = 1 the fit
is the single start's, step for step.

With local codes (`ShapeSpaceField.local`), the first ``global_share`` of a start's steps move the global code
only, then global and local codes together: the identity first, the parts after.
"""

from __future__ import annotations

import torch

from deepcurrents.choices import FIT_INITS
from deepcurrents.config.evaluation import DEFAULT_FIT_GLOBAL_SHARE, DEFAULT_FIT_LR, DEFAULT_FIT_STEPS
from deepcurrents.data.sampling import step_generator
from deepcurrents.data.shape_space import ShapeSpaceStream
from deepcurrents.errors import ConfigError
from deepcurrents.objectives import ReconstructionObjective

# Batches the objective is averaged over when ranking training codes: one batch's spread is 2–7 % of the loss
# (hands_fast, 1000 + 1000 points), about the gap between the two best codes; 4 batches picked the code 8 did in
# all 24 held-out fits measured (docs/results.md).
INIT_RANKING_BATCHES = 4


def _batch(stream, seed: int, k: int, device) -> dict:
    return {key: (v.to(device) if torch.is_tensor(v) else [t.to(device) for t in v])
            for key, v in stream.sample(step_generator(seed, k)).items()}


def _ranking_batches(stream, seed: int, device) -> list[dict]:
    """The batches codes are ranked on: from a seed apart from the fit's own (its steps use step_generator(seed, k))."""
    return [_batch(stream, seed + 1, k, device) for k in range(INIT_RANKING_BATCHES)]


def _score(field, objective, code: torch.Tensor, batches: list[dict]) -> float:
    """The objective of code (1, code_dim) averaged over `batches`."""
    with torch.enable_grad():  # the objective differentiates the field with respect to the points
        return sum(float(sum(objective(field, dict(b, codes=code)).values()).detach()) for b in batches) / len(batches)


def ranked_training_codes(field, stream, objective, seed: int = 0) -> list[int]:
    """The training codes' indices, best first: by the objective on the ranking batches of `stream`'s mesh."""
    codes = field.codes.weight.detach()
    batches = _ranking_batches(stream, seed, codes.device)
    losses = [_score(field, objective, codes[j:j + 1], batches) for j in range(codes.shape[0])]
    return sorted(range(len(losses)), key=losses.__getitem__)


def initial_codes(field, stream, objective, init: str = "mean", seed: int = 0, starts: int = 1) -> list[torch.Tensor]:
    """The `starts` codes (1, code_dim) a fit starts from: the first by `init` (the mean training code, or the
    best-fitting training code), then the best-fitting training codes not yet taken."""
    if init not in FIT_INITS:
        raise ValueError(f"fit init={init!r}: must be one of {', '.join(FIT_INITS)}")
    if isinstance(starts, bool) or not isinstance(starts, int) or starts < 1:
        raise ConfigError(f"fit starts={starts!r}: must be a positive integer (1: a single start)")
    codes = field.codes.weight.detach()
    available = codes.shape[0] + (init == "mean")
    if starts > available:
        raise ConfigError(f"fit starts={starts}: this shape space has {codes.shape[0]} training codes, so at most "
                         f"{available} starts with init={init}")
    if init == "mean" and starts == 1:
        return [codes.mean(0, keepdim=True).clone()]
    ranked = ranked_training_codes(field, stream, objective, seed)
    first = [codes.mean(0, keepdim=True)] if init == "mean" else []
    picked = first + [codes[j][None] for j in ranked]
    return [c.clone() for c in picked[:starts]]


class _Start:
    """One start of a fit: its code, its Adam and its step count (the global-only phase reads it)."""

    def __init__(self, code: torch.Tensor, lr: float, global_steps: int, latent_dim: int):
        self.code = code.requires_grad_(True)
        self.opt = torch.optim.Adam([self.code], lr=lr)
        self.global_steps, self.latent_dim, self.steps, self.history = global_steps, latent_dim, 0, []

    def step(self, field, objective, batch: dict) -> None:
        loss = sum(objective(field, dict(batch, codes=self.code)).values())
        self.opt.zero_grad()
        loss.backward()
        if self.steps < self.global_steps:  # local codes held: Adam leaves an entry of zero gradient in place
            self.code.grad[..., self.latent_dim:] = 0
        self.opt.step()
        self.steps += 1
        self.history.append(float(loss.detach()))


def fit_code(field, item: dict, sample_kw: dict, steps: int = DEFAULT_FIT_STEPS, lr: float = DEFAULT_FIT_LR,
             objective=None, seed: int = 0, init: str = "mean", starts: int = 1,
             global_share: float = DEFAULT_FIT_GLOBAL_SHARE) -> tuple[torch.Tensor, list[float]]:
    """A code (code_dim,) for prepared mesh `item` (its vertices, faces, loops) and the loss per step of its start.

    Args:
        field: a `ShapeSpaceField`; its parameters are frozen during the fit and restored afterwards.
        sample_kw: per-step sampling (`ReconstructionStream`'s: points_per_step, surface_points_per_step, ...).
        steps: the fit's budget of steps, all starts together.
        objective: (field, batch) → terms; the paper's reconstruction objective by default.
        init: where the first start is, one of `FIT_INITS`; starts: how many starts (module docstring).
        global_share: with local codes, the share of a start's steps that move only the global code.
    """
    if not 0.0 <= global_share <= 1.0:
        raise ConfigError(f"fit global_share={global_share!r}: must be in [0, 1]")
    objective = objective or ReconstructionObjective()
    params = list(field.parameters())
    was = [p.requires_grad for p in params]
    device = params[0].device
    stream = ShapeSpaceStream([item], 1, sample_kw, augment=False, seed=seed)
    latent_dim = int(getattr(field, "latent_dim", field.codes.weight.shape[1]))
    global_steps = round(global_share * steps) if getattr(field, "local", None) else 0
    try:
        for p in params:
            p.requires_grad_(False)
        fits = [_Start(c, lr, global_steps, latent_dim)
                for c in initial_codes(field, stream, objective, init, seed, starts)]
        n = len(fits)
        probe = steps // (2 * n) if n > 1 else 0
        with torch.enable_grad():  # also when called from a no-grad evaluation context
            for k in range(probe):
                batch = _batch(stream, seed, k, device)
                for fit in fits:
                    fit.step(field, objective, batch)
            if n > 1:
                batches = _ranking_batches(stream, seed, device)
                fits = [min(fits, key=lambda f: _score(field, objective, f.code.detach(), batches))]
            best = fits[0]
            for k in range(probe, steps - (n - 1) * probe):  # the winner's share of the budget
                best.step(field, objective, _batch(stream, seed, k, device))
    finally:
        for p, w in zip(params, was):
            p.requires_grad_(w)
    return best.code.detach()[0], best.history


def fit_condition(field, item: dict, sample_kw: dict, seed: int = 0, **fit_kw) -> tuple[torch.Tensor, list[float]]:
    """(condition (1, C), loss history) of mesh `item` (prepared, or `deepcurrents.user_mesh`'s with its
    ``encoder_loops``): `fit_code`'s code (fit_kw: its steps, lr, init, starts, global_share) with the item's
    boundary encoded."""
    code, history = fit_code(field, item, sample_kw, seed=seed, **fit_kw)
    p = next(field.parameters())
    loops = item.get("encoder_loops") or [item["vertices"][lp] for lp in item["loops"]]
    with torch.no_grad():
        cond = field.condition(code[None], [lp[None].to(p) for lp in loops])
    return cond, history
