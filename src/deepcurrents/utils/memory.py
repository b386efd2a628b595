"""Fail early, with the estimate, when a request would not fit in memory (instead of being OOM-killed)."""

from __future__ import annotations

from deepcurrents.errors import DeepCurrentsError

# Leave this share of the available memory to everything else (the model, the OS, other jobs).
MEMORY_HEADROOM = 0.5


class OutOfMemoryEstimate(DeepCurrentsError, MemoryError):
    """A configured size needs more memory than the machine has available."""


def available_memory_bytes() -> int | None:
    """MemAvailable from /proc/meminfo (Linux), or None where unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def require_memory(nbytes: int, what: str, hint: str) -> None:
    """Raise `OutOfMemoryEstimate` if `nbytes` exceeds the usable share of available memory."""
    avail = available_memory_bytes()
    if avail is not None and nbytes > MEMORY_HEADROOM * avail:
        raise OutOfMemoryEstimate(f"{what} needs about {nbytes / 2**30:.1f} GiB but only "
                                  f"{avail / 2**30:.1f} GiB is available ({MEMORY_HEADROOM:.0%} usable); {hint}")


# Marching cubes holds the float32 grid plus work arrays of about the same size (measured: ≈ 4 grids).
_GRID_COPIES = 4


def estimate_grid_bytes(resolution: int) -> int:
    """Peak memory of meshing at a resolution: the float32 f grid and marching-cubes work arrays."""
    return _GRID_COPIES * 4 * resolution**3


# fp32 values kept per network unit per point by one training step, from measured peaks (bench_results/README.md):
# a current-loss point (f and ∇f, then the backward) 5.8 (explicit ∇f) and 10.9 (autograd) copies on §5.1, 3.5–5.5
# on §5.3; a surface-loss evaluation is first order (f only), about a quarter of that.
CURRENT_POINT_COPIES = 11
SURFACE_EVAL_COPIES = 3


def points_per_training_step(data_cfg) -> tuple[int, int]:
    """(current-loss points, surface-loss evaluations) per step implied by a data config: uniform samples, and two
    offset evaluations per surface sample (eq. 24); times the meshes per batch for shape spaces."""
    get = data_cfg.get  # a DictConfig or a dict
    if get("points_per_shape") is not None:
        shapes = int(get("shapes_per_batch") or 1)
        return shapes * int(get("points_per_shape")), 2 * shapes * int(get("surface_points_per_shape") or 0)
    return int(get("points_per_step") or 0), 2 * int(get("surface_points_per_step") or 0)


def training_step_bytes(points: tuple[int, int], field) -> int:
    """Estimated peak bytes of one training step of `field` (see CURRENT_POINT_COPIES). Units per point: the first
    linear layer's input (the encoding and any code) and every linear layer's output."""
    from torch import nn

    linears = [m for m in field.modules() if isinstance(m, nn.Linear)]
    if not linears:
        return 0
    units = linears[0].in_features + sum(m.out_features for m in linears)
    current, surface = points
    return (current * CURRENT_POINT_COPIES + surface * SURFACE_EVAL_COPIES) * units * 4
