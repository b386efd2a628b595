"""The loops' rigid frame of a shape-space field (model.frame=loops): Kabsch against known motions, the exact
invariance of f under a rigid motion of points and loops together, ∇f against autograd, a checkpoint round trip."""

import math

import pytest
import torch

from deepcurrents.geometry.loops import scale_loop
from deepcurrents.geometry.rigid import kabsch
from deepcurrents.geometry.rotations import euler_rotation
from deepcurrents.models.fourier import RandomFourierFeatures
from deepcurrents.models.loop_frame import to_frame
from deepcurrents.models.shape_space import FixedCondition, ShapeSpaceField


def two_loops(n=24):
    """Two non-planar closed curves (n, 3) each, not symmetric (a frame against them is unique)."""
    s = torch.linspace(0, 2 * math.pi, n + 1, dtype=torch.float64)[:-1]
    a = torch.stack([0.2 * torch.cos(s), 0.12 * torch.sin(s), 0.03 * torch.sin(2 * s)], -1)
    b = torch.stack([0.3 + 0.05 * torch.cos(s), 0.1 + 0.08 * torch.sin(s), 0.2 + 0.02 * torch.cos(3 * s)], -1)
    return a, b


def framed_field(dtype=torch.float64):
    torch.manual_seed(0)
    field = ShapeSpaceField(RandomFourierFeatures(3, 16, 2.0), 16, 2, "softplus", 3, 2, 8, 8,
                            frame="loops").to(dtype)
    a, b = two_loops()
    field.set_frame_template(torch.cat([a, b]) + torch.tensor([0.01, -0.02, 0.03], dtype=torch.float64))
    return field


def rigid(angles, shift):
    return euler_rotation(torch.tensor(angles, dtype=torch.float64)), torch.tensor(shift, dtype=torch.float64)


def test_kabsch_recovers_a_rigid_motion_exactly_and_never_a_reflection():
    a, b = two_loops()
    template = torch.cat([a, b])
    for angles, shift in (((0.3, -1.2, 2.5), (0.1, -0.4, 0.2)), ((math.pi, 0.0, 0.0), (0.0, 0.0, 0.0))):
        m, s = rigid(angles, shift)
        r, t = kabsch((template @ m.t() + s)[None], template)
        assert torch.allclose(r[0], m, atol=1e-12) and torch.allclose(t[0], s, atol=1e-12)
    mirrored = template * torch.tensor([1.0, 1.0, -1.0], dtype=torch.float64)  # best fit is a reflection
    r, _ = kabsch(mirrored[None], template)
    assert torch.allclose(torch.linalg.det(r), torch.ones(1, dtype=torch.float64), atol=1e-12)
    assert torch.allclose(r[0] @ r[0].t(), torch.eye(3, dtype=torch.float64), atol=1e-12)
    with pytest.raises(ValueError, match="same n"):
        kabsch(template[None, :-1], template)


def test_a_loop_rescaled_along_its_own_axes_keeps_its_frame():
    a, _ = two_loops()
    r, t = kabsch(scale_loop(a, torch.tensor([1.15, 0.85]))[None], a)
    assert torch.allclose(r[0], torch.eye(3, dtype=torch.float64), atol=1e-12)
    assert torch.allclose(t[0], torch.zeros(3, dtype=torch.float64), atol=1e-12)


def test_f_is_invariant_under_a_rigid_motion_of_points_and_loops_and_grad_f_turns_with_it():
    field = framed_field()
    a, b = two_loops()
    loops = [a[None], b[None]]
    code = 0.1 * torch.randn(1, 8, dtype=torch.float64)
    x = 0.4 * torch.randn(1, 50, 3, dtype=torch.float64)
    m, s = rigid((0.2, -0.15, 0.1), (0.04, -0.03, 0.05))
    c = field.condition(code, loops)
    c_moved = field.condition(code, [lp @ m.t() + s for lp in loops])
    assert c.shape == (1, 8 + 2 * 8 + 12)
    assert torch.allclose(c_moved[:, :24], c[:, :24], atol=1e-12)  # the encoders see the loops in the frame
    f, g = field.value_and_input_grad(x, c, create_graph=False)
    f2, g2 = field.value_and_input_grad(x @ m.t() + s, c_moved, create_graph=False)
    assert torch.allclose(f2, f, atol=1e-11)
    assert torch.allclose(g2, g @ m.t(), atol=1e-10)
    assert not torch.allclose(field(x @ m.t() + s, c), f, atol=1e-4)  # the frame, not a blind field, does it


