"""Time-to-quality machinery: the training clock and budget, the warm-up + cosine schedule, the
importance sampler of the current loss (unbiased), and the benchmark's composition of configurations."""

import json
import math

import pytest
import torch

from deepcurrents.data.importance import NearSurfaceSampler
from deepcurrents.errors import ConfigError
from deepcurrents.schedules import warmup_cosine, warmup_cosine_factor


def test_warmup_cosine_reaches_its_end_points():
    assert warmup_cosine_factor(0, 10, 110, 0.01) == pytest.approx(0.1)
    assert warmup_cosine_factor(9, 10, 110, 0.01) == pytest.approx(1.0)
    assert warmup_cosine_factor(10, 10, 110, 0.01) == pytest.approx(1.0)
    assert warmup_cosine_factor(60, 10, 110, 0.01) == pytest.approx(0.505)  # half way: the mean of 1 and 0.01
    assert warmup_cosine_factor(110, 10, 110, 0.01) == pytest.approx(0.01)
    assert warmup_cosine_factor(500, 10, 110, 0.01) == pytest.approx(0.01)
    opt = torch.optim.SGD([torch.zeros(1, requires_grad=True)], lr=2.0)
    sched = warmup_cosine(opt, total_steps=4, warmup_steps=0, final_fraction=0.0)
    lrs = []
    for _ in range(5):
        lrs.append(opt.param_groups[0]["lr"])
        opt.step()
        sched.step()
    assert lrs == pytest.approx([2.0, 2 * 0.5 * (1 + math.cos(math.pi / 4)), 1.0,
                                 2 * 0.5 * (1 + math.cos(3 * math.pi / 4)), 0.0])


@pytest.mark.parametrize("kw", [{"total_steps": 0}, {"total_steps": 10, "warmup_steps": -1},
                                {"total_steps": 10, "final_fraction": 1.5}, {"total_steps": 2.5}])
def test_warmup_cosine_refuses_bad_values(kw):
    opt = torch.optim.SGD([torch.zeros(1, requires_grad=True)], lr=1.0)
    with pytest.raises(ConfigError):
        warmup_cosine(opt, **kw)


class _FakeClock:
    def __init__(self):
        self.t = 0.0

    def training_seconds_so_far(self):
        return self.t


def test_warmup_cosine_with_a_time_horizon_ends_with_whichever_clock_ends_first():
    """With total_seconds the cosine's progress is max(step share, time share): it reaches final_fraction at the
    budget even when max_steps is far away, and at max_steps when the budget is far away."""
    assert warmup_cosine_factor(60, 10, 10**6, 0.0, time_fraction=0.5) == pytest.approx(0.5)
    assert warmup_cosine_factor(60, 10, 110, 0.0, time_fraction=0.01) == pytest.approx(0.5)
    assert warmup_cosine_factor(5, 10, 110, 0.0, time_fraction=1.0) == 0.0  # the ramp is capped by the cosine
    opt = torch.optim.SGD([torch.zeros(1, requires_grad=True)], lr=2.0)
    sched = warmup_cosine(opt, total_steps=-1, warmup_steps=0, final_fraction=0.0, total_seconds=100.0)
    clock = _FakeClock()
    assert opt.param_groups[0]["lr"] == 2.0  # no clock attached yet: time share 0
    sched.training_clock = clock
    lrs = []
    for t in (25.0, 50.0, 100.0, 400.0):
        clock.t = t
        opt.step()
        sched.step()
        lrs.append(opt.param_groups[0]["lr"])
    assert lrs == pytest.approx([1 + math.cos(math.pi / 4), 1.0, 0.0, 0.0])


@pytest.mark.parametrize("seconds", [0, -5, "abc"])
def test_warmup_cosine_refuses_a_bad_time_horizon(seconds):
    opt = torch.optim.SGD([torch.zeros(1, requires_grad=True)], lr=1.0)
    with pytest.raises(ConfigError, match="scheduler.total_seconds"):
        warmup_cosine(opt, total_steps=10, total_seconds=seconds)
    with pytest.raises(ConfigError, match="-1 with scheduler.total_seconds"):
        warmup_cosine(opt, total_steps=-1)


def _plane(half=0.3):
    v = torch.tensor([[-half, -half, 0], [half, -half, 0], [half, half, 0], [-half, half, 0]], dtype=torch.float32)
    return v, torch.tensor([[0, 1, 2], [0, 2, 3]])


