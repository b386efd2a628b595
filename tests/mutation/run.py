"""Run the seeded bugs of `catalogue.py` against the test suite: which ones it kills, and by which test.

    python tests/mutation/run.py                      # every mutant against `make test`'s suite
    python tests/mutation/run.py --only alpha-sign    # some of them (comma-separated ids)
    python tests/mutation/run.py --quick              # only each mutant's `first` test files (an upper bound on
                                                      # survivors; a kill here is a kill by the suite)
    python tests/mutation/run.py --baseline bench_results/mutants_before.json   # fail if one killed there survives
    python tests/mutation/run.py --only alpha-sign --tests tests/test_minimal_disk.py   # does this file kill it?

The tree (tracked and untracked files git does not ignore) is copied to a temporary folder with `data/` linked
in, each mutant is applied there alone, and pytest runs its `first` files, then the rest of the suite, stopping at
the first failure. The working tree is never edited. Results: a JSON file (default bench_results/mutants.json)
and a Markdown table on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from catalogue import MUTANTS, Mutant

# The suite `make test` runs.
SUITE = ["tests", "-m", "not slow"]
# A mutant that hangs the suite (an endless loop, say) counts as killed after this long.
TIMEOUT_S = 3600


def copy_tree(source: Path, dest: Path) -> None:
    """The files of the work tree `source` that git tracks or would track, into dest; data/ linked, not copied."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=source, check=True,
                           capture_output=True).stdout.decode().split("\0")
    for f in filter(None, files):
        src = source / f
        if src.is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f)
    if (source / "data").exists():
        (dest / "data").symlink_to((source / "data").resolve())


def cpu_name() -> str:
    """The CPU's model name (/proc/cpuinfo) and whether it has AMX-BF16."""
    try:
        info = Path("/proc/cpuinfo").read_text()
    except OSError:
        return platform.machine()
    name = re.search(r"^model name\s*:\s*(.+)$", info, re.MULTILINE)
    return f"{name.group(1) if name else platform.machine()}{' (AMX-BF16)' if 'amx_bf16' in info else ''}"


def apply(tree: Path, m: Mutant) -> str:
    """Write the mutant into the copy; returns the original text to restore. ValueError if `old` is not unique."""
    path = tree / m.path
    text = path.read_text()
    count = text.count(m.old)
    if count != 1:
        raise ValueError(f"mutant {m.id}: its snippet occurs {count} times in {m.path} (must be exactly once)")
    path.write_text(text.replace(m.old, m.new))
    return text


def first_failure(output: str) -> str | None:
    """The first FAILED/ERROR test id of pytest's short summary."""
    hit = re.search(r"^(?:FAILED|ERROR) (\S+)", output, re.MULTILINE)
    return hit.group(1) if hit else None


def pytest_in(tree: Path, args: list[str]) -> tuple[int, str]:
    """pytest -x on `args` in the copy, its own src/ first on the path: (exit status, or -1 on timeout; output)."""
    env = {**os.environ, "PYTHONPATH": f"{tree / 'src'}{os.pathsep}{tree}"}
    env.pop("DEEPCURRENTS_REQUIRE_BROWSER", None)
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "--no-header", *args]
    try:
        proc = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True, timeout=TIMEOUT_S, check=False)
        return proc.returncode, proc.stdout + proc.stderr
    except subprocess.TimeoutExpired:
        return -1, ""


def run_one(tree: Path, m: Mutant, quick: bool, tests: list[str] | None = None) -> dict:
    """One mutant's verdict: its first files then the suite (`quick`: its first files alone; `tests`: these)."""
    original = apply(tree, m)
    first = tests or list(m.first)
    t0 = time.perf_counter()
    try:
        rc, out = pytest_in(tree, [*first, "-m", "not slow"] if quick or tests else [*first, *SUITE])
    finally:
        (tree / m.path).write_text(original)
    seconds = time.perf_counter() - t0
    verdict = "survived" if rc == 0 else ("timeout" if rc == -1 else "killed")
    if rc not in (0, 1, -1):
        verdict = f"killed (pytest exit {rc})"
    return {"id": m.id, "what": m.what, "path": m.path, "verdict": verdict, "by": first_failure(out),
            "seconds": round(seconds, 1), "tests": " ".join(tests) if tests else "first files" if quick else "suite"}


