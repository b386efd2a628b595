"""Collect the metrics of every run of a multirun (or of any run folders) into one CSV and Markdown table.

    python src/collect_results.py multirun/recon_ablation/<time>
    python src/collect_results.py multirun/optuna_recon/<time> --metrics chamfer_symmetric,fscore@0.01 \
        --plot chamfer_symmetric --x model.encoding.sigma
    python src/collect_results.py outputs/recon_hand outputs/recon_head --out results/recon
    python src/collect_results.py multirun/recon_table1/<time> --group-by data.category   # Table 1 per category

Writes <out>.csv (every override and metric of every run), <out>.md (the overrides that vary, the chosen
metrics), with --plot/--x <out>_<metric>_vs_<param>.png, and with --group-by PARAM <out>_by_<PARAM, dots as _>.csv/.md
(per value of PARAM: runs, mean ± std [min, max] of each metric), with --pictures <out>_pictures.png (every
run's surface/comparison.png, titled by what varies). <out> defaults to <first folder>/results.
Failed and unfinished runs are rows too, with their status and error.
"""

import argparse
import sys
from pathlib import Path

from deepcurrents.cli import run_reporting_errors


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


def main(argv: list[str]) -> list[dict]:
    from deepcurrents.errors import ConfigError
    from deepcurrents.results import (
        check_request,
        collect,
        picture_sheet,
        plot_metric,
        write_group_table,
        write_tables,
    )

    class OneLineParser(argparse.ArgumentParser):
        def error(self, message):  # the project's one-line refusal, not argparse's usage block
            raise ConfigError(f"{message}; usage: {' '.join(self.format_usage().split()[1:])}")

    ap = OneLineParser(prog="python src/collect_results.py", description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", help="multirun folders or run folders")
    ap.add_argument("--out", help="output path stem (default: <first folder>/results)")
    ap.add_argument("--metrics", help="comma-separated metrics for the Markdown table (default: all)")
    ap.add_argument("--plot", metavar="METRIC", help="plot this metric ...")
    ap.add_argument("--x", metavar="PARAM", help="... against this override (e.g. model.encoding.sigma)")
    ap.add_argument("--group-by", metavar="PARAM", help="also a table per value of this override (e.g. data.category)")
    ap.add_argument("--pictures", action="store_true", help="also <out>_pictures.png: every run's comparison.png")
    args = ap.parse_args(argv)
    if bool(args.plot) != bool(args.x):
        raise ConfigError("--plot METRIC and --x PARAM go together")
    rows = collect(args.folders)
    if not rows:
        raise ConfigError(f"no run folders (with a config.yaml) under {', '.join(args.folders)}")
    stem = Path(args.out) if args.out else Path(args.folders[0]) / "results"
    metrics = [m for m in (args.metrics or "").split(",") if m]
    check_request(rows, metrics or None, (args.plot, args.x) if args.plot else None, args.group_by)
    csv_path, md_path = write_tables(rows, stem, metrics or None)
    print(md_path.read_text())
    written = [csv_path, md_path]
    if args.plot:
        written.append(plot_metric(rows, args.plot, args.x,
                                   stem.with_name(f"{stem.name}_{_safe(args.plot)}_vs_{_safe(args.x)}.png")))
    if args.group_by:
        written.extend(write_group_table(rows, args.group_by, stem, metrics or None))
        print(written[-1].read_text())
    if args.pictures:
        written.append(picture_sheet(rows, stem.with_name(f"{stem.name}_pictures.png")))
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "failed", "unfinished")}
    print(f"{len(rows)} runs ({', '.join(f'{n} {s}' for s, n in counts.items() if n)}); wrote "
          + ", ".join(map(str, written)))
    return rows


if __name__ == "__main__":
    run_reporting_errors(main, sys.argv[1:])