def test_a_warmup_longer_than_the_run_is_shortened():
    opt = torch.optim.SGD([torch.zeros(1, requires_grad=True)], lr=1.0)
    sched = warmup_cosine(opt, total_steps=30, warmup_steps=200, final_fraction=0.0)
    assert opt.param_groups[0]["lr"] == pytest.approx(1 / 3)  # 3 warm-up steps (a tenth of the run)
    for _ in range(2):
        opt.step()
        sched.step()
    assert opt.param_groups[0]["lr"] == pytest.approx(1.0)


def test_near_surface_sampler_is_unbiased_for_the_uniform_expectation():
    """E[ŵ g] over the mixture equals E_U g: checked for g = 1 (E = 1) and g = a smooth bump, to 4 σ."""
    v, f = _plane()
    sampler = NearSurfaceSampler(v, f, (-1.0, 1.0), fraction=0.5, radius=0.05)
    assert 0 < sampler.band_share < 0.05  # a 0.6 × 0.6 sheet thickened by ~0.1: ~2 % of the 8-volume box
    x, w = sampler.sample(200_000, torch.Generator().manual_seed(0))
    assert x.shape == (200_000, 3) and (x.abs() <= 1).all()
    inside = sampler.in_band(x)
    assert inside.float().mean() > 0.5  # half drawn near Σ, plus the uniform ones that fall there
    # every point of M is really near the plane: |z| ≤ radius + one cell diagonal
    assert x[inside, 2].abs().max() <= 0.05 + math.sqrt(3) * sampler.cell + 1e-6

    def check(g, exact):
        vals = w * g(x).double()
        err = abs(float(vals.mean()) - exact)
        assert err <= 4 * float(vals.std()) / math.sqrt(len(vals)), (float(vals.mean()), exact)

    check(lambda p: torch.ones(len(p)), 1.0)
    # g = exp(-z²/(2s²)) on [-1, 1]³: E_U g = s √(2π) erf(1/(s√2)) / 2
    s = 0.02
    check(lambda p: torch.exp(-p[:, 2] ** 2 / (2 * s * s)), s * math.sqrt(2 * math.pi) * math.erf(1 / (s * math.sqrt(2))) / 2)
    # the weights are the density ratio of U's uniform law to the mixture drawn: q = (1 − β) + β 1_M / |M| (in units
    # of 1/|U|), so ŵ q = 1 exactly on both sides of M; and the mixture is what is drawn (its share in M, to 4 σ)
    beta, share = 0.5, sampler.band_share
    torch.testing.assert_close(w[inside] * ((1 - beta) + beta / share), torch.ones(int(inside.sum()), dtype=w.dtype))
    torch.testing.assert_close(w[~inside] * (1 - beta), torch.ones(int((~inside).sum()), dtype=w.dtype))
    p_in = beta + (1 - beta) * share
    assert abs(float(inside.double().mean()) - p_in) <= 4 * math.sqrt(p_in * (1 - p_in) / len(x))


@pytest.mark.parametrize("k", [0, 1, 2, 5])
def test_the_band_dilation_equals_the_dense_max_pool_at_the_grid_edges_and_with_repeated_voxels(k):
    import numpy as np

    from deepcurrents.data.importance import dilate_cube, dilate_cube_dense

    rng = np.random.default_rng(k)
    resolution = 16
    occupied = rng.integers(0, resolution, (40, 3))
    corners = np.array([[0, 0, 0], [resolution - 1] * 3, [0, resolution - 1, 3]])  # cubes cut by the grid's faces
    occupied = np.concatenate([occupied, occupied[:10], corners])  # repeats: a voxel holding several samples
    fast, dense = dilate_cube(occupied, resolution, k), dilate_cube_dense(occupied, resolution, k)
    assert fast.shape == (resolution**3,) and fast.dtype == bool
    assert np.array_equal(fast, dense)
    # one voxel in the middle: exactly its (2k+1)³ cube
    one = dilate_cube(np.array([[8, 8, 8]]), resolution, k).reshape(resolution, resolution, resolution)
    assert one.sum() == (2 * k + 1) ** 3 and one[8 - k:9 + k, 8 - k:9 + k, 8 - k:9 + k].all()


def test_near_surface_sampler_refuses_bad_values():
    v, f = _plane()
    for kw in ({"fraction": 1.0}, {"fraction": -0.1}, {"radius": 0.0}):
        with pytest.raises(ConfigError):
            NearSurfaceSampler(v, f, **kw)


