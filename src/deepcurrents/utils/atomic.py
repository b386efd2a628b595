"""Results written whole or not at all: every output file goes to a hidden partial file, then is renamed.

A crash, SIGKILL or full disk while writing leaves at most a hidden `.<name>.<random>.partial<suffix>` file beside
the result, never a truncated `metrics.json`, mesh or picture that looks finished (the partial file is synced,
then renamed: atomic on POSIX). Each write has its own partial file, so processes writing the same result (DDP
ranks) do not trip over each other; the last rename wins. The partial file keeps the result's suffix, so writers
that pick a format from it (trimesh, matplotlib, numpy) still work.

Within a folder, files are complete one by one; the evaluations write `metrics.json` last, so its presence marks
a finished evaluation.
"""

from __future__ import annotations

import json
import os
from contextlib import contextmanager
from pathlib import Path


def partial_path(path: Path) -> Path:
    """A new hidden file for `path` to be written to before it is renamed into place (same folder, same suffix)."""
    import tempfile

    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".partial{path.suffix}")
    os.close(fd)
    return Path(name)


@contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path to write; on success it replaces `path`, on any error it is removed.

        with atomic_path(out / "mesh.ply") as tmp:
            mesh.export(tmp)
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = partial_path(path)
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomic(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json_atomic(path: str | Path, payload) -> None:
    """Strict JSON (NaN / inf refused: use `strict_json_metrics` first) written atomically."""
    write_text_atomic(path, json.dumps(payload, indent=2, allow_nan=False) + "\n")


def save_figure_atomic(fig, path: str | Path, **kwargs) -> None:
    """matplotlib `fig.savefig(path)` through a partial file."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **kwargs)


def export_mesh_atomic(mesh, path: str | Path) -> None:
    """trimesh `mesh.export(path)` through a partial file."""
    with atomic_path(path) as tmp:
        mesh.export(tmp)


def strict_json(value, where: str = ""):
    """(value with every non-finite float replaced by None, the keys where that happened): what strict JSON
    readers (`json.loads(..., parse_constant=refuse)`) accept. Recurses into dicts, lists and tuples."""
    import math

    if isinstance(value, float) and not math.isfinite(value):
        return None, [f"{where}={value}"]
    if isinstance(value, dict):
        out, bad = {}, []
        for k, v in value.items():
            out[k], b = strict_json(v, f"{where}.{k}" if where else str(k))
            bad += b
        return out, bad
    if isinstance(value, (list, tuple)):
        pairs = [strict_json(v, f"{where}[{i}]") for i, v in enumerate(value)]
        return [p[0] for p in pairs], [b for p in pairs for b in p[1]]
    return value, []


def strict_json_metrics(metrics: dict) -> dict:
    """Metrics as strict JSON values: a non-finite number becomes null and is named under "nonfinite"."""
    out, bad = strict_json(metrics)
    if bad:
        out["nonfinite"] = bad
    return out


def write_metrics_json(path: str | Path, metrics: dict) -> None:
    """`strict_json_metrics(metrics)` written atomically."""
    write_json_atomic(path, strict_json_metrics(metrics))
