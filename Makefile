# `make reproduce` runs the whole pipeline, `make test` the whole test suite; each
# first creates .venv/ and installs the project into it (again when pyproject.toml changes).
VENV := .venv
export PATH := $(CURDIR)/$(VENV)/bin:$(PATH)
export MLFLOW_DISABLE_TELEMETRY := true
export DVC_NO_ANALYTICS := true

.PHONY: setup reproduce test lint

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install --upgrade pip
	$(VENV)/bin/pip install -e '.[dev]'
	touch $@

setup: $(VENV)/.installed

reproduce: setup
	dvc repro

test: setup
	pytest

lint: setup
	ruff check .
	ruff format --check .
