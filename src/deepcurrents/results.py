"""Collect the results of many runs (a Hydra multirun, or any run folders) into one table and plot.

A run folder is one that holds a `config.yaml` written by `deepcurrents.training.train` (every run does).
Per run this reads:
- `.hydra/overrides.yaml`: the command-line overrides (a sweep's parameters), parsed into `key=value`;
- `metrics.json`: the final metrics (training losses and the surface metrics), present once it finished;
- `error.txt`: the one-line error of a job that failed inside a multirun (`deepcurrents.cli`).
A run with neither metrics nor an error is reported as `unfinished` (killed, or still running): every run
found is a row, none is dropped silently.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from deepcurrents.errors import ConfigError
from deepcurrents.utils.atomic import atomic_path, write_text_atomic

# Status of a run folder.
OK, FAILED, UNFINISHED = "ok", "failed", "unfinished"


def find_runs(paths: list[str | Path]) -> list[Path]:
    """Run folders at or below each path (sorted; multirun job folders in job-number order)."""
    runs: list[Path] = []
    for p in map(Path, paths):
        if not p.exists():
            raise ConfigError(f"{p}: no such folder")
        found = [p] if (p / "config.yaml").is_file() else [c.parent for c in p.rglob("config.yaml")
                                                             if c.parent.name != ".hydra"]
        runs += sorted(found, key=_run_sort_key)
    return list(dict.fromkeys(runs))


def _run_sort_key(p: Path):
    return (str(p.parent), int(p.name) if p.name.isdigit() else math.inf, p.name)


def override_lines(run: Path) -> list[str]:
    """The run's command-line overrides as Hydra saved them (`.hydra/overrides.yaml`), e.g. ["exp=a", "seed=1"]."""
    import yaml

    f = run / ".hydra" / "overrides.yaml"
    return [str(o) for o in (yaml.safe_load(f.read_text()) or [])] if f.is_file() else []


def overrides_of(run: Path) -> dict[str, str]:
    """The run's command-line overrides as {key: value} (leading + / ~ kept off the key)."""
    out: dict[str, str] = {}
    for line in override_lines(run):
        key, _, value = line.partition("=")
        out[key.lstrip("+~")] = value
    return out


def read_run(run: Path) -> dict:
    """One row: {run, status, error, params: {...}, metrics: {...}}."""
    metrics_file, error_file = run / "metrics.json", run / "error.txt"
    row = {"run": str(run), "params": overrides_of(run), "metrics": {}, "error": ""}
    failed_since = error_file.is_file() and (not metrics_file.is_file()
                                             or error_file.stat().st_mtime >= metrics_file.stat().st_mtime)
    if failed_since:  # a later attempt in the folder (a refused resume, a failed re-run) failed
        row["status"], row["error"] = FAILED, error_file.read_text().strip()
    elif metrics_file.is_file():
        try:
            row["metrics"] = {k: float("nan") if v is None else v  # null: a non-finite value (strict JSON)
                              for k, v in json.loads(metrics_file.read_text()).items()
                              if v is None or isinstance(v, (int, float))}
            row["status"] = OK
        except json.JSONDecodeError as e:
            row["status"], row["error"] = FAILED, f"unreadable metrics.json ({e})"
    else:
        row["status"] = UNFINISHED
    return row


def collect(paths: list[str | Path]) -> list[dict]:
    """Rows of every run found under the paths (see `read_run`)."""
    return [read_run(r) for r in find_runs(paths)]


def varying_params(rows: list[dict]) -> list[str]:
    """Override keys whose value differs between runs (or that only some runs set), in first-seen order."""
    keys = list(dict.fromkeys(k for r in rows for k in r["params"]))
    return [k for k in keys if len({r["params"].get(k) for r in rows}) > 1 or len(rows) == 1]


