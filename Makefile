# deepcurrents: common tasks. `make help` lists them.
PY ?= python
# The torch installed where none is yet: the CPU build (from this machine's local disk). GPU users install their CUDA
# torch first; an importable torch is never replaced (TORCH_SPEC= also installs none).
TORCH_SPEC ?= torch==2.13.0
# pytest workers of `make test` (pytest-xdist): one per core of a 2-core machine; a module whose fixtures train
# (marked xdist_group) runs whole on one worker.
TEST_WORKERS ?= 2

.PHONY: help install install-data install-browser prep prep-body demo disk train view test test-full mutants bench figures docs lint clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  %-12s %s\n", $$1, $$2}'

install:  ## install torch (CPU build) unless one is installed, the package and the test tools
	@$(PY) -c "import torch" 2>/dev/null || { test -n "$(strip $(TORCH_SPEC))" || { echo "make install: no torch \
	is installed and TORCH_SPEC is empty: install your torch build first"; exit 2; }; \
	$(PY) -m pip install -q $(TORCH_SPEC); }
	$(PY) -m pip install -q -e ".[dev]"

install-data: install  ## also install the default dataset source (anny)
	$(PY) -m pip install -q -e ".[data]"

# Debian's Chromium for the viewer's browser test (apt; as root, or through sudo). playwright drives it and never
# downloads a browser of its own.
install-browser: install  ## install the system Chromium the viewer's browser test drives (Debian: apt)
	@command -v chromium >/dev/null 2>&1 || { \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get install -y -q chromium >/dev/null 2>&1 || \
	  { $$SUDO apt-get update -q >/dev/null && $$SUDO apt-get install -y -q chromium >/dev/null; } || \
	  echo "install-browser: could not install chromium with apt; the browser test will be skipped"; }

prep: install-data  ## prepare the default body-part datasets into data/prepared
	$(PY) -m data_prep

prep-body: install-data  ## every part of 4 whole bodies, both sides, and their seam tables, into data/body
	$(PY) -m data_prep --config-name body

# One folder per `make demo`, named by the time it started (evaluated once, so train and interpolate agree).
DEMO_STAMP := $(shell date +%Y-%m-%d_%H-%M-%S)
DEMO_DIR ?= outputs/demo/$(DEMO_STAMP)

demo: install-data  ## the main job: Anny hands -> a hand shape space on 2 CPU cores (17 min of training) -> its Figure 5 grid
	$(PY) -m data_prep 'categories=[hands]'
	$(PY) src/train.py exp=hands_demo hydra.run.dir=$(DEMO_DIR)
	$(PY) src/interpolate.py ckpt=$(DEMO_DIR)/checkpoints/last.ckpt a=0 b=3

disk: install  ## a short minimal surface (the disk spanning a circle, a few minutes): outputs/disk/
	$(PY) src/train.py exp=disk

train: install  ## python src/train.py with ARGS, e.g. make train ARGS="exp=minimal_trefoil"
	$(PY) src/train.py $(ARGS)

view: install  ## the browser viewer of a checkpoint: make view CKPT=outputs/.../checkpoints/last.ckpt [ARGS="port=8081"]
	@test -n "$(CKPT)" || { echo "make view: give CKPT=<run>/checkpoints/last.ckpt"; exit 2; }
	$(PY) -m pip install -q -e ".[viewer]"
	$(PY) src/view.py ckpt=$(CKPT) $(ARGS)

test: install-data install-browser  ## the test suite (CPU); prepares the default data first (no-op if done)
	@start=$$(date +%s); $(PY) -m data_prep && \
	$(PY) -m pytest -q -m "not slow" -n $(TEST_WORKERS) --dist loadgroup; rc=$$?; \
	echo "make test: $$(( $$(date +%s) - start )) s"; exit $$rc

test-full: install-data install-browser  ## every test, slow ones included
	@start=$$(date +%s); $(PY) -m data_prep && \
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadgroup; rc=$$?; \
	echo "make test-full: $$(( $$(date +%s) - start )) s"; exit $$rc

mutants: install-data  ## seeded bugs against the suite: which it kills (tests/mutation; ARGS="--quick", "--only ID,...")
	$(PY) -m data_prep
	$(PY) tests/mutation/run.py $(ARGS)

bench: install  ## benchmarks; results in bench_results/*.json and a table on stdout
	$(PY) src/bench.py

figures: install-data  ## the paper's figures 1, 3-6 from this project's own runs (CPU preset): docs/figures/
	$(PY) -m data_prep
	$(PY) src/figures.py all $(ARGS)

docs: install  ## the documentation site (mkdocs-material) into site/; open site/index.html
	$(PY) -m mkdocs build --strict

lint:  ## ruff, and the package's layer and no-cycle contracts (import-linter, pyproject.toml)
	$(PY) -m ruff check src tests data_prep
	lint-imports --no-cache --no-logo

clean:  ## remove outputs and caches (not data/)
	rm -rf outputs multirun site .pytest_cache
