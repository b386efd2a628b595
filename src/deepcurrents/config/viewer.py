"""The browser viewer's options (`python src/view.py key=value ...`): their defaults and bounds, written once."""

from __future__ import annotations

from dataclasses import dataclass

from deepcurrents.config.mesh import MIN_MESH_RESOLUTION
from deepcurrents.config.rules import TEXT, Count
from deepcurrents.config.settings import check_instance, setting

# TCP ports are 16-bit; 0 asks the system for any free one.
MAX_PORT = 65535
# The top of the page's resolution control: a finer grid answers an edit too slowly to be interactive.
MAX_FINE_RESOLUTION = 256
VIEW_RESOLUTION = Count(MIN_MESH_RESOLUTION, MAX_FINE_RESOLUTION)


@dataclass(frozen=True)
class ViewerSettings:
    """Where the viewer serves and how finely it meshes (each field: its default, its rule, what it does)."""

    host: str = setting("127.0.0.1", TEXT, "the address to serve on (0.0.0.0: every interface)")
    port: int = setting(8080, Count(0, MAX_PORT, "0: any free port"), "the port (the next free one if taken)")
    coarse: int = setting(48, VIEW_RESOLUTION, "the first answer to a change: a dense grid, fast")
    fine: int = setting(128, VIEW_RESOLUTION, "the answer that follows: adaptive, finer")

    def __post_init__(self):
        check_instance(self)
