"""Latency of the browser viewer: boundary-blend slider change → coarse surface on screen → fine surface.

`python src/bench.py --viewer-latency ckpt=<shape-space run>/checkpoints/last.ckpt [presses=6 coarse=48 fine=128]`

Runs `src/view.py` on the checkpoint, opens it in headless Chromium (software WebGL), and presses the right
arrow key on the boundary-blend slider `presses` times (one slider step each: a new Γ every time), waiting after
each press for the page to show the new coarse mesh and then the fine one. "On screen" is when the page's status
line names that mesh: the server sends the mesh, then the status line, down the same websocket, so the status
appears after the mesh has reached the page (drawn at its next frame). Also recorded per press, from the
server's own events: key press → the server's request (the websocket and the callback), and the meshing
seconds of each stage. Writes bench_results/viewer_latency_<stamp>.json and prints medians.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from deepcurrents.benchmark.common import RESULTS_DIR, machine, write_result
from deepcurrents.cli import parse_key_values
from deepcurrents.config.rules import TEXT, Count
from deepcurrents.config.settings import argument_rules
from deepcurrents.config.viewer import ViewerSettings

KEYS = {"ckpt": TEXT, "presses": Count(1), **argument_rules(ViewerSettings, "coarse", "fine"), "out": TEXT}
USAGE = "python src/bench.py --viewer-latency ckpt=path/to/last.ckpt [presses=6] [coarse=48] [fine=128]"


def _wait_status(page, *texts: str, timeout_ms: float = 120_000) -> float:
    """The time at which the page first shows one of `texts` (checked every animation frame)."""
    page.wait_for_function("ts => ts.some(t => document.body.innerText.includes(t))", arg=list(texts),
                           timeout=timeout_ms, polling="raf")
    return time.time()


def measure(argv: list[str]) -> dict:
    from playwright.sync_api import sync_playwright

    from deepcurrents.viewer.browser import ViewerProcess, chromium_path, open_page, slider

    args = parse_key_values(argv, KEYS, ("ckpt",), USAGE)
    if chromium_path() is None:
        raise SystemExit("viewer latency: no chromium (make install-browser)")
    coarse, fine = args.get("coarse", ViewerSettings.coarse), args.get("fine", ViewerSettings.fine)
    presses = args.get("presses", 6)
    rows = []
    with ViewerProcess(args["ckpt"], f"coarse={coarse}", f"fine={fine}") as viewer, sync_playwright() as pw:
        first = viewer.wait_for(lambda e: e["event"] == "mesh" and e["stage"] == "fine", timeout=300)
        browser, page, errors = open_page(pw, viewer.url)
        try:
            count = first["count"]
            _wait_status(page, f"mesh #{count} ")
            thumb = slider(page, "Boundary blend")
            for i in range(presses):
                thumb.focus()
                t0 = time.time()
                page.keyboard.press("ArrowRight")
                # (a coarse status replaced by the fine one within a frame counts at the fine one's time)
                t_coarse = _wait_status(page, f"mesh #{count + 1} (coarse", f"mesh #{count + 2} (fine")
                t_fine = _wait_status(page, f"mesh #{count + 2} (fine")
                count += 2
                req = viewer.wait_for(lambda e: e["event"] == "request", timeout=10)
                mc = viewer.wait_for(lambda e: e["event"] == "mesh" and e["stage"] == "coarse", timeout=10)
                mf = viewer.wait_for(lambda e: e["event"] == "mesh" and e["stage"] == "fine", timeout=10)
                rows.append({"press": i + 1, "boundary_t": float(thumb.get_attribute("aria-valuenow")),
                             "to_request_s": req["time"] - t0, "to_coarse_on_screen_s": t_coarse - t0,
                             "to_fine_on_screen_s": t_fine - t0, "coarse_meshing_s": mc["seconds"],
                             "fine_meshing_s": mf["seconds"], "coarse_faces": mc["faces"], "fine_faces": mf["faces"]})
                print(f"  press {i + 1}: coarse on screen {t_coarse - t0:.2f} s, fine {t_fine - t0:.2f} s "
                      f"(meshing {mc['seconds']:.2f} + {mf['seconds']:.2f} s)", flush=True)
        finally:
            browser.close()
    med = {k: statistics.median(r[k] for r in rows) for k in rows[0] if k.endswith("_s")}
    result = {"benchmark": "viewer_latency", "ckpt": str(args["ckpt"]), "coarse": coarse, "fine": fine,
              "fine_adaptive": True, "presses": rows, "median": med, "console_errors": errors, **machine(),
              "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    out = Path(args.get("out") or RESULTS_DIR / f"viewer_latency_{time.strftime('%Y%m%d_%H%M%S')}.json")
    write_result(out, result, indent=1)
    print(f"viewer latency on {result['cpu']} ({result['cores']} cores), coarse {coarse}³ / fine {fine}³ adaptive, "
          f"median of {len(rows)} presses: coarse on screen {med['to_coarse_on_screen_s']:.2f} s, fine "
          f"{med['to_fine_on_screen_s']:.2f} s (press → server {med['to_request_s'] * 1000:.0f} ms) -> {out}")
    return result


def main(argv: list[str] | None = None) -> None:
    from deepcurrents.cli import run_script

    run_script(measure, sys.argv[1:] if argv is None else argv, __doc__)


if __name__ == "__main__":
    main()
