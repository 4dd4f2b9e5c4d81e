# One-command set-up: every target below creates .venv and installs the pinned
# dependencies (constraints.txt) on first use.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: help install lint test report run-all baselines bench-report bench-against bench roa robustness clean

# `make help`: every target with its one line (the `## ` comment after its name)
help:  ## this list
	@awk -F':.*## ' '/^[a-z-]+:.*## / {printf "  make %-13s %s\n", $$1, $$2}' $(MAKEFILE_LIST)

# The installer is uv: the same pinned wheels as pip, byte-compiled on every core instead of one
# (the times: docs/performance.md). Pinned here, not in constraints.txt: the code does not import it,
# and the run cache is keyed on constraints.txt. pip does the install where uv cannot be had.
UV_VERSION := 0.13.15

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	( $(PY) -m pip install --quiet "uv==$(UV_VERSION)" && \
	  $(VENV)/bin/uv pip install --quiet --python $(PY) --compile-bytecode -c constraints.txt -e ".[test,sweep]" ) || \
	$(PY) -m pip install --quiet -c constraints.txt -e ".[test,sweep]"
	touch $(STAMP)

install: $(STAMP)  ## create .venv with the pinned dependencies (uv; pip where uv cannot be had)

# ruff (pinned, configured in pyproject.toml), then the whole suite on every core (pytest-xdist;
# --dist loadgroup keeps a module marked xdist_group on one worker, so its shared runs are simulated once;
# docs/testing.md)
lint: $(STAMP)  ## ruff check .
	$(PY) -m ruff check .

test: lint  ## lint, then the whole test suite on every core (docs/testing.md)
	$(PY) -m pytest -n auto --dist loadgroup

# The whole reproduction into outputs/report/ (runs cached in outputs/cache/).
report: $(STAMP)  ## build the whole report into outputs/report/ (index.html, report.md)
	$(PY) -m pipeline.report

# Every scenario into outputs/runs/<scenario>/ (plain runs, no report).
run-all: $(STAMP)  ## every scenario into outputs/runs/<scenario>/
	$(PY) -m pipeline.run_all

# Regenerate the figure-regression references on purpose (docs/regression.md): golden data with
# tolerances measured from rounding-level perturbation runs (~6 min on 2 cores), then the images.
baselines: $(STAMP)  ## regenerate the figure-regression references (docs/regression.md)
	$(PY) -m pipeline.testing.golden --write
	$(PY) -m pytest tests/test_figures.py -k image --mpl-generate-path=tests/baseline -q

# Cold and warm `make report` times -> outputs/bench/report.json
bench-report: $(STAMP)  ## cold and warm make report times -> outputs/bench/report.json
	$(PY) -m pipeline.bench --report-only --out outputs/bench/report.json

# Cold reports of this checkout and of BASELINE (another checkout with its own .venv, numba warm), alternated
# -> outputs/bench/against.json and docs/performance.md (docs/performance.md, "Comparing two codes")
bench-against: $(STAMP)  ## cold reports of this checkout and of BASELINE=<checkout>, alternated
	@test -n "$(BASELINE)" || { echo "error: BASELINE: name another checkout, make bench-against BASELINE=../other" >&2; exit 2; }
	$(PY) -m pipeline.bench --against "$(BASELINE)" $(if $(ROUNDS),--rounds $(ROUNDS)) --out outputs/bench/against.json

# Beyond the thesis (docs/beyond.md): timings into outputs/bench/bench.json and docs/performance.md,
# region of attraction and robustness of every controller as Hydra multiruns.
bench: $(STAMP)  ## the benchmarks -> outputs/bench/bench.json and docs/performance.md
	$(PY) -m pipeline.bench $(BENCH_ARGS)

roa: $(STAMP)  ## region of attraction of every controller, full resolution (docs/beyond.md)
	$(PY) -m pipeline.roa -m

robustness: $(STAMP)  ## Monte Carlo robustness of every controller (docs/beyond.md)
	$(PY) -m pipeline.robustness -m

clean:  ## remove .venv and every output (outputs/runs, cache, report, ...)
	rm -rf $(VENV) outputs/runs outputs/multirun outputs/cache outputs/report outputs/test-figures outputs/analysis outputs/bench
