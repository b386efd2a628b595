"""The published experiments of other categories: each is one application's experiment over another prepared
category, so it is one row here, not a file (`exp=heads` composes `exp=shape_space` with data.category=heads).

A row: experiment name → (the experiment it overrides, the category, the task name of its output folder). The
loop count comes from the prepared category itself (conf/data/shape_space.yaml: `${loops_of:...}`).
"""

from __future__ import annotations

from pathlib import Path

CATEGORY_EXPERIMENTS: dict[str, tuple[str, str, str]] = {
    # §5.3 as published
    "heads": ("shape_space", "heads", "shape_space_heads"),
    "feet": ("shape_space", "feet", "shape_space_feet"),
    "torsos": ("shape_space", "torsos", "shape_space_torsos"),
    # the CPU-sized shape spaces
    "heads_cpu": ("hands_cpu", "heads", "shape_space_heads_cpu"),
    "feet_cpu": ("hands_cpu", "feet", "shape_space_feet_cpu"),
    "torsos_cpu": ("hands_cpu", "torsos", "shape_space_torsos_cpu"),
    "heads_fast": ("shape_space_fast", "heads", "shape_space_heads_fast"),
    "feet_fast": ("shape_space_fast", "feet", "shape_space_feet_fast"),
    "torsos_fast": ("shape_space_fast", "torsos", "shape_space_torsos_fast"),
    # Table 1 (§5.2) as published, and its CPU preset
    "recon_head": ("recon_hand", "heads", "recon_head"),
    "recon_foot": ("recon_hand", "feet", "recon_foot"),
    "recon_torso": ("recon_hand", "torsos", "recon_torso"),
    "recon_head_fast": ("recon_hand_fast", "heads", "recon_head_fast"),
    "recon_foot_fast": ("recon_hand_fast", "feet", "recon_foot_fast"),
    "recon_torso_fast": ("recon_hand_fast", "torsos", "recon_torso_fast"),
}


def experiment_node(parent: str, category: str, task_name: str) -> dict:
    """The `exp` config of one row: the parent experiment, then this category and task name over it."""
    return {"defaults": [parent, "_self_"], "task_name": task_name, "data": {"category": category}}


def experiment_names(conf_dir) -> list[str]:
    """Every name `exp=` takes: the files of <conf_dir>/exp and the rows above."""
    return sorted({p.stem for p in (Path(conf_dir) / "exp").glob("*.yaml")} | set(CATEGORY_EXPERIMENTS))