def test_explicit_grad_in_the_frame_matches_autograd_of_the_framed_field():
    field = framed_field()
    a, b = two_loops()
    m, s = rigid((0.5, 0.3, -0.7), (0.1, 0.0, -0.1))
    c = field.condition(0.1 * torch.randn(2, 8, dtype=torch.float64),
                        [torch.stack([a, a @ m.t() + s]), torch.stack([b, b @ m.t() + s])])
    x = (0.4 * torch.randn(2, 30, 3, dtype=torch.float64)).requires_grad_(True)
    (g_auto,) = torch.autograd.grad(field(x, c).sum(), x)
    _, g = field.value_and_input_grad(x.detach(), c, create_graph=False)
    assert torch.allclose(g, g_auto, atol=1e-12)
    one = FixedCondition(field, c[1:])  # a single shape, the single-surface interface
    assert torch.allclose(one(x[1].detach()), field(x.detach(), c)[1], atol=1e-13)


def test_the_template_travels_with_the_weights_and_a_field_without_one_says_so():
    field = framed_field()
    fresh = ShapeSpaceField(RandomFourierFeatures(3, 16, 2.0), 16, 2, "softplus", 3, 2, 8, 8, frame="loops").double()
    a, b = two_loops()
    with pytest.raises(ValueError, match="mean loops"):
        fresh.condition(torch.zeros(1, 8, dtype=torch.float64), [a[None], b[None]])
    fresh.load_state_dict(field.state_dict())
    assert torch.equal(fresh.frame_template, field.frame_template)
    code, loops = torch.zeros(1, 8, dtype=torch.float64), [a[None], b[None]]
    assert torch.equal(fresh.condition(code, loops), field.condition(code, loops))
    plain = ShapeSpaceField(RandomFourierFeatures(3, 16, 2.0), 16, 2, "softplus", 3, 2, 8, 8)
    assert "frame_template" not in plain.state_dict()  # the paper's field: checkpoints as before
    with pytest.raises(ValueError, match="model.frame='world'"):
        ShapeSpaceField(RandomFourierFeatures(3, 16, 2.0), 16, 2, "softplus", 3, 2, 8, 8, frame="world")


def test_to_frame_undoes_the_motion_that_kabsch_found():
    a, b = two_loops()
    template = torch.cat([a, b])
    m, s = rigid((1.0, 0.2, -0.3), (0.3, 0.2, 0.1))
    r, t = kabsch((template @ m.t() + s)[None], template)
    assert torch.allclose(to_frame((template @ m.t() + s)[None], r, t)[0], template, atol=1e-12)


def test_an_augmented_hand_seen_in_its_loops_frame_is_the_prepared_hand():
    """The §5.3 rotation and shift of a prepared hand vanish in the frame (its loop scaling does not: that is left to
    the network), against the category's mean loops from `ShapeSpaceData.frame_template`."""
    from pathlib import Path

    from deepcurrents.data.augmentation import AugmentParams, augment_vertices
    from deepcurrents.data.shape_space import ShapeSpaceData

    root = Path(__file__).resolve().parents[1] / "data" / "prepared"
    if not (root / "hands" / "manifest.json").is_file():
        pytest.skip("data/prepared/hands missing: run `python -m data_prep` (make prep)")
    data = ShapeSpaceData(str(root), "hands", num_shapes=3, num_loops=1)
    template = data.frame_template()
    item = data.items[1]
    loops = [torch.cat([it["vertices"][lp] for lp in it["loops"]]) for it in data.items]
    assert torch.allclose(template, torch.stack(loops).mean(0), atol=1e-6)
    v = item["vertices"].double()
    params = AugmentParams(torch.tensor([0.15, -0.1, 0.17], dtype=torch.float64), torch.ones(1, 2, dtype=torch.float64),
                           torch.tensor([0.03, -0.04, 0.02], dtype=torch.float64))
    moved = augment_vertices(v, item["loops"], item["harmonic_weights"], params)
    assert (moved - v).abs().max() > 0.05  # a real motion
    seen = []
    for verts in (v, moved):
        r, t = kabsch(verts[item["loops"][0]][None], template.double())
        seen.append(to_frame(verts[None], r, t)[0])
    assert torch.allclose(seen[1], seen[0], atol=1e-10)
    scaled = augment_vertices(v, item["loops"], item["harmonic_weights"],
                              AugmentParams(params.angles * 0, torch.tensor([[1.15, 0.85]], dtype=torch.float64),
                                            params.shift * 0))
    r, t = kabsch(scaled[item["loops"][0]][None], v[item["loops"][0]])
    assert torch.allclose(r[0], torch.eye(3, dtype=torch.float64), atol=1e-9)  # its own rescaled loop: no turn
