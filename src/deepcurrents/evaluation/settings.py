"""How a current is meshed and measured for evaluation: one `MeshSettings`, read from the run's `mesh:` config."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

from deepcurrents.errors import ConfigError
from deepcurrents.meshing import PAPER_PRUNE_DELTA
from deepcurrents.validation import LEVEL_RULES

# Marching-cubes cells per axis over the meshing box: the paper's figures are meshed at 128³.
DEFAULT_RESOLUTION = 128
# Quasi-random samples for E|ω| in the mass-derived area: 2**18 Sobol points give a relative quadrature
# error far below the 0.5% quality margins (4096, a training batch, gives about 2-5%).
DEFAULT_MASS_SAMPLES = 2**18


@dataclass(frozen=True)
class MeshSettings:
    """The meshing of an evaluation (conf/train.yaml's `mesh:` group).

    resolution: marching-cubes grid per axis; prune_delta: δ, vertices with |ω| < δ dropped (paper §5.2);
    trim_outside_boundary: also drop the level set's rim outside Γ; mass_samples: Sobol samples of the
    mass-derived area (0 skips it; reconstructions measure area on the mesh); adaptive: full resolution only
    near the level set; level: where f is averaged for the level s (`LEVEL_RULES`); prune_relative: ρ, also drop
    each piece of the level set whose median |ω| is below ρ × the whole's (reconstructions only; 0: δ alone).
    """

    resolution: int = DEFAULT_RESOLUTION
    prune_delta: float = PAPER_PRUNE_DELTA
    trim_outside_boundary: bool = True
    mass_samples: int = DEFAULT_MASS_SAMPLES
    adaptive: bool = False
    level: str = "boundary"
    prune_relative: float = 0.0

    def __post_init__(self):
        if self.level not in LEVEL_RULES:
            raise ConfigError(f"mesh.level={self.level!r}: must be one of {', '.join(LEVEL_RULES)}")

    @classmethod
    def from_config(cls, mesh=None, **overrides) -> MeshSettings:
        """From a `mesh:` mapping (missing keys: the defaults above), then `overrides` (None values ignored)."""
        known = {f for f in cls.__dataclass_fields__}
        given = {**dict(mesh or {}), **{k: v for k, v in overrides.items() if v is not None}}
        unknown = sorted(set(given) - known)
        if unknown:
            raise ConfigError(f"unknown mesh setting(s) {unknown}; known: {sorted(known)}")
        return cls(**given)

    def with_(self, **changes) -> MeshSettings:
        """A copy with `changes` (None values ignored)."""
        return replace(self, **{k: v for k, v in changes.items() if v is not None})

    def as_dict(self) -> dict:
        return asdict(self)


# The paper's meshing (frozen: one shared default).
DEFAULT_MESH = MeshSettings()
