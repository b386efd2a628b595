"""How a run is evaluated: each application's `eval:` settings, typed and written once (torch-free).

    ReconstructionEval   single-surface reconstructions and body parts: the mesh comparison's sample count, τ
    ShapeSpaceEval       shape spaces: which shapes are meshed, the held-out fits, code usage and sharpness

Minimal surfaces and the planar case have no settings of their own (their evaluation is the `mesh:` group's).
conf/train.yaml composes the chosen data option's defaults as `eval:` (the ConfigStore group `eval`,
`config.store`); validation checks a run's `eval:` with `check_fields`; the evaluators take the instance.
The shape indices are checked against the data when the run is built (`ShapeSpaceEval.checked`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from deepcurrents.choices import FIT_INITS
from deepcurrents.config.rules import FRACTION, POSITIVE, Choice, Count, Rule, as_list, is_int
from deepcurrents.config.settings import TypedSettings, setting
from deepcurrents.errors import ConfigError

PREFIX = "eval."
# Points sampled on each mesh: the sampling error of a mean distance is about std/√n, i.e. < 1% for 100k.
RECONSTRUCTION_SAMPLES = 100_000
# A shape space is evaluated on several meshes: fewer points each (sampling error still ~1 %).
SHAPE_SPACE_SAMPLES = 30_000
# F-score threshold (1% of the [-0.5, 0.5]³ target box).
DEFAULT_FSCORE_TAU = 0.01
# Adam on a 256-d code: the codes live at scale 0.1 (N(0, 0.1²) at initialisation), so steps of 1e-2.
DEFAULT_FIT_LR = 1e-2
DEFAULT_FIT_STEPS = 300
# With local codes, the share of a fit's steps that move the global code alone before both move: the identity
# is placed first, so the local codes refine a shape near the right one instead of carrying it.
DEFAULT_FIT_GLOBAL_SHARE = 0.5
# The prior-strength probe: Gaussian vertex noise of this std (box units; the prepared box is [-0.5, 0.5]³) on a
# held-out mesh, about a quarter of the distance between neighbouring fingers. A space that merely reconstructs
# reproduces it; one with a prior fits nearer the clean mesh.
DEFAULT_NOISE_SIGMA = 0.005
# Half-width r of the band counted as "on the mesh": the surface loss's offset ε (0.02) — a current whose jump
# is narrower than the surface loss's probe is as sharp as training asks it to be.
DEFAULT_SHARPNESS_RADIUS = 0.02
# Points of the band and of the rest of U: 2**15 each keeps the share's quadrature error below 1 % on the
# constructed sheets of tests/test_shape_space_measures.py and costs ~1 s per cell for the CPU preset network.
DEFAULT_SHARPNESS_SAMPLES = 2**15
# "all" in a list of shapes: every training mesh (train_shapes) or every held-out mesh (heldout_shapes).
ALL = "all"


class Shapes(Rule):
    """`all`, or a list of mesh indices (non-negative integers)."""

    allowed = f"{ALL} or a list of mesh indices (non-negative integers)"

    def ok(self, v) -> bool:
        items = as_list(v)
        return v == ALL or (items is not None and all(is_int(i) and i >= 0 for i in items))


class ShapePairs(Rule):
    """A list of pairs [a, b] of two different mesh indices."""

    allowed = "a list of pairs [a, b] of two different mesh indices"

    def ok(self, v) -> bool:
        items = as_list(v)
        pairs = [as_list(p) for p in items] if items is not None else None
        return pairs is not None and all(p is not None and len(p) == 2 and all(is_int(i) and i >= 0 for i in p)
                                         and p[0] != p[1] for p in pairs)


@dataclass(frozen=True)
class ReconstructionEval(TypedSettings):
    """A reconstruction against its target mesh (`evaluation.reconstruction`)."""

    prefix = PREFIX

    samples: int = setting(RECONSTRUCTION_SAMPLES, Count(1), "points per mesh for Chamfer / F-score / normal "
                                                              "consistency")
    fscore_tau: float = setting(DEFAULT_FSCORE_TAU, POSITIVE, "F-score threshold")

    def checked(self, datamodule) -> ReconstructionEval:
        """The settings for this data (nothing in them depends on it)."""
        return self


@dataclass(frozen=True)
class ShapeSpaceEval(TypedSettings):
    """A shape space at the end of training (`evaluation.shape_space`)."""

    prefix = PREFIX

    samples: int = setting(SHAPE_SPACE_SAMPLES, Count(1), "points per mesh for Chamfer / F-score")
    fscore_tau: float = setting(DEFAULT_FSCORE_TAU, POSITIVE, "F-score threshold")
    train_shapes: tuple | str = setting((0, 1), Shapes(), "training shapes meshed from their codes (all: every one)")
    heldout_shapes: tuple | str = setting((), Shapes(), "held-out meshes (>= data.num_shapes) fitted by code "
                                                        "optimisation, network frozen (all: every one)")
    fit_steps: int = setting(DEFAULT_FIT_STEPS, Count(1), "Adam steps of a held-out fit (fresh samples each step)")
    fit_lr: float = setting(DEFAULT_FIT_LR, POSITIVE, "the fit's learning rate (codes live at scale 0.1)")
    fit_init: str = setting("mean", Choice(FIT_INITS), "where a fitted code starts: the mean training code, or "
                                                       "the training code of lowest loss on the mesh")
    fit_starts: int = setting(1, Count(1), "starts of a held-out fit within its steps: the first by fit_init, then "
                                           "the best-fitting training codes; the best after a probe goes on")
    fit_global_share: float = setting(DEFAULT_FIT_GLOBAL_SHARE, FRACTION, "with local codes: the share of a "
                                      "fit's steps that move only the global code")
    noisy_fits: int = setting(0, Count(0, why="0: none"), "the first this many held-out meshes are fitted again "
                                                          "from noisy vertices and scored against the clean mesh")
    noise_sigma: float = setting(DEFAULT_NOISE_SIGMA, POSITIVE, "std of the noisy fits' vertex noise")
    code_usage_pairs: tuple = setting(((0, 1),), ShapePairs(), "pairs of training shapes: code usage and "
                                                                "interpolant sharpness")
    sharpness_samples: int = setting(DEFAULT_SHARPNESS_SAMPLES, Count(0, why="0 skips the sharpness measures"),
                                     "points of each sharpness estimate")
    sharpness_radius: float = setting(DEFAULT_SHARPNESS_RADIUS, POSITIVE, "|ω| mass within this distance of the "
                                                                          "mesh counts as on the sheet")

    def checked(self, datamodule) -> ShapeSpaceEval:
        """A copy with `all` expanded and every index checked against the data (`datamodule.num_shapes` training
        meshes of `len(datamodule.category)`, named `datamodule.category_name`): `ConfigError` naming the key."""
        n, total, name = int(datamodule.num_shapes), len(datamodule.category), datamodule.category_name
        train = tuple(range(n)) if self.train_shapes == ALL else tuple(int(i) for i in self.train_shapes)
        held = tuple(range(n, total)) if self.heldout_shapes == ALL else tuple(int(i) for i in self.heldout_shapes)
        bad = [i for i in train if not i < n]
        if bad:
            raise ConfigError(f"{PREFIX}train_shapes {bad} are not training shapes (0..{n - 1})")
        bad = [i for i in held if not n <= i < total]
        if bad:
            where = f"{n}..{total - 1}" if total > n else f"none: data.num_shapes={n} uses all {total}"
            raise ConfigError(f"{PREFIX}heldout_shapes {bad} are not held-out meshes of {name} ({where})")
        bad = [list(p) for p in self.code_usage_pairs if not all(i < n for i in p)]
        if bad:
            raise ConfigError(f"{PREFIX}code_usage_pairs {bad}: each pair must be two different training shapes "
                              f"(0..{n - 1})")
        if self.noisy_fits > len(held):
            raise ConfigError(f"{PREFIX}noisy_fits={self.noisy_fits}: more than the {len(held)} held-out meshes of "
                              f"{PREFIX}heldout_shapes")
        starts = n + (self.fit_init == "mean")
        if self.fit_starts > starts:
            raise ConfigError(f"{PREFIX}fit_starts={self.fit_starts}: at most {starts} with {n} training codes and "
                              f"{PREFIX}fit_init={self.fit_init}")
        return replace(self, train_shapes=train, heldout_shapes=held)

    @property
    def fit_kw(self) -> dict:
        """The held-out fit's settings as `code_fitting.fit_code`'s keyword arguments."""
        return {"steps": self.fit_steps, "lr": self.fit_lr, "init": self.fit_init, "starts": self.fit_starts,
                "global_share": self.fit_global_share}


# The `eval:` settings of each data option (conf/data/<option>.yaml) that has any.
EVAL_OF_DATA = {"reconstruction": ReconstructionEval, "body_part": ReconstructionEval,
                "shape_space": ShapeSpaceEval}

# Keys that left `data:` for `eval:`: a saved config naming an old key is read as the new one
# (`checkpoint.upgraded_config`); an override naming one is refused, naming the new key (`cli.precheck_overrides`).
MOVED_KEYS = {"data.eval_samples": "eval.samples", "data.fscore_tau": "eval.fscore_tau",
              "data.eval_shapes": "eval.train_shapes", "data.heldout_shapes": "eval.heldout_shapes",
              "data.fit_steps": "eval.fit_steps", "data.fit_lr": "eval.fit_lr", "data.fit_init": "eval.fit_init",
              "data.code_usage_pairs": "eval.code_usage_pairs", "data.sharpness_samples": "eval.sharpness_samples",
              "data.sharpness_radius": "eval.sharpness_radius"}