def metric_names(rows: list[dict], wanted: list[str] | None = None) -> list[str]:
    """The metrics to tabulate: `wanted` (checked to exist), else every metric any run reported."""
    have = list(dict.fromkeys(k for r in rows for k in r["metrics"]))
    if not wanted:
        return have
    missing = [m for m in wanted if m not in have]
    if missing:
        raise ConfigError(f"no run reported {', '.join(missing)}; reported metrics: {', '.join(have) or 'none'}")
    return wanted


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.5g}"
    return str(v).replace("|", "\\|")


def write_tables(rows: list[dict], out_stem: Path, metrics: list[str] | None = None) -> tuple[Path, Path]:
    """<out_stem>.csv (every param and metric) and <out_stem>.md (varying params, chosen metrics)."""
    out_stem.parent.mkdir(parents=True, exist_ok=True)
    all_params = list(dict.fromkeys(k for r in rows for k in r["params"]))
    all_metrics = metric_names(rows)
    csv_path, md_path = out_stem.with_suffix(".csv"), out_stem.with_suffix(".md")
    with atomic_path(csv_path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", "status", *all_params, *all_metrics, "error"])
        for r in rows:
            w.writerow([r["run"], r["status"], *(r["params"].get(k, "") for k in all_params),
                        *(r["metrics"].get(k, "") for k in all_metrics), r["error"]])
    params, shown = varying_params(rows), metric_names(rows, metrics)
    header = ["run", "status", *params, *shown]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        cells = [Path(r["run"]).name, r["status"] if r["status"] == OK else f"{r['status']}: {r['error']}",
                 *(r["params"].get(k) for k in params), *(r["metrics"].get(k) for k in shown)]
        lines.append("| " + " | ".join(_fmt(c) for c in cells) + " |")
    write_text_atomic(md_path, "\n".join(lines) + "\n")
    return csv_path, md_path


def _as_number(v: str):
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def plot_points(rows: list[dict], metric: str, param: str) -> list[tuple]:
    """(value of the override `param`, `metric`) of each finished run that has both; `ConfigError` if none."""
    pts = [(r["params"].get(param), r["metrics"].get(metric)) for r in rows if r["status"] == OK]
    pts = [(x, y) for x, y in pts if x is not None and y is not None]
    if not pts:
        raise ConfigError(f"no finished run has both {param!r} and {metric!r}; params: "
                          f"{', '.join(varying_params(rows)) or 'none'}; metrics: {', '.join(metric_names(rows))}")
    return pts


def check_request(rows: list[dict], metrics: list[str] | None, plot: tuple[str, str] | None,
                  group_by: str | None) -> None:
    """Refuse a table, plot or grouping the runs cannot give (`ConfigError`) before any file is written."""
    metric_names(rows, metrics)
    if plot:
        plot_points(rows, *plot)
    if group_by:
        group_summary(rows, group_by, metrics)


def plot_metric(rows: list[dict], metric: str, param: str, path: Path) -> Path:
    """PNG of `metric` against the override `param` over the finished runs (log x for positive numbers
    spanning more than a decade; categories as they come otherwise)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from deepcurrents.render import save_figure

    pts = plot_points(rows, metric, param)
    xs = [_as_number(x) for x, _ in pts]
    fig, ax = plt.subplots(figsize=(5, 3.6))
    if all(x is not None for x in xs):
        order = sorted(range(len(pts)), key=lambda i: xs[i])
        ax.plot([xs[i] for i in order], [pts[i][1] for i in order], "o-")
        if min(xs) > 0 and max(xs) / min(xs) > 10:
            from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

            ax.set_xscale("log")
            ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
            ax.xaxis.set_major_formatter(ScalarFormatter())
            ax.xaxis.set_minor_formatter(NullFormatter())
    else:
        labels = list(dict.fromkeys(x for x, _ in pts))
        ax.plot([labels.index(x) for x, _ in pts], [y for _, y in pts], "o")
        ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right", fontsize=7)
    ax.set_xlabel(param)
    ax.set_ylabel(metric)
    ax.grid(alpha=0.3)
    return save_figure(fig, path, title=f"{metric} vs {param} ({len(pts)} runs)")


def group_summary(rows: list[dict], param: str, metrics: list[str] | None = None) -> list[dict]:
    """Per value of the override `param` (e.g. data.category), over its finished runs: n and the mean, sample
    std (0 for one run), min and max of each metric. Rows come in first-seen order of the values; a value whose
    runs all failed or are unfinished has n = 0 and keeps the count of those runs in `not_ok`."""
    if not any(param in r["params"] for r in rows):
        raise ConfigError(f"no run has the override {param!r}; overrides: {', '.join(varying_params(rows)) or 'none'}")
    shown = metric_names([r for r in rows if r["status"] == OK] or rows, metrics)
    groups: dict[str, list[dict]] = {}
    for r in rows:
        groups.setdefault(r["params"].get(param, "(unset)"), []).append(r)
    out = []
    for value, members in groups.items():
        ok = [r for r in members if r["status"] == OK]
        row = {param: value, "n": len(ok), "not_ok": len(members) - len(ok)}
        for m in shown:
            vals = np.array([r["metrics"][m] for r in ok if m in r["metrics"]], dtype=float)
            stats = (vals.mean(), vals.std(ddof=1) if len(vals) > 1 else 0.0, vals.min(), vals.max()) if len(vals) \
                else (None,) * 4
            row.update({f"{m}/{s}": v for s, v in zip(("mean", "std", "min", "max"), stats)})
        out.append(row)
    return out


def write_group_table(rows: list[dict], param: str, out_stem: Path, metrics: list[str] | None = None) -> tuple[Path, Path]:
    """<out_stem>_by_<param>.csv (every statistic) and .md (mean ± std [min, max] per metric) of `group_summary`."""
    summary = group_summary(rows, param, metrics)
    stem = out_stem.with_name(f"{out_stem.name}_by_{param.replace('/', '_').replace('.', '_')}")  # no '.': not a suffix
    stem.parent.mkdir(parents=True, exist_ok=True)
    keys = list(summary[0])
    csv_path, md_path = stem.with_suffix(".csv"), stem.with_suffix(".md")
    with atomic_path(csv_path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        w.writerows(summary)
    shown = [k[: -len("/mean")] for k in keys if k.endswith("/mean")]
    header = [param, "runs", *shown]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for s in summary:
        cells = [str(s[param]), f"{s['n']}" + (f" (+{s['not_ok']} not ok)" if s["not_ok"] else "")]
        for m in shown:
            mean = s[f"{m}/mean"]
            cells.append("" if mean is None else
                         f"{mean:.4g} ± {s[f'{m}/std']:.2g} [{s[f'{m}/min']:.4g}, {s[f'{m}/max']:.4g}]")
        lines.append("| " + " | ".join(cells) + " |")
    write_text_atomic(md_path, "\n".join(lines) + "\n")
    return csv_path, md_path


def picture_sheet(rows: list[dict], path: Path, columns: int = 3, label: list[str] | None = None) -> Path:
    """One PNG of every run's `surface/comparison.png` (target above reconstruction), `columns` per row, each
    titled by the run's values of the overrides `label` (default: those that vary); runs without one are left out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from deepcurrents.render import save_figure

    label = label or varying_params(rows)
    cells = [(r, Path(r["run"]) / "surface" / "comparison.png") for r in rows]
    cells = [(r, p) for r, p in cells if p.is_file()]
    if not cells:
        raise ConfigError(f"no run has a surface/comparison.png ({len(rows)} runs)")
    n_rows = -(-len(cells) // columns)
    fig, axes = plt.subplots(n_rows, columns, figsize=(4.2 * columns, 3.1 * n_rows), squeeze=False)
    for ax in axes.flat:
        ax.set_axis_off()
    for ax, (r, png) in zip(axes.flat, cells):
        ax.imshow(plt.imread(png))
        ax.set_title(" ".join(f"{k.split('.')[-1]}={r['params'].get(k, '')}" for k in label), fontsize=8)
    return save_figure(fig, path, title=f"{len(cells)} runs")
