"""Shape-space training extras: the interpolant regulariser, the code penalty, the codes' learning
rate, near-surface sampling of augmented meshes and the interpolant keys of the batches."""

import functools

import pytest
import torch

from deepcurrents.current import EuclideanMetric
from deepcurrents.data.minimal import step_generator
from deepcurrents.geometry.biot_savart import loops_to_segments
from deepcurrents.objectives import (
    CurrentObjective,
    ReconstructionObjective,
    ShapeSpaceObjective,
    interpolant_mass,
)
from tests.test_shape_space import REPO, prepared_or_skip, tiny_field


def loop_batch(bt=3, n=12, seed=0):
    """Bt items of two loops each (circles of different radii and heights): loops [(Bt, n, 3)] and segments."""
    g = torch.Generator().manual_seed(seed)
    t = torch.linspace(0, 2 * torch.pi, n + 1, dtype=torch.float64)[:-1]
    loops = []
    for k in range(2):
        r = 0.2 + 0.1 * torch.rand(bt, 1, generator=g, dtype=torch.float64)
        z = (-0.2 if k == 0 else 0.2) + 0.05 * torch.rand(bt, 1, generator=g, dtype=torch.float64)
        loops.append(torch.stack([r * torch.cos(t), r * torch.sin(t), z.expand(bt, n)], -1))
    seg = torch.stack([loops_to_segments([lp[i] for lp in loops]) for i in range(bt)])
    return loops, seg


def mixed_batch(lam, partner, p=64):
    loops, seg = loop_batch(len(partner))
    x = 0.8 * (2 * torch.rand(len(partner), p, 3, generator=torch.Generator().manual_seed(1),
                              dtype=torch.float64) - 1)
    return {"shape_index": torch.arange(len(partner)), "loops": loops, "segments": seg, "points": x,
            "mix_partner": torch.tensor(partner), "mix_weight": torch.tensor(lam, dtype=torch.float64),
            "mix_points": x}


def test_interpolant_mass_at_the_ends_is_the_euclidean_mass_of_the_item_or_its_partner():
    field = tiny_field()
    batch = mixed_batch([0.0, 0.0, 0.0], [1, 2, 0])
    plain = CurrentObjective(EuclideanMetric())(field, batch)["current"]
    assert torch.allclose(interpolant_mass(field, batch), plain, rtol=1e-12, atol=0)
    ends = mixed_batch([1.0, 1.0, 1.0], [1, 2, 0])  # every item becomes its partner, at the item's points
    swapped = dict(ends, shape_index=ends["shape_index"][[1, 2, 0]],
                   loops=[lp[[1, 2, 0]] for lp in ends["loops"]], segments=ends["segments"][[1, 2, 0]])
    assert torch.allclose(interpolant_mass(field, ends), CurrentObjective(EuclideanMetric())(field, swapped)["current"],
                          rtol=1e-12, atol=0)


def test_interpolant_mass_mixes_codes_and_loops_and_trains_both_codes_and_the_encoders():
    field = tiny_field()
    batch = mixed_batch([0.3, 0.5, 0.9], [1, 2, 0])
    loss = interpolant_mass(field, batch)
    loss.backward()
    assert torch.all(field.codes.weight.grad.abs().sum(1) > 0)  # every code enters two mixtures
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for enc in field.boundary_encoders
               for p in enc.parameters())
    # it is the Euclidean mass of the mixed shape, written out for item 0
    w = 0.3
    code = (1 - w) * field.codes.weight[0] + w * field.codes.weight[1]
    lps = [(1 - w) * lp[0] + w * lp[1] for lp in batch["loops"]]
    one = {"points": batch["mix_points"][:1], "segments": loops_to_segments(lps)[None], "codes": code[None],
           "loops": [lp[None] for lp in lps], "shape_index": torch.tensor([0])}
    by_hand = CurrentObjective(EuclideanMetric())(field, one)["current"]
    # items 0 and 1 mixed with each other at 0.3 and 0.7 are both that shape: at the same points, the same mass
    pair = {"shape_index": torch.tensor([0, 1]), "loops": [lp[:2] for lp in batch["loops"]],
            "mix_partner": torch.tensor([1, 0]), "mix_weight": torch.tensor([0.3, 0.7], dtype=torch.float64),
            "mix_points": batch["mix_points"][[0, 0]]}
    assert torch.allclose(interpolant_mass(field, pair), by_hand, rtol=1e-10, atol=0)


