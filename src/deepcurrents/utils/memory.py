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
