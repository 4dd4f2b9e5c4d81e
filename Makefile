# One-command set-up: every target below creates .venv and installs the pinned
# dependencies (constraints.txt) on first use.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install test report run-all clean bench roa robustness

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -c constraints.txt -e ".[test,sweep]"
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(PY) -m pytest

# Until the report generator lands: run every scenario into outputs/runs/<scenario>/.
report: $(STAMP)
	$(PY) -m pipeline.run_all

run-all: report

# Beyond the thesis (README "Beyond the thesis"): timings into outputs/bench/bench.json,
# region of attraction and robustness of every controller as Hydra multiruns.
bench: $(STAMP)
	$(PY) -m pipeline.bench $(BENCH_ARGS)

roa: $(STAMP)
	$(PY) -m pipeline.roa -m

robustness: $(STAMP)
	$(PY) -m pipeline.robustness -m

clean:
	rm -rf $(VENV) outputs/runs outputs/multirun outputs/analysis outputs/bench
