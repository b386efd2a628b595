"""A literal implementation of DeepCurrents §5.1, in the paper's own code style: the benchmark baseline.

Self-contained on purpose (it imports nothing from the framework): its own random Fourier features with
2π, an `nn.Sequential` 2048 → 256×4 softplus → 1 decoder, the Biot–Savart field by eq. 15, ∇f by
`torch.autograd.grad(create_graph=True)`, the mass loss E|∇f + α| (optionally with a projected metric
and a conditioning code, for the §5.2/§5.3 step shapes), and Adam.
"""

from __future__ import annotations

import math

import torch
from torch import nn


class RFF(nn.Module):
    def __init__(self, in_dim=3, n=1024, sigma=2.0):
        super().__init__()
        self.register_buffer("B", torch.randn(in_dim, n) * sigma)

    def forward(self, x):
        x_proj = 2 * math.pi * x @ self.B
        return torch.cat([torch.sin(x_proj), torch.cos(x_proj)], dim=-1)


def make_model(cond_dim=0, width=256):
    return nn.Sequential(
        nn.Linear(2048 + cond_dim, width), nn.Softplus(),
        nn.Linear(width, width), nn.Softplus(),
        nn.Linear(width, width), nn.Softplus(),
        nn.Linear(width, width), nn.Softplus(),
        nn.Linear(width, 1),
    )


def biot_savart(x, v0, v1):
    """Eq. 15: x (..., N, 3); segment endpoints v0, v1 (..., S, 3) → (..., N, 3), scaled by 1e-3."""
    t = v1 - v0
    t = t / t.norm(dim=-1, keepdim=True)
    r0 = v0.unsqueeze(-3) - x.unsqueeze(-2)
    r1 = v1.unsqueeze(-3) - x.unsqueeze(-2)
    r0n = r0 / r0.norm(dim=-1, keepdim=True)
    r1n = r1 / r1.norm(dim=-1, keepdim=True)
    tt = t.unsqueeze(-3).expand_as(r0)
    c = torch.cross(tt, r0, dim=-1)
    num = (tt * (r1n - r0n)).sum(-1, keepdim=True)
    return 1e-3 * (num * c / (c * c).sum(-1, keepdim=True)).sum(-2)


class LiteralDeepCurrents:
    """One model + optimiser; `train_step(x, v0, v1, ...)` is one SGD step of eq. 21."""

    def __init__(self, cond_dim=0, lr=5e-4, device="cpu"):
        self.rff = RFF().to(device)
        self.model = make_model(cond_dim).to(device)
        self.params = list(self.model.parameters())
        self.codes = None
        if cond_dim:
            self.codes = nn.Parameter(0.1 * torch.randn(8, cond_dim, device=device))  # latent codes
            self.params.append(self.codes)
        self.opt = torch.optim.Adam(self.params, lr=lr)

    def f(self, x, code=None):
        h = self.rff(x)
        if code is not None:
            h = torch.cat([code[:, None, :].expand(*h.shape[:-1], code.shape[-1]), h], dim=-1)
        return self.model(h).squeeze(-1)

    def train_step(self, x, v0, v1, normals=None, surf=None, surf_n=None, idx=None, margin=0.01):
        alpha = biot_savart(x, v0, v1)
        x = x.clone().requires_grad_(True)
        code = self.codes[idx] if self.codes is not None else None
        f = self.f(x, code)
        grad = torch.autograd.grad(f, x, grad_outputs=torch.ones_like(f), create_graph=True)[0]
        omega = grad + alpha
        if normals is not None:  # B_x = I − n nᵀ (§4.3, eq. 22 with w = 1)
            omega = omega - (omega * normals).sum(-1, keepdim=True) * normals
        loss = omega.norm(dim=-1).mean()
        if surf is not None:  # surface loss, eq. 24
            eps = 0.02
            loss = loss + torch.relu(margin - self.f(surf - eps * surf_n, code) + self.f(surf + eps * surf_n, code)).mean()
        self.opt.zero_grad()
        loss.backward()
        self.opt.step()
        return loss.detach()
