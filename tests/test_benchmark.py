"""Benchmark helpers: the matmul FLOP counter and the surface-loss setup of the step shapes."""

import torch

from deepcurrents.benchmark.flop_count import MatmulFlops
from deepcurrents.benchmark.steps import SURFACE_EPS, margin_for_active_share


def test_matmul_flops_counts_forward_backward_and_double_backward_exactly():
    n, a, b = 37, 11, 5
    x = torch.randn(n, a, requires_grad=True)
    w = torch.randn(b, a, requires_grad=True)
    bias = torch.randn(b, requires_grad=True)
    with MatmulFlops() as c:
        y = torch.nn.functional.linear(x, w, bias)  # addmm: 2nab
    assert c.flops == 2 * n * a * b
    with MatmulFlops() as c:
        (gx,) = torch.autograd.grad(torch.tanh(y).sum(), x, create_graph=True)  # dy · W: 2nab
        gx.square().sum().backward()  # its backward: W's gradient and dy's adjoint (2 products) + y's: 2 more
    assert c.flops == 5 * 2 * n * a * b
    with MatmulFlops() as c:
        torch.bmm(torch.randn(3, n, a), torch.randn(3, a, b))
        torch.sin(x)  # elementwise work is not counted
    assert c.flops == 3 * 2 * n * a * b


def test_margin_gives_the_requested_share_of_active_hinges():
    g = torch.Generator().manual_seed(0)
    batch = {"surface": torch.rand(2, 500, 3, generator=g), "surface_normals": torch.randn(2, 500, 3, generator=g)}
    f = lambda x: torch.sin(5 * x).sum(-1)
    for share in (0.08, 0.4):
        margin = margin_for_active_share(f, batch, share)
        s, n = batch["surface"], batch["surface_normals"]
        gap = margin - f(s - SURFACE_EPS * n) + f(s + SURFACE_EPS * n)
        assert abs(float((gap > 0).double().mean()) - share) < 2e-3
