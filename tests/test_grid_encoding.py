"""The multiresolution grid encoding and its closed-form ∇f (models/grid.py) against exact answers.

Checks: the Jacobian against autograd and central finite differences; an affine function of x is reproduced
exactly by trilinear interpolation (and its gradient is the constant slope); the parameter gradients of a
current loss through the explicit ∇f equal those of the autograd (double backward) reference, for the features
and the MLP weights, with and without a condition; points outside the bounds are clamped (no gradient);
hashed levels index inside their table.
"""

import pytest
import torch

from deepcurrents.current import evaluate_current
from deepcurrents.models.field import build_field
from deepcurrents.models.grid import MultiResolutionGrid


def _grid(interpolation="linear", levels=4, log2=12, include_input=True, seed=0, randomize=True):
    g = MultiResolutionGrid(3, levels, 2, 4, 40, log2, (-1.0, 1.0), interpolation, include_input, seed=seed)
    if randomize:  # features of order 1 so that every term is visible in the comparisons
        with torch.no_grad():
            g.features.normal_(generator=torch.Generator().manual_seed(seed + 1))
    return g.double()


def _points(n=64, seed=3, lo=-0.98, hi=0.98):
    g = torch.Generator().manual_seed(seed)
    return lo + (hi - lo) * torch.rand(n, 3, generator=g, dtype=torch.float64)


@pytest.mark.parametrize("interpolation", ["linear", "smoothstep"])
def test_jacobian_matches_autograd_and_finite_differences(interpolation):
    enc = _grid(interpolation)
    x = _points()
    h, jac = enc.forward_with_jacobian(x)
    assert h.shape == (64, enc.out_dim) and jac.shape == (64, enc.out_dim - 3, 3)
    torch.testing.assert_close(h, enc(x))
    xr = x.clone().requires_grad_(True)
    rows = [torch.autograd.grad(enc(xr)[:, 3 + e].sum(), xr, retain_graph=True)[0] for e in range(enc.out_dim - 3)]
    torch.testing.assert_close(jac, torch.stack(rows, 1), rtol=1e-10, atol=1e-10)
    step = 1e-6  # far below the finest cell (2/40): central differences stay inside one cell almost surely
    fd = torch.stack([(enc(x + step * e) - enc(x - step * e))[:, 3:] / (2 * step)
                      for e in torch.eye(3, dtype=torch.float64)], -1)
    torch.testing.assert_close(jac, fd, rtol=1e-5, atol=1e-5)


