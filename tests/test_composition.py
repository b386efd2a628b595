"""A constructed composition case for the shape space's local codes (model.local_resolution > 0).

Two training shapes are one sheet over the disk |p| ≤ R with a bump at place A, and the same sheet with a bump
at place B; the unseen shape has both bumps. The field is fitted to each sheet's truncated height function
f = clamp(z − h(x, y), ±T) (the sheet its zero level set) by regression: small enough for a test, and the part
the design decides (whether a code can hold two independently placed parts). A held-out fit (`fit_code`, the
network frozen) of the two-bump sheet is scored by the mean |f| on that sheet (the vertical distance to it,
within T); each training code scores the bump it lacks. With local codes the fit is closer than either
training shape (measured: 0.0063 against 0.019 for either training code, the training fit itself 0.0068); the
global code alone only blends the two (0.0147 against 0.018–0.019), which the fixture prints (pytest -s).
"""

import math

import pytest
import torch

from deepcurrents.code_fitting import fit_code
from deepcurrents.models.fourier import RandomFourierFeatures
from deepcurrents.models.shape_space import ShapeSpaceField
from tests.test_code_fitting import hand_item

RADIUS, HEIGHT, WIDTH, TRUNCATION = 0.4, 0.2, 0.08, 0.15
CENTRES = {"A": (-0.18, 0.0), "B": (0.18, 0.0)}
TRAIN_STEPS, FIT_STEPS = 600, 300


def height(p: torch.Tensor, bumps: str) -> torch.Tensor:
    """h(x, y) of the sheet with `bumps` ("A", "B", "AB"), p (..., 2)."""
    h = torch.zeros(p.shape[:-1])
    for b in bumps:
        c = torch.tensor(CENTRES[b])
        h = h + HEIGHT * torch.exp(-(p - c).pow(2).sum(-1) / (2 * WIDTH**2))
    return h


def box_points(n: int, g: torch.Generator) -> torch.Tensor:
    """n points over the disk's cylinder, z in [−T, HEIGHT + T]: (n, 3)."""
    r = RADIUS * torch.rand(n, generator=g).sqrt()
    t = 2 * math.pi * torch.rand(n, generator=g)
    z = (HEIGHT + 2 * TRUNCATION) * torch.rand(n, generator=g) - TRUNCATION
    return torch.stack([r * torch.cos(t), r * torch.sin(t), z], -1)


def target(x: torch.Tensor, bumps: str) -> torch.Tensor:
    return (x[..., 2] - height(x[..., :2], bumps)).clamp(-TRUNCATION, TRUNCATION)


def rim() -> list[torch.Tensor]:
    t = torch.linspace(0, 2 * math.pi, 33)[:-1]
    return [torch.stack([RADIUS * torch.cos(t), RADIUS * torch.sin(t), torch.zeros_like(t)], -1)[None]]


def train_space(local: bool) -> ShapeSpaceField:
    torch.manual_seed(0)
    kw = {"local_resolution": 4, "local_features": 8, "local_bounds": (-0.5, 0.5)} if local else {}
    field = ShapeSpaceField(RandomFourierFeatures(3, 64, 2.5), 64, 2, "softplus", 2, 1, 16, 8, **kw)
    opt = torch.optim.Adam(field.parameters(), lr=3e-3)
    g = torch.Generator().manual_seed(0)
    loops = [lp.expand(2, -1, -1) for lp in rim()]
    for _ in range(TRAIN_STEPS):
        x = box_points(1000, g)[None].expand(2, -1, -1)
        f = field(x, field.encode_condition({"shape_index": torch.arange(2), "loops": loops}))
        loss = (f - torch.stack([target(x[0], "A"), target(x[0], "B")])).pow(2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    return field


def sheet_error(field, code: torch.Tensor, bumps: str) -> float:
    """Mean |f| of the shape of `code` on the sheet with `bumps` (its vertical distance, truncated at T)."""
    g = torch.Generator().manual_seed(1)
    p = box_points(4000, g)[:, :2]
    on_sheet = torch.cat([p, height(p, bumps)[:, None]], -1)[None]
    with torch.no_grad():
        return float(field(on_sheet, field.condition(code[None], rim()))[0].abs().mean())


def fitted_code(field) -> torch.Tensor:
    g = torch.Generator().manual_seed(2)

    def regression(fld, batch):  # the two-bump sheet's height function at fresh points
        x = box_points(1000, g)[None]
        return {"mse": (fld(x, fld.condition(batch["codes"], rim())) - target(x, "AB")).pow(2).mean()}

    code, _ = fit_code(field, hand_item(), {"points_per_step": 8, "surface_points_per_step": 8},
                       steps=FIT_STEPS, lr=1e-2, objective=regression, global_share=0.3)
    return code


@pytest.fixture(scope="module")
def errors():
    out = {}
    for design in ("local", "global"):
        field = train_space(design == "local")
        codes = field.codes.weight.detach()
        out[design] = {"train A on A": sheet_error(field, codes[0], "A"),
                       "train A on AB": sheet_error(field, codes[0], "AB"),
                       "train B on AB": sheet_error(field, codes[1], "AB"),
                       "fit on AB": sheet_error(field, fitted_code(field), "AB")}
    print({d: {k: round(v, 4) for k, v in e.items()} for d, e in out.items()})
    return out


@pytest.mark.long
def test_local_codes_fit_two_bumps_closer_than_either_one_bump_training_shape(errors):
    e = errors["local"]
    assert e["train A on A"] < 0.5 * e["train A on AB"]  # the space tells its training shapes apart
    assert e["fit on AB"] < 0.5 * min(e["train A on AB"], e["train B on AB"])
