"""Held-out fits with k starts and with local codes, against objectives of known minimum: a misleading start that
one start cannot leave and k starts do, k = 1 as the single start step for step, the global-only first phase, and
refusals of bad counts."""

import pytest
import torch

from deepcurrents.code_fitting import fit_code
from deepcurrents.config.evaluation import ShapeSpaceEval
from deepcurrents.errors import ConfigError
from deepcurrents.models.fourier import RandomFourierFeatures
from deepcurrents.models.shape_space import ShapeSpaceField
from tests.test_shape_space import REPO, prepared_or_skip, tiny_field

KW = {"points_per_step": 16, "surface_points_per_step": 16}
# Basin A sits on training code 3 with floor 1; basin B, with floor 0, lies near training code 1.
FLOOR_A, SLOPE_B = 1.0, 4.0


def hand_item():
    prepared_or_skip()
    from deepcurrents.data.prepared import PreparedCategory

    return PreparedCategory(REPO / "data" / "prepared", "hands")[9]


def two_basins(codes):
    """loss(z) = min(|z − a|² + FLOOR_A, SLOPE_B |z − b|²) with a = code 3 and b placed so that code 1 ranks second
    (between code 3's FLOOR_A and every other code's): one start stays on A's floor, only B reaches 0."""
    a = codes[3]
    others = min(float((codes[j] - a).pow(2).sum()) for j in range(len(codes)) if j not in (1, 3))
    gap = (FLOOR_A + 0.5 * others) / SLOPE_B  # code 1's loss: FLOOR_A + others / 2
    b = codes[1] + (gap / codes.shape[1]) ** 0.5

    def objective(_, batch):
        z = batch["codes"][0]
        return {"loss": torch.minimum((z - a).pow(2).sum() + FLOOR_A, SLOPE_B * (z - b).pow(2).sum())}

    return objective


def final_loss(objective, code):
    return float(objective(None, {"codes": code[None]})["loss"])


def test_k_starts_leave_a_misleading_first_basin_that_one_start_cannot():
    item = hand_item()
    field = tiny_field(num_shapes=5, num_loops=1)
    objective = two_basins(field.codes.weight.detach().clone())
    one, _ = fit_code(field, item, KW, steps=80, lr=0.02, objective=objective, init="best_training")
    two, history = fit_code(field, item, KW, steps=80, lr=0.02, objective=objective, init="best_training", starts=2)
    assert final_loss(objective, one) == pytest.approx(FLOOR_A, abs=1e-6)  # it starts on A's floor and stays
    assert final_loss(objective, two) < 0.05
    assert len(history) == 80 - 20  # the winner's 20 probe steps and the rest of the budget (80 − 2 × 20)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_k_starts_never_end_in_a_worse_basin_than_the_single_start_on_the_same_seed(seed):
    """Never worse up to convergence: within one budget the winner of k starts has fewer steps than the single
    start, so where both find B it can end a little higher (0.0033 against 0.0004 on seed 2), never on A's 1."""
    item = hand_item()
    field = tiny_field(num_shapes=5, num_loops=1)
    torch.manual_seed(seed)
    with torch.no_grad():
        field.codes.weight.normal_(0, 0.1)
    objective = two_basins(field.codes.weight.detach().clone())
    results = {k: final_loss(objective, fit_code(field, item, KW, steps=60, lr=0.02, objective=objective,
                                                 init="mean", starts=k, seed=seed)[0]) for k in (1, 3)}
    assert results[3] <= results[1] + 0.01  # B where the single start finds B (0.01 ≪ the basins' gap of 1)


def test_one_start_is_the_single_start_fit_step_for_step():
    item = hand_item()
    field = tiny_field(num_shapes=5, num_loops=1)
    objective = two_basins(field.codes.weight.detach().clone())
    code, history = fit_code(field, item, KW, steps=30, lr=0.02, objective=objective, init="mean")
    by_hand = field.codes.weight.detach().mean(0, keepdim=True).clone().requires_grad_(True)
    opt = torch.optim.Adam([by_hand], lr=0.02)
    for _ in range(30):
        loss = objective(None, {"codes": by_hand})["loss"]
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert torch.equal(code, by_hand.detach()[0]) and len(history) == 30


def test_with_local_codes_the_first_share_of_a_fit_moves_the_global_code_only():
    item = hand_item()
    torch.manual_seed(0)
    field = ShapeSpaceField(RandomFourierFeatures(3, 16, 2.0), 16, 2, "softplus", 3, 1, 8, 8, local_resolution=2,
                            local_features=2).double()
    start = field.codes.weight.detach().mean(0)
    target = torch.ones_like(start)

    def objective(_, batch):
        return {"loss": (batch["codes"][0] - target).pow(2).sum()}

    held, _ = fit_code(field, item, KW, steps=10, lr=0.01, objective=objective, global_share=1.0)
    assert torch.equal(held[8:], start[8:]) and not torch.equal(held[:8], start[:8])
    both, _ = fit_code(field, item, KW, steps=10, lr=0.01, objective=objective, global_share=0.5)
    assert not torch.equal(both[8:], start[8:])
    assert torch.equal(both[:8], held[:8])  # Adam moves each entry on its own: the global code's path is the same


def test_bad_start_counts_are_refused_in_one_line():
    item = hand_item()
    field = tiny_field(num_shapes=3, num_loops=1)
    with pytest.raises(ValueError, match="fit starts=0: must be a positive integer"):
        fit_code(field, item, KW, steps=2, starts=0)
    with pytest.raises(ValueError, match="fit starts=5: this shape space has 3 training codes, so at most 4"):
        fit_code(field, item, KW, steps=2, starts=5)
    with pytest.raises(ValueError, match=r"fit global_share=1.5: must be in \[0, 1\]"):
        fit_code(field, item, KW, steps=2, global_share=1.5)
    with pytest.raises(ConfigError, match="^eval.fit_starts=0: must be a positive integer"):
        ShapeSpaceEval(fit_starts=0)
    with pytest.raises(ConfigError, match="^eval.fit_global_share=-0.1"):
        ShapeSpaceEval(fit_global_share=-0.1)
