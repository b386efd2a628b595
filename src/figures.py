"""The paper's figures from this project's own runs, one command each:

    python src/figures.py fig1            # the planar case: a current between two points, two metrics
    python src/figures.py fig3            # minimal surfaces: trefoil, Hopf link, Borromean rings (+ volume renders)
    python src/figures.py fig4            # reconstructions beside their targets
    python src/figures.py fig5            # interpolation grid of a hand shape space
    python src/figures.py fig6            # the §5.4 ablation row
    python src/figures.py all             # every one (make figures)

Options (key=value): preset=cpu|paper|tiny (cpu: shortened runs that fit a 2-core machine; paper: the published
experiments; tiny: a smoke test of the pipeline), out=docs/figures, runs=outputs/figures, threads=N (torch threads of each run, e.g. 1 when
another job shares a small machine). The runs a figure needs are trained into
<runs>/<preset>/<name>/ first (a finished run is reused, a killed one resumed); then <out>/<figure>.png.
"""

import sys
import time
from pathlib import Path

from deepcurrents.cli import parse_key_values, run_script

REPO = Path(__file__).resolve().parents[1]
FIGURES = ("fig1", "fig3", "fig4", "fig5", "fig6")
USAGE = ("python src/figures.py fig1|fig3|fig4|fig5|fig6|all [preset=cpu|paper|tiny] [out=docs/figures] "
         "[runs=outputs/figures] [threads=N]")


def main(argv: list[str]) -> list[Path]:
    from deepcurrents.errors import ConfigError

    if not argv or "=" in argv[0]:
        raise ConfigError(f"which figure? usage: {USAGE}")
    which, opts = argv[0], parse_key_values(argv[1:], ("preset", "out", "runs", "threads"), (), USAGE)
    figures = FIGURES if which == "all" else (which,)
    if any(f not in FIGURES for f in figures):
        raise ConfigError(f"unknown figure {which!r}; usage: {USAGE}")
    from deepcurrents.figures.paper import make_figure  # matplotlib and torch: once the arguments are valid

    out, runs = Path(opts.get("out", REPO / "docs" / "figures")), Path(opts.get("runs", REPO / "outputs" / "figures"))
    written = []
    for fig in figures:
        t0 = time.time()
        extra = (f"num_threads={int(opts['threads'])}",) if opts.get("threads") else ()
        path = make_figure(fig, out, runs, REPO, opts.get("preset", "cpu"), extra)
        print(f"{fig}: {path} ({time.time() - t0:.0f} s)", flush=True)
        written.append(path)
    return written


if __name__ == "__main__":
    run_script(main, sys.argv[1:], __doc__)
