"""The explicit input gradient (fast_current.py) against the autograd reference.

f, ∇f and the parameter gradients of the mass loss (and of the condition) must equal the autograd
version to round-off, for softplus and relu, with and without a condition; bf16 within a stated bound.
"""

import pytest
import torch

from deepcurrents.current import evaluate_current
from deepcurrents.models.field import build_field, resolve_precision
from deepcurrents.models.fourier import IdentityEncoding, RandomFourierFeatures

# bf16 matmuls (8-bit mantissa, fp32 accumulation): relative error of ∇f and of the loss gradient.
BF16_GRAD_RTOL = 3e-2


def _field(activation, cdim, dtype=torch.float64, grad="explicit", precision="fp32", seed=0):
    torch.manual_seed(seed)
    fld = build_field(RandomFourierFeatures(3, 48, 2.0, seed=seed), 32, 3, activation, cdim, grad, precision)
    return fld.to(dtype)


def _loss_and_grads(field, x, alpha, cond, mode):
    field.grad_mode = mode
    cs = evaluate_current(field, x, alpha, cond, create_graph=True)
    loss = cs.omega.norm(dim=-1).mean() + 0.3 * cs.f.mean()  # mass loss, plus f so its gradient is checked
    params = [p for p in field.parameters()] + ([cond] if cond is not None else [])
    return cs, torch.autograd.grad(loss, params)


def _inputs(cdim, dtype=torch.float64, batch=2, n=40):
    g = torch.Generator().manual_seed(1)
    x = (torch.rand(batch, n, 3, generator=g, dtype=dtype) * 2 - 1)
    alpha = 1e-2 * torch.randn(batch, n, 3, generator=g, dtype=dtype)
    cond = torch.randn(batch, cdim, generator=g, dtype=dtype).requires_grad_() if cdim else None
    if not cdim:
        x, alpha = x[0], alpha[0]
    return x, alpha, cond


@pytest.mark.parametrize("activation", ["softplus", "relu", "silu", "tanh"])
@pytest.mark.parametrize("cdim", [0, 7])
@pytest.mark.parametrize("dtype,tol", [(torch.float64, 1e-12), (torch.float32, 1e-5)])
def test_explicit_matches_autograd(activation, cdim, dtype, tol):
    field = _field(activation, cdim, dtype)
    x, alpha, cond = _inputs(cdim, dtype)
    ref, g_ref = _loss_and_grads(field, x, alpha, cond, "autograd")
    fast, g_fast = _loss_and_grads(field, x, alpha, cond, "explicit")
    assert fast.f.shape == ref.f.shape and fast.grad_f.shape == ref.grad_f.shape
    torch.testing.assert_close(fast.f, ref.f, rtol=tol, atol=tol * ref.f.abs().max().item())
    torch.testing.assert_close(fast.grad_f, ref.grad_f, rtol=tol, atol=tol * ref.grad_f.abs().max().item())
    for a, b in zip(g_fast, g_ref):
        torch.testing.assert_close(a, b, rtol=tol, atol=tol * b.abs().max().item())
    if cond is not None:
        assert g_ref[-1].abs().max() > 0  # the condition really receives a gradient


def test_explicit_without_graph_is_detached_fp32():
    field = _field("softplus", 0, torch.float32, precision="bf16")
    x, alpha, _ = _inputs(0, torch.float32)
    field.grad_mode = "autograd"
    ref = evaluate_current(field, x, alpha, None, create_graph=False)
    field.grad_mode = "explicit"
    fast = evaluate_current(field, x, alpha, None, create_graph=False)
    assert not fast.f.requires_grad and not fast.grad_f.requires_grad
    torch.testing.assert_close(fast.grad_f, ref.grad_f, rtol=1e-5, atol=1e-5 * ref.grad_f.abs().max().item())


@pytest.mark.parametrize("cdim", [0, 7])
def test_bf16_within_tolerance(cdim):
    field = _field("softplus", cdim, torch.float32, precision="bf16")
    x, alpha, cond = _inputs(cdim, torch.float32, n=256)
    ref, g_ref = _loss_and_grads(field, x, alpha, cond, "autograd")
    fast, g_fast = _loss_and_grads(field, x, alpha, cond, "explicit")
    assert fast.grad_f.dtype == torch.float32 and fast.f.dtype == torch.float32
    rel = (fast.grad_f - ref.grad_f).norm() / ref.grad_f.norm()
    assert rel < BF16_GRAD_RTOL
    flat = lambda gs: torch.cat([g.flatten() for g in gs])
    assert (flat(g_fast) - flat(g_ref)).norm() / flat(g_ref).norm() < BF16_GRAD_RTOL


