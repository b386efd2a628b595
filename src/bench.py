"""`make bench`: training-step benchmarks (literal paper code, framework, fast path). See --help.

`python src/bench.py --time-to-quality CASE [options]` runs the time-to-quality benchmark instead
(`python -m deepcurrents.benchmark.time_to_quality --help`); `python src/bench.py --viewer-latency ckpt=...` the
browser viewer's slider → surface latency (`deepcurrents.benchmark.viewer_latency`); `python src/bench.py --startup`
how long each entry point takes to refuse a bad value (`deepcurrents.benchmark.startup`).
"""

import sys

if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--startup":
        from deepcurrents.benchmark.startup import main as startup

        startup(sys.argv[2:])
    elif len(sys.argv) > 1 and sys.argv[1] == "--viewer-latency":
        from deepcurrents.benchmark.viewer_latency import main as viewer_latency

        viewer_latency(sys.argv[2:])
    elif len(sys.argv) > 1 and sys.argv[1].startswith("--time-to-quality"):
        from deepcurrents.benchmark.time_to_quality import main as time_to_quality

        first, _, case = sys.argv[1].partition("=")
        rest = sys.argv[2:]
        if not case and rest and not rest[0].startswith("-"):
            case, rest = rest[0], rest[1:]
        time_to_quality((["--case", case] if case else []) + rest)
    else:
        from deepcurrents.benchmark.run import main

        main()