def test_trilinear_reproduces_an_affine_function_exactly():
    """Features set to a·v + b at every vertex v of every (dense) level interpolate to a·x + b exactly."""
    enc = _grid("linear", levels=3, log2=20, randomize=False)
    a, b = torch.tensor([0.3, -1.2, 0.7], dtype=torch.float64), 0.25
    with torch.no_grad():
        for lv, r in enumerate(enc.resolutions):
            assert not enc.hashed[lv]
            idx = torch.arange((r + 1) ** 3)
            i, j, k = idx % (r + 1), (idx // (r + 1)) % (r + 1), idx // (r + 1) ** 2
            v = torch.stack([i, j, k], 1).double() / r * 2 - 1  # vertex positions in [-1, 1]³
            rows = slice(int(enc.offsets[lv]), int(enc.offsets[lv]) + (r + 1) ** 3)
            enc.features[rows] = (v @ a + b)[:, None].expand(-1, 2)
    x = _points(200, lo=-1.0, hi=1.0)
    h, jac = enc.forward_with_jacobian(x)
    torch.testing.assert_close(h[:, 3:], (x @ a + b)[:, None].expand(-1, 6), rtol=0, atol=1e-12)
    torch.testing.assert_close(jac, a.expand(200, 6, 3), rtol=0, atol=1e-10)


def test_outside_the_bounds_is_clamped_with_zero_gradient():
    enc = _grid()
    x = torch.tensor([[1.5, 0.2, -0.3], [-3.0, 0.0, 0.0]], dtype=torch.float64)
    h, jac = enc.forward_with_jacobian(x)
    torch.testing.assert_close(h[:, 3:], enc(x.clamp(-1, 1))[:, 3:])
    assert jac[0, :, 0].abs().max() == 0 and jac[1, :, 0].abs().max() == 0  # the clamped axis
    assert jac[0, :, 1].abs().max() > 0  # the others still vary


def test_hashed_levels_stay_in_their_table():
    enc = _grid(levels=4, log2=10)  # 2**10 rows: every level above 9³ vertices is hashed
    assert any(enc.hashed) and not all(enc.hashed)
    rows, _, _ = enc._weights(_points(500, lo=-1, hi=1), jacobian=False)
    for lv in range(enc.levels):
        lo = int(enc.offsets[lv])
        assert rows[:, lv].min() >= lo and rows[:, lv].max() < lo + enc.sizes[lv]


def _loss_and_grads(field, x, alpha, cond, mode):
    field.grad_mode = mode
    cs = evaluate_current(field, x, alpha, cond, create_graph=True)
    loss = cs.omega.norm(dim=-1).mean() + 0.3 * cs.f.mean()
    params = list(field.parameters()) + ([cond] if cond is not None else [])
    return cs, torch.autograd.grad(loss, params)


@pytest.mark.parametrize("interpolation", ["linear", "smoothstep"])
@pytest.mark.parametrize("cdim", [0, 5])
def test_explicit_current_matches_the_autograd_reference(interpolation, cdim):
    torch.manual_seed(0)
    field = build_field(_grid(interpolation).float(), 16, 2, "softplus", cdim).double()
    assert field.has_explicit_grad
    g = torch.Generator().manual_seed(1)
    x = _points(40)
    alpha = 1e-1 * torch.randn(40, 3, generator=g, dtype=torch.float64)
    cond = None
    if cdim:
        x, alpha = x.view(2, 20, 3), alpha.view(2, 20, 3)
        cond = torch.randn(2, cdim, generator=g, dtype=torch.float64).requires_grad_()
    ref, g_ref = _loss_and_grads(field, x, alpha, cond, "autograd")
    fast, g_fast = _loss_and_grads(field, x, alpha, cond, "explicit")
    torch.testing.assert_close(fast.f, ref.f, rtol=1e-12, atol=1e-12)
    torch.testing.assert_close(fast.grad_f, ref.grad_f, rtol=1e-10, atol=1e-12)
    names = [n for n, _ in field.named_parameters()] + (["condition"] if cdim else [])
    for name, a, b in zip(names, g_fast, g_ref):
        torch.testing.assert_close(a, b, rtol=1e-9, atol=1e-12, msg=name)
    assert g_ref[names.index("encoding.features")].abs().max() > 0  # the features really are trained
    # f alone (meshing, the surface loss) is the same function
    torch.testing.assert_close(field(x, cond.detach() if cdim else None), ref.f.detach())


def test_feature_lr_scale_makes_its_own_optimizer_group():
    from functools import partial

    from deepcurrents.systems.current_module import CurrentModule

    enc = MultiResolutionGrid(3, 2, 2, 4, 8, 12, lr_scale=10.0)
    module = CurrentModule(build_field(enc, 8, 1, "softplus"), objective=None,
                           optimizer=partial(torch.optim.Adam, lr=1e-3))
    groups = module.configure_optimizers().param_groups
    assert sorted(g["lr"] for g in groups) == [1e-3, 1e-2]
    assert any(p is enc.features for g in groups if g["lr"] == 1e-2 for p in g["params"])


def test_coarse_to_fine_activation_switches_levels_on_in_order():
    """a_l(k): only level 0 at step 0, level l fully on once α = 1 + (L − 1)k/K ≥ l + 1, all on from K; a level
    at weight 0 contributes nothing (its features can change freely), and the closed-form Jacobian and the
    parameter gradients still equal autograd's at partial weights."""
    enc = MultiResolutionGrid(3, 4, 2, 4, 40, 12, coarse_to_fine_steps=30)
    torch.testing.assert_close(enc.activation_at(0), torch.tensor([1.0, 0, 0, 0]))
    torch.testing.assert_close(enc.activation_at(10), torch.tensor([1.0, 1, 0, 0]))  # α = 2
    torch.testing.assert_close(enc.activation_at(15), torch.tensor([1.0, 1, 0.5, 0]))  # α = 2.5: half way
    torch.testing.assert_close(enc.activation_at(30), torch.ones(4))
    torch.testing.assert_close(enc.activation_at(10**6), torch.ones(4))
    weights = torch.stack([enc.activation_at(k) for k in range(31)])
    assert (weights.diff(dim=0) >= 0).all()  # never switched off again
    assert MultiResolutionGrid(3, 4, 2, 4, 40, 12).level_weights is None  # off: no buffer, the old state dict
    assert "level_weights" in enc.state_dict()

    enc = _grid()
    enc.coarse_to_fine_steps = 30
    enc.register_buffer("level_weights", torch.zeros(4, dtype=torch.float64))
    enc.set_training_step(15)
    torch.testing.assert_close(enc.level_weights, torch.tensor([1.0, 1, 0.5, 0], dtype=torch.float64))
    x = _points()
    h, jac = enc.forward_with_jacobian(x)
    last = slice(int(enc.offsets[3]), None)
    with torch.no_grad():
        enc.features[last] += 5.0
    h2, jac2 = enc.forward_with_jacobian(x)
    torch.testing.assert_close(h2, h, rtol=0, atol=0)
    torch.testing.assert_close(jac2, jac, rtol=0, atol=0)
    assert h[:, 3 + 6:].abs().max() == 0 and h[:, 3 + 4:3 + 6].abs().max() > 0  # level 3 off, level 2 at ½
    xr = x.clone().requires_grad_(True)
    rows = [torch.autograd.grad(enc(xr)[:, 3 + e].sum(), xr, retain_graph=True)[0] for e in range(enc.out_dim - 3)]
    torch.testing.assert_close(jac, torch.stack(rows, 1), rtol=1e-10, atol=1e-10)
    field = build_field(enc.float(), 16, 2, "softplus").double()
    alpha = 1e-1 * torch.randn(64, 3, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    ref, g_ref = _loss_and_grads(field, x, alpha, None, "autograd")
    fast, g_fast = _loss_and_grads(field, x, alpha, None, "explicit")
    torch.testing.assert_close(fast.grad_f, ref.grad_f, rtol=1e-10, atol=1e-12)
    for a, b in zip(g_fast, g_ref):
        torch.testing.assert_close(a, b, rtol=1e-9, atol=1e-12)
    with pytest.raises(Exception, match="coarse_to_fine_steps=-1: must be a non-negative integer"):
        MultiResolutionGrid(3, 4, 2, 4, 40, 12, coarse_to_fine_steps=-1)


def test_training_sets_the_levels_from_the_step_and_saves_them(make_config, tmp_path):
    """A short run with K = 40 stopped at step 10: the checkpoint's field has the weights of step 9 (the last
    step trained), and evaluating it uses them."""
    from deepcurrents.checkpoint import load_field
    from deepcurrents.training import train

    cfg = make_config(["model=grid", "model.encoding.levels=4", "model.encoding.max_resolution=64",
                       "model.encoding.coarse_to_fine_steps=40", "trainer.max_steps=10", "data.points_per_step=128",
                       "mesh.resolution=32", "num_threads=1"])
    train(cfg)
    field, _ = load_field(tmp_path / "checkpoints" / "last.ckpt")
    torch.testing.assert_close(field.encoding.level_weights, field.encoding.activation_at(9))
    assert 0 < float(field.encoding.level_weights[1]) < 1 and float(field.encoding.level_weights[3]) == 0
