"""Explore a checkpoint in the browser: `python src/view.py ckpt=path/to/last.ckpt` (or `make view CKPT=...`).

Starts a local web viewer (viser) and prints its address; open it in a browser. Shown for every checkpoint: the
extracted surface, the boundary loops (coloured blue → red along their direction, with arrows), the parts of
the level set that pruning (|ω| < δ) and trimming (outside Γ) removed, a slice plane of |ω| or f, the target
mesh where the run has one, the run's metrics, and a button that saves the shown mesh (.ply) and a screenshot
(.png) into <run>/view/. For shape spaces also: shapes A and B (training shapes, or the run's held-out meshes,
whose codes are fitted on first use), the code blend and the boundary blend (the axes of Figure 5), and per-loop
edits (scale, rotation, translation, draggable control points) that the boundary encoder reads. Each change
meshes at the coarse resolution first, then at the fine one, on a background thread.

Options (key=value): ckpt (required), host (127.0.0.1; 0.0.0.0 serves other machines), port (8080; the next
free one if it is taken, 0: any free port), coarse (48), fine (128: the first value of the page's resolution
control), out (<run>/view: where saves go). Stop with Ctrl-C.
"""

import sys

from deepcurrents.cli import parse_key_values, run_script
from deepcurrents.config.rules import TEXT
from deepcurrents.config.settings import argument_rules
from deepcurrents.config.viewer import ViewerSettings

KEYS = {"ckpt": TEXT, "out": TEXT, **argument_rules(ViewerSettings)}
USAGE = "python src/view.py ckpt=path/to/last.ckpt [port=8080] [host=127.0.0.1] [coarse=48] [fine=128]"


def view(argv: list[str]) -> None:
    import time

    from deepcurrents.checkpoint import check_checkpoint_file

    args = parse_key_values(argv, KEYS, ("ckpt",), USAGE)
    check_checkpoint_file(args["ckpt"])  # before the imports of torch and the viewer
    from deepcurrents.viewer.app import Viewer
    from deepcurrents.viewer.views import open_view

    v = open_view(args["ckpt"])
    s = ViewerSettings(**{k: args[k] for k in argument_rules(ViewerSettings) if k in args})
    host, port = s.host, s.port
    viewer = Viewer(v, host, port, s.coarse, s.fine, args.get("out"))
    moved = f" (port {port} was in use)" if port and viewer.port != port else ""
    shown = "localhost" if host in ("127.0.0.1", "0.0.0.0") else host
    print(f"viewer: {v.kind} {v.name} at http://{shown}:{viewer.port}{moved} — open it in a browser; Ctrl-C stops",
          flush=True)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        print("viewer: stopped", flush=True)
    finally:
        viewer.close()


if __name__ == "__main__":
    run_script(view, sys.argv[1:], __doc__)
