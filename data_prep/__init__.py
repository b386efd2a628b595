"""Data stage: turn a source of same-topology human meshes (Anny, FAUST, or any folder of meshes with
per-face labels) into prepared body-part categories with boundary loops and harmonic skinning weights.

Run it as ``python -m data_prep`` from the repository root (Hydra config in ``conf/prep/``).
"""

from data_prep.errors import DataPrepError

__all__ = ["DataPrepError"]
