# Set-up and the two jobs of the README.  The book and fpulib install from requirements.txt into .venv
# (`make setup`, all that `make book` needs); the test and dev tools add requirements-test.txt (`make setup-test`,
# which lint, unit, unit-fast, notebooks and browser depend on).
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
NOTEBOOKS := $(wildcard book/*.ipynb)
# One set of OpenBLAS kernels on every x86-64 machine, whatever the shell's OPENBLAS_CORETYPE says: SciPy's
# loose-tolerance runs follow the kernels' rounding (why and by how much: fpulib.ensembles.store.blas_kernels).  The pin
# per architecture is tools/blas_pin.py's (Haswell on x86-64; none elsewhere: OpenBLAS's own choice);
# `make FPULIB_OPENBLAS_CORETYPE=...` overrides it.  It keys the results cache's BLAS-path entries.
BLAS_PIN := $(if $(filter undefined,$(origin FPULIB_OPENBLAS_CORETYPE)),$(shell $(PYTHON) tools/blas_pin.py),$(strip $(FPULIB_OPENBLAS_CORETYPE)))
ifneq ($(BLAS_PIN),)
export OPENBLAS_CORETYPE := $(BLAS_PIN)
else
unexport OPENBLAS_CORETYPE
endif

.PHONY: setup setup-test vendor wasm live-assets book test lint unit unit-fast slow notebooks browser soak soak-live live clean clean-numba design-data recovery-data fidelity-data pdf

$(VENV)/.installed: requirements.txt pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.txt
	touch $@

setup: $(VENV)/.installed

$(VENV)/.installed-test: $(VENV)/.installed requirements-test.txt
	$(BIN)/python -m pip install --quiet -r requirements-test.txt
	touch $@

setup-test: $(VENV)/.installed-test

# Front-end files served by the book itself (no CDN at read time): MathJax from the npm registry.
_vendor/mathjax/tex-chtml.js: tools/vendor/package.json tools/vendor/package-lock.json tools/vendor_assets.py
	cd tools/vendor && npm ci --no-audit --no-fund --loglevel=error
	$(PYTHON) tools/vendor_assets.py

vendor: _vendor/mathjax/tex-chtml.js

# The C kernel (kernel/fput_kernel.c, the numba kernel's twin) as WebAssembly: Debian's clang and wasm-ld (lld),
# no libc, no contraction (the engine's bits).  WASM_DIR=... builds elsewhere (the tests do).
WASM_DIR ?= _build/wasm
CLANG ?= clang
WASM_FLAGS := --target=wasm32 -O3 -nostdlib -ffp-contract=off -Wl,--no-entry -Wl,--export-dynamic
$(WASM_DIR)/fput_kernel.wasm: kernel/fput_kernel.c kernel/fput_kernel.h
	mkdir -p $(WASM_DIR)
	$(CLANG) $(WASM_FLAGS) -o $@ kernel/fput_kernel.c

wasm: $(WASM_DIR)/fput_kernel.wasm

# The live panels' static files (issue 30): deviates, geometry and scheme from fpulib (tools/live_assets.py),
# the worker's JavaScript (kernel/web/) and the wasm kernel, into _build/live/fpulive/ (served at fpulive/).
LIVE_DIR := _build/live/fpulive
live-assets: setup
	$(BIN)/python tools/live_assets.py $(LIVE_DIR)
	$(MAKE) --no-print-directory wasm WASM_DIR=$(LIVE_DIR)

# Build the HTML book (executes every chapter; expensive ensembles come from the results cache).
# tools/nbexec.py is jupyter-book with a bounded wait on the kernel's sockets (benchmarks/HISTORY.md, "Soak"), that first
# executes the notebooks jupyter-cache does not hold two at a time (benchmarks/HISTORY.md; --jobs 1: one by one).
book: setup vendor live-assets
	time $(BIN)/python tools/nbexec.py build . --warningiserror --nitpick --keep-going

# lint-imports: import-linter's contracts of pyproject.toml (only fpulib.viz draws; imports point down the layers).
lint: setup-test
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/lint-imports --no-cache
	$(BIN)/python tools/notebooks.py check $(NOTEBOOKS)

# Both unit tiers run on TEST_WORKERS pytest-xdist workers (default 2, one per core of the 2-core machine;
# `make unit TEST_WORKERS=0` runs in this process): each test file on one worker, so its module fixtures are made
# once, the longest files first (tests/conftest.py, LONG_FIRST).
TEST_WORKERS ?= 2
XDIST := $(if $(filter 0,$(TEST_WORKERS)),,-n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder)
# `make unit` prints its 30 slowest items (where the tier's time goes).
unit: setup-test
	$(BIN)/python -m pytest tests -m "not long and not browser" $(XDIST) --durations=30

# The tests marked `long` (tens of seconds each: recurrence-long references, cold compiles in a child, the quick
# benchmark, the book's glued numbers recomputed from their ensembles).  `make test` runs them after `book`, so
# that the ones recomputing the book's ensembles read the results cache the build filled.
slow: setup-test
	$(BIN)/python -m pytest tests -m "long and not browser" $(XDIST) --durations=30

# The fast tier for someone changing one module: every fpulib module keeps at least one test here; the long
# accuracy runs, notebook executions and cold compiles are marked `slow` (`make unit` runs them) or `long` (`make slow`).
unit-fast: setup-test
	$(BIN)/python -m pytest tests -m "not slow and not long and not browser" $(XDIST)

notebooks: setup-test
	$(BIN)/python -m pytest --nbval-lax --nbval-current-env -p no:cacheprovider book

# Playwright + Debian's Chromium (/usr/bin/chromium) over the built book and a live Voila server.
browser: setup-test
	$(BIN)/python -m pytest tests/browser -m browser

# The whole book as one PDF, _build/pdf/book.pdf: the built pages printed by Debian's Chromium through Playwright
# (math typeset by the book's own MathJax), joined with pdfunite (poppler-utils).  Needs `make book` first.
pdf: setup-test
	$(BIN)/python tools/book_pdf.py

# What CI runs: lint, unit tests, the book build with warnings as errors (from CI's empty results
# cache), its PDF, every chapter again through nbval (reusing the cache), the long tests, then the browser tests over
# the built book, its PDF and the live explorer (screenshots land in _build/screenshots).
test: lint unit book pdf notebooks slow browser

# Soak: every chapter with live widgets, 20 runs in a row as the book build executes them, while one
# CPU burner per core keeps the machine busy; counts hangs (no cell reply within 300 s).  Summary in
# _build/soak/summary.md.  Takes long on 2 cores (benchmarks/HISTORY.md, "Soak"); SOAK_ARGS="--runs 5" for a shorter one.
SOAK_ARGS ?=
soak: setup
	$(BIN)/python tools/soak.py --load $(SOAK_ARGS)

# The live explorer: live/explorer.ipynb in Voila on http://127.0.0.1:$(LIVE_PORT)/ (printed), its kernel reading the
# warm results cache; Ctrl-C stops it.  tools/live.py waits on the kernels with tools/kernelwait.py's fix.
LIVE_PORT ?= 8866
live: setup-test
	$(BIN)/python tools/live.py --port $(LIVE_PORT)

# Live soak: the explorer opened 20 times in a row in Chromium, its slider moved each time, under one CPU burner
# per core; counts hangs (no slider, figure or redraw within 60 s).  Summary in _build/soak/live_summary.md.
soak-live: setup-test
	$(BIN)/python tools/soak.py --live --load --timeout 60 $(SOAK_ARGS)

# The committed datasets of the design chart past N = 128 (chapter 09): for each data/design_<N>.yaml,
# run the sweep into $(SWEEP_DIR)/design_<N>.zarr (default sweeps/: git-ignored, and not under _build, so
# `make clean` keeps it) and export its per-draw scalars to data/design_<N>.nc.  Resumable: run it again
# after a kill and only the missing tasks run.  Costly: each sweep prints its task count and modelled
# core-hours first (`python -m fpulib sweep data/design_256.yaml --dry-run` alone).  SWEEP_ARGS: e.g.
# "--scheduler tcp://head:8786" or "--workers 8".
SWEEP_DIR ?= sweeps
SWEEP_ARGS ?=
DESIGN_CONFIGS := $(sort $(wildcard data/design_*.yaml))
design-data: setup
	mkdir -p $(SWEEP_DIR)
	set -e; for config in $(DESIGN_CONFIGS); do \
	  name=$$(basename $$config .yaml); \
	  $(BIN)/python -m fpulib sweep $$config --out $(SWEEP_DIR)/$$name.zarr $(SWEEP_ARGS); \
	  $(BIN)/python -m fpulib export $(SWEEP_DIR)/$$name.zarr data/$$name.nc; \
	done

# Chapter 10's committed datasets (fpulib.studies.recovery.CONFIG and SCAN_CONFIG; data/README.md has
# their cost).  Resumable: each finished cell lands in the results cache, so after a kill run it again.
recovery-data: setup
	nice -n 10 $(BIN)/python -m fpulib recovery --out data/recovery.nc --workers 2
	nice -n 10 $(BIN)/python -m fpulib recovery --scan --out data/recovery_scan.nc --workers 2

# Chapter 08's runs of the ideal chain with every solver (fpulib.studies.fidelity.chapter_runs; data/README.md):
# one after another, timed, on a quiet machine; then the build's recheck of them.
fidelity-data: setup
	$(BIN)/python -m fpulib fidelity --out data/fidelity.nc

clean:
	rm -rf _build

# numba keys its disk cache on each function's own file only: run this after editing fpulib/engine/forces.py
clean-numba:
	find fpulib \( -name '*.nbi' -o -name '*.nbc' \) -delete
