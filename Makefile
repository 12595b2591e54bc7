# `make reproduce` runs the whole pipeline, `make test` the whole test suite; each
# first creates .venv/ and installs the project into it (again when pyproject.toml changes).
VENV := .venv
export PATH := $(CURDIR)/$(VENV)/bin:$(PATH)
export MLFLOW_DISABLE_TELEMETRY := true
export DVC_NO_ANALYTICS := true

.PHONY: setup reproduce legacy test lint

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install -e '.[dev]'
	touch $@

setup: $(VENV)/.installed

reproduce: setup
	dvc repro

# The legacy (leaking) protocol as a DVC experiment; its results are copied to
# reports/legacy_central/ and the workspace is put back to the default run.
# Needs a committed workspace.
legacy: setup
	dvc exp run -n legacy-central -S data.derivative=central
	rm -rf reports/legacy_central && mkdir -p reports/legacy_central
	cp -r metrics/summary.json metrics/folds reports/table1.md reports/table1.csv \
		dvc.lock reports/legacy_central/
	git checkout HEAD -- params.yaml dvc.lock metrics plots reports/table1.md reports/table1.csv
	dvc checkout

test: setup
	pytest

lint: setup
	ruff check .
	ruff format --check .