def test_shape_space_objective_is_the_reconstruction_objective_without_its_extras():
    field = tiny_field(num_loops=2)
    loops, seg = loop_batch(3)
    g = torch.Generator().manual_seed(2)
    x = 0.8 * (2 * torch.rand(3, 50, 3, generator=g, dtype=torch.float64) - 1)
    batch = {"shape_index": torch.arange(3), "loops": loops, "segments": seg, "points": x,
             "metric_normals": torch.nn.functional.normalize(torch.randn(3, 50, 3, generator=g, dtype=torch.float64),
                                                             dim=-1),
             "metric_weights": torch.rand(3, 50, generator=g, dtype=torch.float64),
             "surface_points": x[:, :20], "surface_normals": torch.zeros(3, 20, 3, dtype=torch.float64),
             "surface_eps": torch.full((3, 20), 0.02, dtype=torch.float64)}
    batch["surface_normals"][..., 2] = 1
    plain, extra = ReconstructionObjective()(field, batch), ShapeSpaceObjective()(field, batch)
    assert plain.keys() == extra.keys() == {"current", "surface"}
    assert all(torch.equal(plain[k], extra[k]) for k in plain)
    penalised = ShapeSpaceObjective(code_penalty=True)(field, batch)
    assert torch.allclose(penalised["code_norm"], (field.codes.weight ** 2).sum(1).mean())
    with_mix = ShapeSpaceObjective()(field, dict(batch, mix_partner=torch.tensor([1, 2, 0]),
                                                 mix_weight=torch.tensor([0.5, 0.5, 0.5], dtype=torch.float64),
                                                 mix_points=x))
    assert set(with_mix) == {"current", "surface", "interpolant_mass"} and torch.isfinite(with_mix["interpolant_mass"])


def test_codes_get_their_own_learning_rate():
    from deepcurrents.models.fourier import RandomFourierFeatures
    from deepcurrents.models.shape_space import ShapeSpaceField
    from deepcurrents.systems.current_module import CurrentModule

    field = ShapeSpaceField(RandomFourierFeatures(3, 8, 2.0), 8, 1, "softplus", 3, 1, 4, 4, code_lr_scale=10.0)
    module = CurrentModule(field, ReconstructionObjective(), functools.partial(torch.optim.Adam, lr=1e-3))
    groups = module.parameter_groups()
    assert any(g.get("lr") == pytest.approx(1e-2) and g["params"] == [field.codes.weight] for g in groups)
    assert sum(len(g["params"]) for g in groups) == len(list(field.parameters()))