def _circle_segments(radius: float = 0.5, n: int = 256) -> torch.Tensor:
    """Γ = the circle of this radius in the plane z = 0, as n segments (n, 2, 3)."""
    t = torch.linspace(0, 2 * math.pi, n + 1, dtype=torch.float64)
    p = torch.stack([radius * t.cos(), radius * t.sin(), torch.zeros_like(t)], -1)
    return torch.stack([p[:-1], p[1:]], 1)


def _distance_to_circle(x: torch.Tensor, radius: float = 0.5) -> torch.Tensor:
    return torch.sqrt((x[:, :2].norm(dim=1) - radius) ** 2 + x[:, 2] ** 2)


def test_near_boundary_sampler_covers_the_tube_and_is_unbiased():
    """Around a circle Γ of radius R: M holds every point within `radius` of Γ and nothing far from it, and
    E[ŵ g] equals E_U g for g = 1 and for g = exp(−d_Γ²/(2s²)), whose integral is exactly 2πR · 2πs² (Pappus:
    the cos term of the tube's volume element integrates to zero), to 4 σ."""
    R, radius = 0.5, 0.05
    sampler = NearSurfaceSampler.near_curve(_circle_segments(R), (-1.0, 1.0), fraction=0.5, radius=radius)
    assert 0 < sampler.band_share < 0.03  # a tube of a few cells around a 3.14-long curve in the 8-volume box
    g = torch.Generator().manual_seed(3)
    # points at distance < radius from Γ (a random angle, offset in the normal disk) are all in M
    phi, psi = 2 * math.pi * torch.rand(2, 5000, generator=g, dtype=torch.float64)
    rho = radius * torch.rand(5000, generator=g, dtype=torch.float64)
    r = R + rho * psi.cos()
    tube = torch.stack([r * phi.cos(), r * phi.sin(), rho * psi.sin()], -1)
    assert sampler.in_band(tube).all()
    x, w = sampler.sample(200_000, g)
    inside = sampler.in_band(x)
    # every point of M lies within the dilation (⌈radius / cell⌉ cells) plus one cell of Γ, per axis
    reach = (math.ceil(radius / sampler.cell) + 1) * sampler.cell * math.sqrt(3)
    assert _distance_to_circle(x[inside].double(), R).max() <= reach
    assert inside.float().mean() > 0.5

    def check(values, exact):
        vals = w * values
        err = abs(float(vals.mean()) - exact)
        assert err <= 4 * float(vals.std()) / math.sqrt(len(vals)), (float(vals.mean()), exact)

    check(torch.ones(len(x), dtype=torch.float64), 1.0)
    s = 0.02
    check(torch.exp(-_distance_to_circle(x.double(), R) ** 2 / (2 * s * s)), 2 * math.pi * R * 2 * math.pi * s * s / 8)
    for kw, key in (({"fraction": 1.0}, "fraction"), ({"fraction": -0.1}, "fraction"), ({"radius": 0.0}, "radius")):
        with pytest.raises(ConfigError, match=f"^data.near_boundary_{key}="):
            NearSurfaceSampler.near_curve(_circle_segments(R), **kw)


@pytest.mark.long
def test_near_boundary_sampling_keeps_the_minimal_surface_loss():
    """The disk's current loss at a fixed field (f = 0, so ω = α) drawn uniformly and near Γ: both estimate
    E_U|α|, which uniform sampling with 20× the points gives to < 0.5 %; the near-Γ batches carry weights."""
    from deepcurrents.data.minimal import MinimalSurfaceData
    from deepcurrents.objectives import CurrentObjective

    class ZeroField(torch.nn.Module):
        def forward(self, x, condition=None):
            return 0.0 * x.sum(-1, keepdim=True)

    def loss(data, steps, n):
        data.points_per_step = n
        stream = iter(data.train_dataloader())
        return [float(CurrentObjective()(ZeroField(), next(stream))["current"]) for _ in range(steps)]

    uniform = MinimalSurfaceData({"name": "circle"}, seed=0)
    near = MinimalSurfaceData({"name": "circle"}, seed=0, near_boundary_fraction=0.5, near_boundary_radius=0.05)
    batch = next(iter(near.train_dataloader()))
    assert batch["metric_weights"].shape == (1, near.points_per_step) and "metric_weights" not in next(
        iter(uniform.train_dataloader()))
    exact = torch.tensor(loss(uniform, 40, 50_000)).mean()
    for data in (uniform, near):
        est = torch.tensor(loss(data, 40, 2_500))
        assert abs(float(est.mean() - exact)) <= 4 * float(est.std()) / math.sqrt(len(est)) + 0.005 * float(exact)