def test_unsupported_encoding_falls_back_to_autograd():
    torch.manual_seed(0)
    field = build_field(IdentityEncoding(3), 16, 2, "softplus")
    assert not field.has_explicit_grad
    x = torch.rand(10, 3)
    cs = evaluate_current(field, x, torch.zeros(10, 3), None, create_graph=True)
    assert cs.grad_f.requires_grad


def test_precision_names():
    assert resolve_precision("fp32", torch.device("cpu")) is None
    assert resolve_precision("bf16", torch.device("cpu")) is torch.bfloat16
    assert resolve_precision("auto", torch.device("cpu")) in (None, torch.bfloat16)
    with pytest.raises(ValueError, match="unknown precision"):
        resolve_precision("fp8", torch.device("cpu"))
    with pytest.raises(ValueError, match="unknown grad mode"):
        build_field(RandomFourierFeatures(3, 8), 8, 1, "softplus", grad="forward")


@pytest.mark.parametrize("activation", ["softplus", "relu", "silu", "tanh"])
@pytest.mark.parametrize("cdim", [0, 7])
def test_forward_with_condition_as_bias_equals_the_concatenated_form(activation, cdim):
    """field(x, c) of an explicit-mode field (condition as a first-layer bias) = MLP([c | γ(x)]) of autograd
    mode, in value and in the gradients of the parameters and the condition."""
    field = _field(activation, cdim)
    x, _, cond = _inputs(cdim)
    results = []
    for mode in ("autograd", "explicit"):
        field.grad_mode = mode
        f = field(x, cond)
        params = list(field.parameters()) + ([cond] if cond is not None else [])
        results.append((f, torch.autograd.grad((f * torch.linspace(-1, 2, f.numel()).reshape(f.shape)).sum(), params)))
    (f_ref, g_ref), (f_fast, g_fast) = results
    assert f_fast.shape == f_ref.shape == x.shape[:-1]
    torch.testing.assert_close(f_fast, f_ref, rtol=1e-12, atol=1e-12)
    for a, b in zip(g_fast, g_ref):
        torch.testing.assert_close(a, b, rtol=1e-11, atol=1e-11 * b.abs().max().item())


def test_forward_keeps_the_autograd_form_for_points_that_require_grad():
    field = _field("softplus", 0)
    x = torch.rand(20, 3, dtype=torch.float64, requires_grad=True)
    (g,) = torch.autograd.grad(field(x).sum(), x)
    field.grad_mode = "autograd"
    (g_ref,) = torch.autograd.grad(field(x).sum(), x)
    torch.testing.assert_close(g, g_ref)


def test_a_condition_that_does_not_match_the_points_batch_is_an_error():
    field = _field("softplus", 7)
    cond = torch.randn(3, 7, dtype=torch.float64)
    for x in (torch.rand(20, 3, dtype=torch.float64), torch.rand(2, 20, 3, dtype=torch.float64)):
        with pytest.raises(ValueError, match="needs batched points"):
            field(x, cond)
    assert field(torch.rand(3, 20, 3, dtype=torch.float64), cond).shape == (3, 20)
    assert field(torch.rand(3, 20, 3, dtype=torch.float64), cond[:1]).shape == (3, 20)  # shared by all


def test_auto_precision_says_what_it_picked_and_why(monkeypatch):
    from deepcurrents.models import field as field_mod

    for has_amx, name in ((True, "bf16"), (False, "fp32")):
        monkeypatch.setattr(field_mod, "_cpu_has_amx_bf16", lambda v=has_amx: v)
        line = field_mod.describe_precision("auto", torch.device("cpu"))
        assert line.startswith(f"precision=auto: {name}") and ("has AMX" in line) == has_amx
        assert resolve_precision("auto", torch.device("cpu")) == (torch.bfloat16 if has_amx else None)