def test_batches_carry_reproducible_interpolants_and_near_surface_points(one_thread):
    prepared_or_skip()
    from deepcurrents.data.importance import NearSurfaceSampler
    from deepcurrents.data.shape_space import ShapeSpaceData

    dm_kw = {"root": REPO / "data" / "prepared", "category": "hands", "num_shapes": 4, "shapes_per_batch": 3,
             "points_per_shape": 400, "surface_points_per_shape": 100, "interpolant_points": 50,
             "near_surface_fraction": 0.5}
    dm = ShapeSpaceData(**dm_kw)
    stream = dm.stream()
    b = stream.sample(step_generator(0, 3))
    assert b["mix_points"].shape == (3, 50, 3) and float(b["mix_points"].abs().max()) <= 1.0
    assert torch.all(b["mix_partner"] != torch.arange(3)) and set(b["mix_partner"].tolist()) <= {0, 1, 2}
    assert torch.all((b["mix_weight"] >= 0) & (b["mix_weight"] <= 1))
    again = stream.sample(step_generator(0, 3))
    assert all(torch.equal(b[k], again[k]) for k in ("mix_points", "mix_partner", "mix_weight", "points"))
    late = ShapeSpaceData(**{**dm_kw, "interpolant_start_step": 10}).stream()
    assert "mix_points" not in late.sample(step_generator(0, 3), step=9)
    assert torch.equal(late.sample(step_generator(0, 3), step=10)["mix_points"], b["mix_points"])
    first = next(iter(ShapeSpaceData(**{**dm_kw, "interpolant_start_step": 10}).stream(start=9)))
    assert "mix_points" not in first and torch.equal(first["points"], stream.sample(step_generator(0, 9))["points"])
    # half of the current-loss points near the mesh: many more within 0.05 of Σ than a uniform draw gives
    from deepcurrents.geometry.mesh_ops import closest_points_on_mesh

    item = dm.items[0]
    d2, _, _ = closest_points_on_mesh(b["points"][0].numpy(), item["vertices"].numpy(), item["faces"].numpy())
    assert (d2 ** 0.5 < 0.15).mean() > 0.4
    # the sampled occupancy covers the surface and is a superset of the voxels the mesh passes through
    v, f = item["vertices"], item["faces"]
    exact = NearSurfaceSampler(v, f, fraction=0.5, radius=0.05)
    fast = NearSurfaceSampler(v, f, fraction=0.5, radius=0.05, occupancy="samples")
    on_mesh = fast.in_band(v.float())
    assert bool(on_mesh.all()) and 0.5 < fast.band_share / exact.band_share < 2.0
    # weights of the mixture proposal average to 1 (unbiased for E_U of a constant)
    _, w = fast.sample(200_000, torch.Generator().manual_seed(0))
    assert float(w.mean()) == pytest.approx(1.0, abs=0.01)
    with pytest.raises(Exception, match="occupancy"):
        NearSurfaceSampler(v, f, occupancy="voxels")


def test_bad_interpolant_and_pair_settings_are_one_clear_error():
    prepared_or_skip()
    from deepcurrents.config.evaluation import ShapeSpaceEval
    from deepcurrents.data.shape_space import ShapeSpaceData, ShapeSpaceDataError
    from deepcurrents.errors import ConfigError

    kw = {"root": REPO / "data" / "prepared", "category": "hands", "num_shapes": 3}
    with pytest.raises(ShapeSpaceDataError, match="interpolant_points"):
        ShapeSpaceData(**kw, interpolant_points=-1)
    with pytest.raises(ShapeSpaceDataError, match="interpolant_start_step"):
        ShapeSpaceData(**kw, interpolant_start_step=-5)
    # the evaluation's settings: each value by its rule, the shape indices against the data
    dm = ShapeSpaceData(**kw)
    with pytest.raises(ConfigError, match=r"^eval.code_usage_pairs=\[\[0, 0\]\]: must be a list of pairs"):
        ShapeSpaceEval.from_config({"code_usage_pairs": [[0, 0]]})
    with pytest.raises(ConfigError, match=r"^eval.code_usage_pairs \[\[0, 7\]\]: each pair must be two different "
                                          r"training shapes \(0..2\)$"):
        ShapeSpaceEval(code_usage_pairs=((0, 7),)).checked(dm)
    with pytest.raises(ConfigError, match="^eval.train_shapes='every': must be all or a list of mesh indices"):
        ShapeSpaceEval.from_config({"train_shapes": "every"})
    with pytest.raises(ConfigError, match=r"^eval.train_shapes \[3\] are not training shapes \(0..2\)$"):
        ShapeSpaceEval(train_shapes=(3,)).checked(dm)
    with pytest.raises(ConfigError, match=rf"^eval.heldout_shapes \[1\] are not held-out meshes of hands "
                                          rf"\(3..{len(dm.category) - 1}\)$"):
        ShapeSpaceEval(heldout_shapes=(1,)).checked(dm)
    ev = ShapeSpaceEval.from_config({"train_shapes": "all", "heldout_shapes": "all"}).checked(dm)
    assert ev.train_shapes == (0, 1, 2) and ev.heldout_shapes == tuple(range(3, len(dm.category)))