def test_the_stream_carries_importance_weights_and_keeps_the_boundary_weighting():
    from test_reconstruction import grid_square, target_of

    from deepcurrents.data.reconstruction import ReconstructionStream

    t = target_of(*grid_square())
    plain = ReconstructionStream(t, points_per_step=2000, surface_points_per_step=10, seed=1)
    near = ReconstructionStream(t, points_per_step=2000, surface_points_per_step=10, seed=1,
                                near_surface_fraction=0.5, near_surface_radius=0.05)
    b0, b1 = plain.sample(torch.Generator().manual_seed(1)), near.sample(torch.Generator().manual_seed(1))
    assert b1["points"].shape == b0["points"].shape
    w_is = near.near.weights(b1["points"][0].double(), 0.5)
    # the second half (unweighted by eq. 23) carries exactly the importance weight
    torch.testing.assert_close(b1["metric_weights"][0, 1000:], w_is[1000:].float())
    assert (b1["points"][0, :, 2].abs() < 0.1).float().mean() > 0.45  # many more points near the sheet (z = 0)
    assert (b0["points"][0, :, 2].abs() < 0.1).float().mean() < 0.15


@pytest.mark.long
def test_the_clock_stops_at_the_budget_and_writes_the_curve(make_config, tmp_path):
    from deepcurrents.training import train

    cfg = make_config(["model=tiny", "data.points_per_step=256", "budget.train_seconds=4",
                       "budget.eval_at_seconds=[1,2,4]", "callbacks.checkpoint=null", "num_threads=1"])
    metrics = train(cfg)
    curve = json.loads((tmp_path / "quality_curve.json").read_text())
    pts = curve["points"]
    assert curve["budget_s"] == 4 and 2 <= len(pts) <= 3
    times = [p["train_seconds"] for p in pts]
    assert times == sorted(times) and times[-1] >= 4 and all(p["eval_seconds"] > 0 for p in pts)
    assert {"mesh_area_rel_error", "mean_distance", "step"} <= set(pts[-1])
    assert (tmp_path / "surface_budget" / "surface.png").is_file()  # the budget's evaluation keeps its picture
    # training stopped at the budget, far before max_steps (1e5), and the clock excludes evaluation time
    assert pts[-1]["step"] < 100_000 and metrics["train_seconds"] == pytest.approx(times[-1], abs=1.0)
    assert metrics["steps_per_second"] > 0


def test_a_time_horizon_schedule_decays_to_its_end_at_the_budget(make_config, tmp_path):
    """scheduler.total_seconds=${budget.train_seconds} with max_steps=-1: the run ends at the budget and the
    learning rate there is final_fraction × lr (the clock drives the schedule), far before any step horizon."""
    from deepcurrents.training import train

    cfg = make_config(["model=tiny", "data.points_per_step=256", "budget.train_seconds=3", "trainer.max_steps=-1",
                       "scheduler=cosine", "scheduler.warmup_steps=0", "scheduler.final_fraction=0.1",
                       "scheduler.total_seconds=${budget.train_seconds}", "num_threads=1"])
    train(cfg)
    from deepcurrents.checkpoint import load_checkpoint

    ckpt = load_checkpoint(tmp_path / "checkpoints" / "last.ckpt")  # weights_only: no clock object inside
    lr0 = cfg.optimizer.lr
    final_lr = ckpt["optimizer_states"][0]["param_groups"][0]["lr"]
    # the cosine's end, reached by time (to the last scheduler step before the stop: < 0.1 % of the span)
    assert final_lr == pytest.approx(0.1 * lr0, abs=1e-3 * lr0)
    assert ckpt["global_step"] > 10  # and by many steps, none of which was a step horizon


@pytest.mark.parametrize("override,key", [("budget.train_seconds=0", "budget.train_seconds"),
                                          ("budget.train_seconds=-5", "budget.train_seconds"),
                                          ("budget.train_seconds=abc", "budget.train_seconds"),
                                          ("budget.eval_at_seconds=[1,x]", "budget.eval_at_seconds"),
                                          ("budget.eval_at_seconds=[5,2]", "budget.eval_at_seconds")])
