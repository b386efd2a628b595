"""`make bench`: training-step benchmarks (literal paper code, framework, fast path). See --help."""

from deepcurrents.benchmark.run import main

if __name__ == "__main__":
    main()
