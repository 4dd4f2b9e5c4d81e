# One-command set-up: every target below creates .venv and installs the pinned
# dependencies (constraints.txt) on first use.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: install test report run-all clean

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

clean:
	rm -rf $(VENV) outputs/runs outputs/multirun