def table(results: list[dict], baseline: dict[str, dict] | None) -> str:
    head = "| mutant | what | verdict | killed by | s |" + (" before |" if baseline else "")
    rule = "|---|---|---|---|---:|" + ("---|" if baseline else "")
    rows = [head, rule]
    def cell(text) -> str:  # a Markdown cell: pipes (|ω| in a description) escaped
        return str(text or "").replace("|", "\\|")

    for r in results:
        row = f"| {r['id']} | {cell(r['what'])} | {r['verdict']} | {cell(r['by'])} | {r['seconds']} |"
        if baseline:
            b = baseline.get(r["id"])
            row += f" {cell(b['verdict'] + (' by ' + b['by'] if b['by'] else '')) if b else 'not run'} |"
        rows.append(row)
    return "\n".join(rows)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--only", default="", help="comma-separated mutant ids (default: all)")
    p.add_argument("--quick", action="store_true", help="run only each mutant's first test files")
    p.add_argument("--tests", default="", help="run these test paths or node ids (comma-separated) instead of each "
                   "mutant's first files and the suite, e.g. to ask which mutants one test kills")
    p.add_argument("--out", default=str(ROOT / "bench_results" / "mutants.json"))
    p.add_argument("--tree", default=str(ROOT), help="the work tree whose source and tests are mutated (a clone)")
    p.add_argument("--baseline", default="", help="an earlier results file: fail if a mutant it killed survives")
    a = p.parse_args(argv)
    chosen = list(MUTANTS)
    if a.only:
        ids = a.only.split(",")
        unknown = sorted(set(ids) - {m.id for m in MUTANTS})
        if unknown:
            print(f"unknown mutant id(s): {', '.join(unknown)}; known: {', '.join(m.id for m in MUTANTS)}",
                  file=sys.stderr)
            return 2
        chosen = [m for m in MUTANTS if m.id in ids]
    baseline = None
    if a.baseline:
        try:
            baseline = {r["id"]: r for r in json.loads(Path(a.baseline).read_text())["results"]}
        except (OSError, ValueError, KeyError) as e:
            print(f"--baseline {a.baseline}: not a mutants results file ({e})", file=sys.stderr)
            return 2
    if not (Path(a.tree) / ".git").exists():
        print(f"--tree {a.tree}: not a git work tree (give the root of a clone)", file=sys.stderr)
        return 2
    missing = [m.id for m in chosen if (Path(a.tree) / m.path).is_file()
               and (Path(a.tree) / m.path).read_text().count(m.old) != 1]
    if missing:
        print(f"--tree {a.tree}: the snippets of {', '.join(missing)} do not occur exactly once there "
              "(update tests/mutation/catalogue.py to the code)", file=sys.stderr)
        return 2
    results = []
    with tempfile.TemporaryDirectory(prefix="mutants-") as tmp:
        tree = Path(tmp)
        copy_tree(Path(a.tree), tree)
        tests = [t for t in a.tests.split(",") if t] or None
        first = tests or sorted({f for m in chosen for f in m.first})
        rc, out = pytest_in(tree, [*first, "-m", "not slow"])  # the control: unmutated, these files pass
        if rc != 0:
            print(f"the unmutated tests fail ({first_failure(out)}): fix them before measuring mutants",
                  file=sys.stderr)
            return 2
        for m in chosen:
            r = run_one(tree, m, a.quick, tests)
            print(f"{m.id}: {r['verdict']} {r['by'] or ''} ({r['seconds']} s)", flush=True)
            results.append(r)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=a.tree, capture_output=True, check=False,
                            text=True).stdout.strip()
    payload = {"commit": commit, "cpu": cpu_name(), "quick": a.quick, "results": results}
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp_out = out.with_name(out.name + ".tmp")
    tmp_out.write_text(json.dumps(payload, indent=2) + "\n")
    os.replace(tmp_out, out)
    print(table(results, baseline))
    killed = sum(r["verdict"] != "survived" for r in results)
    print(f"{killed} of {len(results)} mutants killed; results in {out}")
    lost = [r["id"] for r in results if r["verdict"] == "survived" and baseline
            and baseline.get(r["id"], {}).get("verdict", "survived") != "survived"]
    if lost:
        print(f"killed in the baseline, survived now: {', '.join(lost)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