def test_the_clock_refuses_a_bad_budget_with_one_line(tmp_path, override, key):
    from conftest import run_script_in_process

    r = run_script_in_process("train.py", override, "logger=none", f"hydra.run.dir={tmp_path / 'run'}")
    assert r.returncode == 2 and key in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "run").exists(), r.stderr


def test_benchmark_configurations_compose_and_the_plot_draws(tmp_path, make_config):
    from deepcurrents.benchmark import time_to_quality as ttq

    assert ttq.case_overrides("hand0", ttq.config_overrides("hand0", "fast")) == ["data.index=0",
                                                                                  "exp=recon_hand_fast"]
    assert ttq.case_overrides("hand0", ttq.config_overrides("hand0", "paper_bf16"))[:1] == ["exp=recon_hand"]
    # a configuration naming its experiment in the older +exp= form replaces the case's experiment all the same
    assert ttq.case_overrides("hand0", ["+exp=recon_hand_fast"]) == ["data.index=0", "+exp=recon_hand_fast"]
    with pytest.raises(SystemExit, match="unknown configuration"):
        ttq.config_overrides("disk", "nope")
    for case in ttq.CASES:  # every named configuration composes for every case (no typo in a key)
        for name in [*ttq.CONFIGS, "fast"]:
            make_config(ttq.case_overrides(case, ttq.config_overrides(case, name)) + ttq.RUN_OVERRIDES)
    result = {"case": "disk", "machine": {"cpu": "test", "amx_bf16": False}, "threads_per_run": 1, "jobs": 1,
              "targets": ttq.TARGETS["disk"],
              "runs": [{"config": "a", "points": [{"train_seconds": 1, "step": 5, "mesh_area_rel_error": -0.1,
                                                   "mass_area_rel_error": 0.5, "mean_distance": 0.01},
                                                  {"train_seconds": 2, "step": 9, "mesh_area_rel_error": 0.01,
                                                   "mass_area_rel_error": 0.2, "mean_distance": 0.005}]}]}
    ttq.plot(result, tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 10_000
    from deepcurrents.benchmark.ttq_table import table

    text = table([result])
    assert "| a | -0.1 (1 s, 5) | 0.01 (2 s, 9) |" in text and "mesh_area_rel_error" in text


@pytest.mark.parametrize("steps,budget,ok", [(0, None, False), (-3, None, False), (-1, None, False), (-1, 10, True),
                                             (5, None, True)])
def test_max_steps_must_end_the_run(make_config, steps, budget, ok):
    from deepcurrents.validation import check_schedule_length

    cfg = make_config([f"trainer.max_steps={steps}"] + ([f"budget.train_seconds={budget}"] if budget else []))
    if ok:
        check_schedule_length(cfg)
    else:
        with pytest.raises(ConfigError, match="trainer.max_steps"):
            check_schedule_length(cfg)


class _FakeTrainer:
    global_step, world_size, is_global_zero, should_stop = 10, 1, True, False

    class strategy:
        root_device = torch.device("cpu")


def test_the_clock_resumes_from_its_saved_state(tmp_path):
    from deepcurrents.callbacks import TrainingClock

    clock = TrainingClock(str(tmp_path), train_seconds=50, eval_at_seconds=[10, 20, 30])
    clock.load_state_dict({"train_seconds": 25.0, "next": 2, "curve": [{"step": 3}, {"step": 6}], "stopped": False})
    trainer = _FakeTrainer()
    clock.on_train_start(trainer, None)
    assert 25.0 <= clock.training_seconds() < 26 and not trainer.should_stop
    assert clock.state_dict()["next"] == 2 and len(clock.state_dict()["curve"]) == 2
    done = TrainingClock(str(tmp_path), train_seconds=50)
    done.load_state_dict({"train_seconds": 50.2, "next": 0, "curve": [], "stopped": True})
    done.on_train_start(trainer, None)
    assert trainer.should_stop  # a run that used its budget does not train on when resumed


def test_one_evaluation_when_a_step_passes_several_times(tmp_path):
    from deepcurrents.callbacks import TrainingClock

    clock = TrainingClock(str(tmp_path), eval_at_seconds=[1, 2, 3])
    calls = []
    clock._evaluate = lambda trainer, module, folder: calls.append(folder)
    clock._offset = 2.5  # the first step ends past the first two times
    clock.on_train_start(_FakeTrainer(), None)
    clock.on_train_batch_end(_FakeTrainer(), None, None, None, 0)
    assert len(calls) == 1 and clock._next == 2


def test_a_missing_optimized_metric_fails_a_sweep_but_only_warns_in_a_plain_run(make_config):
    from deepcurrents.training import optimized_value

    cfg = make_config(["optimized_metric=chamfer_target_to_recon"])
    assert optimized_value(cfg, {"chamfer_target_to_recon": 0.5}) == 0.5
    assert optimized_value(cfg, {"other": 1.0}, in_sweep=False) is None
    with pytest.raises(ConfigError, match="optimized_metric"):
        optimized_value(cfg, {"other": 1.0}, in_sweep=True)


def test_metrics_json_is_strict_json():
    from deepcurrents.utils.atomic import strict_json_metrics

    out = strict_json_metrics({"a": 1.0, "b": float("nan"), "c": float("inf"), "d": 3})
    text = json.dumps(out, allow_nan=False)
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict constant {c}")) == {
        "a": 1.0, "b": None, "c": None, "d": 3, "nonfinite": ["b=nan", "c=inf"]}


