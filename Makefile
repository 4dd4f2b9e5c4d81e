# One-command set-up: every target below creates .venv and installs the pinned
# dependencies (constraints.txt) on first use.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install lint test report run-all baselines bench-report bench roa robustness clean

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

install: $(STAMP)

# ruff (pinned, configured in pyproject.toml), then the whole suite on every core (pytest-xdist;
# --dist loadgroup keeps a module marked xdist_group on one worker, so its shared runs are simulated once;
# docs/testing.md)
lint: $(STAMP)
	$(PY) -m ruff check .

test: lint
	$(PY) -m pytest -n auto --dist loadgroup

# The whole reproduction into outputs/report/ (runs cached in outputs/cache/).
report: $(STAMP)
	$(PY) -m pipeline.report

# Every scenario into outputs/runs/<scenario>/ (plain runs, no report).
run-all: $(STAMP)
	$(PY) -m pipeline.run_all

# Regenerate the figure-regression references on purpose (docs/regression.md): golden data with
# tolerances measured from rounding-level perturbation runs (~6 min on 2 cores), then the images.
baselines: $(STAMP)
	$(PY) -m pipeline.report.golden --write
	$(PY) -m pytest tests/test_figures.py -k image --mpl-generate-path=tests/baseline -q

# Cold and warm `make report` times -> outputs/bench/report.json
bench-report: $(STAMP)
	$(PY) -m pipeline.bench --report-only --out outputs/bench/report.json

# Beyond the thesis (docs/beyond.md): timings into outputs/bench/bench.json and docs/performance.md,
# region of attraction and robustness of every controller as Hydra multiruns.
bench: $(STAMP)
	$(PY) -m pipeline.bench $(BENCH_ARGS)

roa: $(STAMP)
	$(PY) -m pipeline.roa -m

robustness: $(STAMP)
	$(PY) -m pipeline.robustness -m

clean:
	rm -rf $(VENV) outputs/runs outputs/multirun outputs/cache outputs/report outputs/test-figures outputs/analysis outputs/bench
