"""How a current is meshed and measured for evaluation: `MeshSettings`, the `mesh:` group of every run.

Its defaults and bounds are written here once: the ConfigStore composes them into `mesh:` (`config.store`),
validation checks a run's `mesh:` against them, `src/evaluate.py` parses its key=value options with the same
rules, and `meshing.extract_surface` takes its keyword defaults from `DEFAULT_MESH`.
"""

from __future__ import annotations

from dataclasses import dataclass

from deepcurrents.config.rules import NON_NEGATIVE, SWITCH, Choice, Count, Number
from deepcurrents.config.settings import TypedSettings, setting

# The paper's pruning threshold δ on |ω| (§5.2).
PAPER_PRUNE_DELTA = 5e-3
# Marching-cubes cells per axis over the meshing box: the paper's figures are meshed at 128³.
DEFAULT_RESOLUTION = 128
# A marching-cubes grid coarser than this resolves no surface of the method's scenes (U's width / 8 = 0.25).
MIN_MESH_RESOLUTION = 8
# Quasi-random samples for E|ω| in the mass-derived area: 2**18 Sobol points give a relative quadrature
# error far below the 0.5% quality margins (4096, a training batch, gives about 2-5%).
DEFAULT_MASS_SAMPLES = 2**18
# 64 times the default is the most that can still matter, and bounds the estimate's time.
MAX_MASS_SAMPLES = 2**24
# Where f is averaged for the level s of the extracted level set: "boundary" = over Γ (the paper, §5.2);
# "surface" = over area samples of the target mesh, where there is one (reconstructions, shape-space shapes):
# the level set then passes through the data on average instead of through the curve (a departure, docs/results.md).
LEVEL_RULES = ("boundary", "surface")
PREFIX = "mesh."


@dataclass(frozen=True)
class MeshSettings(TypedSettings):
    """The meshing of an evaluation (each field: its default, its rule, what it does)."""

    prefix = PREFIX

    resolution: int = setting(DEFAULT_RESOLUTION, Count(MIN_MESH_RESOLUTION), "marching-cubes grid per axis")
    prune_delta: float = setting(PAPER_PRUNE_DELTA, NON_NEGATIVE, "δ: drop vertices with |ω| < δ (paper §5.2)")
    prune_relative: float = setting(0.0, Number(low=0, below=1, why="0: the paper's absolute δ alone"),
                                    "ρ: also drop each piece of the level set whose median |ω| < ρ × the whole's "
                                    "(reconstructions only)")
    trim_outside_boundary: bool = setting(True, SWITCH, "also drop the level set's rim outside Γ (off: the "
                                                        "paper's rule only)")
    mass_samples: int = setting(DEFAULT_MASS_SAMPLES, Count(0, MAX_MASS_SAMPLES, "0 skips the mass estimate"),
                                "Sobol samples for the mass-derived area")
    adaptive: bool = setting(False, SWITCH, "full resolution only near the level set (256³ for about the cost "
                                            "of a dense 128³)")
    level: str = setting("boundary", Choice(LEVEL_RULES), "where f is averaged for the level s: over Γ "
                                                          "(paper) or over the target's area samples")
    level_blend_radius: float = setting(0.0, NON_NEGATIVE, "σ > 0: near Γ the level follows f along Γ, blended "
                                                           "into s as exp(−d²/2σ²) of the distance d to Γ (0: "
                                                           "one level s, the paper's)")


# The paper's meshing (frozen: one shared default).
DEFAULT_MESH = MeshSettings()