def _folded_square():
    """grid_square folded along x = 0 (z = |x| / 2): 128 faces, 16 of them on the crease, all of one area."""
    import numpy as np
    from test_reconstruction import grid_square

    v, f = grid_square()
    v[:, 2] = 0.5 * np.abs(v[:, 0])
    return torch.tensor(v, dtype=torch.float32), torch.tensor(f)


def test_bend_sampler_puts_its_share_on_the_crease_and_keeps_the_area_mean():
    """Faces are drawn with q = (1 − β) a/A + β a·b / Σ a·b: on the folded square the 16 crease faces (the only
    ones with a bend) get (1 − β)·16/128 + β of the draws, and the weighted mean of any per-face g equals its area
    mean; a flat mesh is plain area sampling (weights 1)."""
    from deepcurrents.data.importance import BendSurfaceSampler

    v, f = _folded_square()
    sampler = BendSurfaceSampler(v, f, 0.5)
    crease = sampler.probabilities > sampler.probabilities.min() * 1.5
    assert int(crease.sum()) == 16
    face, w = sampler.faces(200_000, torch.Generator().manual_seed(0))
    share = float(crease[face].double().mean())
    expected = 0.5 * 16 / 128 + 0.5
    assert abs(share - expected) <= 4 * math.sqrt(expected * (1 - expected) / 200_000)
    g = torch.arange(len(f), dtype=torch.float64) ** 2  # any function of the face
    tri = v.double()[f]
    area = torch.linalg.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]).norm(dim=1)
    area = area / area.sum()
    vals = w * g[face]
    assert abs(float(vals.mean()) - float((area * g).sum())) <= 4 * float(vals.std()) / math.sqrt(len(vals))
    from test_reconstruction import grid_square

    vf, ff = grid_square()
    flat = BendSurfaceSampler(torch.tensor(vf, dtype=torch.float32), torch.tensor(ff), 0.5)
    torch.testing.assert_close(flat.face_weights, torch.ones(len(ff), dtype=torch.float64))
    for bad in (1.0, -0.2):
        with pytest.raises(ConfigError, match="^data.surface_bend_fraction="):
            BendSurfaceSampler(v, f, bad)


def test_the_surface_loss_reads_the_bend_weights():
    """With f ≡ 0 every hinge is δ, so the weighted surface term is δ · mean(w) exactly."""
    from test_reconstruction import target_of

    from deepcurrents.config.objective import PAPER_SURFACE_MARGIN
    from deepcurrents.data.reconstruction import ReconstructionStream
    from deepcurrents.objectives import ReconstructionObjective

    v, f = _folded_square()
    stream = ReconstructionStream(target_of(v.double().numpy(), f.numpy()), points_per_step=64,
                                  surface_points_per_step=500, seed=0, surface_bend_fraction=0.5)
    batch = stream.sample(torch.Generator().manual_seed(2))
    w = batch["surface_weights"]
    assert w.shape == (1, 500) and not torch.allclose(w, torch.ones_like(w))

    class ZeroField(torch.nn.Module):
        def forward(self, x, condition=None):
            return 0.0 * x.sum(-1)

    terms = ReconstructionObjective()(ZeroField(), batch)
    torch.testing.assert_close(terms["surface"], PAPER_SURFACE_MARGIN * w.mean(), rtol=1e-6, atol=0)
