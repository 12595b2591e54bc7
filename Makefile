# `make reproduce` runs the whole pipeline, `make test` the test suite but its `slow`
# end-to-end tests (CI), `make test-all` all of it; each first creates .venv/ and installs
# the project into it (again when pyproject.toml changes).
VENV := .venv
export PATH := $(CURDIR)/$(VENV)/bin:$(PATH)
export MLFLOW_DISABLE_TELEMETRY := true
export DVC_NO_ANALYTICS := true

.PHONY: setup reproduce fold readme mlflow experiment grid sweep seeds beyond legacy basis-trajectory test test-all lint

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install -e '.[dev]'
	touch $@

setup: $(VENV)/.installed

reproduce: setup
	dvc repro
	python -m amend.cli.readme

# `make fold FOLD=eth`: every stage of one fold (AMEND, the baselines, FEND), then the
# report and the README; the whole reproduction as five shorter runs.
fold: setup
	test -n "$(FOLD)" || { echo "make fold needs FOLD=<fold>"; exit 1; }
	dvc repro evaluate@$(FOLD) fend@$(FOLD)
	dvc repro --glob 'baseline@$(FOLD)-*'
	dvc repro -s report
	python -m amend.cli.readme

# The README's results section, regenerated from reports/ (tests check it is in sync).
readme: setup
	python -m amend.cli.readme

# Every committed experiment record and this run into the MLflow store (MLFLOW_TRACKING_URI,
# else mlflow.db), one MLflow experiment per study; again, it adds nothing.
mlflow: setup
	python -m amend.cli.mlflow_import

# `make experiment NAME=<name> SET="-S key=value ..." [TARGETS="evaluate@hotel"]
# [INTO="table2 sweeps/<id> seeds/<id> legacy"] [KEY=<swept param>]`: a DVC experiment in a
# temporary copy (`dvc exp run --temp`, so the workspace is never touched), its record
# experiments/<name>/ named in experiments/index.yaml's INTO groups (amend/cli/record.py),
# then the report and the README from the records.
experiment: setup
	test -n "$(NAME)" || { echo "make experiment needs NAME=<name>"; exit 1; }
	started=$$(date -u +%FT%TZ) && dvc exp run --temp -n $(NAME) $(SET) $(TARGETS) && \
		python -m amend.cli.record $(NAME) --started $$started $(if $(TARGETS),--targets $(TARGETS)) \
			$(foreach group,$(INTO),--into $(group)) $(if $(KEY),--key $(KEY))
	dvc repro -s report
	python -m amend.cli.readme

# `make grid GRID=grids/study.yaml [CLUSTER=slurm] [WORKERS=N] [ONLY="beyond-eth-*"]`: every
# experiment of a grid file (or those ONLY's patterns name) as a task on Dask (amend/grid/),
# each in a clone of HEAD against this DVC cache, all logging to one MLflow server; each
# finished one is recorded; then the report and README.
grid: setup
	test -n "$(GRID)" || { echo "make grid needs GRID=<grid file>"; exit 1; }
	python -m amend.grid $(GRID) --cluster $(or $(CLUSTER),local) $(if $(WORKERS),--workers $(WORKERS)) \
		$(if $(ONLY),--only $(foreach p,$(ONLY),'$(p)'))
	dvc repro -s report
	python -m amend.cli.readme

# `make sweep KEY=expert.alpha VALUES="0 0.25 0.5 0.75 1" [FOLD=hotel]`: one experiment per
# value, named <last part of KEY>-<value>[-<FOLD>], on FOLD only if given, recorded in the
# sweep <last part of KEY>-<FOLD or all> of experiments/index.yaml (reports/sweeps.md).
sweep: setup
	test -n "$(KEY)" -a -n "$(VALUES)" || { echo 'make sweep needs KEY=<param> VALUES="<v> ..."'; exit 1; }
	for value in $(VALUES); do \
		$(MAKE) experiment NAME=$(lastword $(subst ., ,$(KEY)))-$$value$(if $(FOLD),-$(FOLD)) \
			SET="-S $(KEY)=$$value $(if $(FOLD),-S 'folds=[$(FOLD)]')" TARGETS="$(TARGETS)" \
			INTO="sweeps/$(lastword $(subst ., ,$(KEY)))-$(or $(FOLD),all) $(INTO)" KEY=$(KEY) \
			|| exit 1; \
	done

# `make seeds FOLD=hotel`: the default AMEND and EWTA pipelines of FOLD (every stage up to
# evaluate, not the baselines) with seeds 0, 1 and 2, the seed group FOLD (reports/seeds.md).
seeds:
	test -n "$(FOLD)" || { echo "make seeds needs FOLD=<fold>"; exit 1; }
	for seed in 0 1 2; do \
		$(MAKE) experiment NAME=seed-$$seed-$(FOLD) SET="-S seed=$$seed -S 'folds=[$(FOLD)]'" \
			TARGETS="evaluate@$(FOLD)" INTO="seeds/$(FOLD)" || exit 1; \
	done

# `make beyond FOLD=univ [SEEDS="0 1 2"]`: Table IV's methods and the router diagnostics on
# FOLD beside AMEND and EWTA, one experiment beyond-FOLD-s<seed> per seed, the group
# beyond/FOLD (reports/table4.md, reports/router_diagnostics.md; docs/beyond.md); `distill`
# is every student of params.yaml's beyond.distill.students.
BEYOND_STAGES := evaluate weighted ensemble seed-ensemble soft-router diagnose
beyond:
	test -n "$(FOLD)" || { echo "make beyond needs FOLD=<fold>"; exit 1; }
	for seed in $(or $(SEEDS),0 1 2); do \
		$(MAKE) experiment NAME=beyond-$(FOLD)-s$$seed INTO="beyond/$(FOLD)" \
			SET="-S seed=$$seed -S 'folds=[$(FOLD)]' -S 'beyond.folds=[$(FOLD)]'" \
			TARGETS="$(foreach stage,$(BEYOND_STAGES),$(stage)@$(FOLD)) distill" || exit 1; \
	done

# The legacy (leaking) protocol of one fold: `make legacy FOLD=eth` (experiment
# legacy-central-eth), or one part of it, `make legacy FOLD=eth TARGETS=baseline@eth-trajectron
# NAME=legacy-central-eth-trajectron`; each method it ran becomes the fold's legacy source.
legacy:
	test -n "$(FOLD)" || { echo "make legacy needs FOLD=<fold>"; exit 1; }
	$(MAKE) experiment NAME=$(or $(NAME),legacy-central-$(FOLD)) INTO="legacy $(INTO)" \
		SET="-S data.derivative=central -S 'folds=[$(FOLD)]'" TARGETS="$(TARGETS)"

basis-trajectory:
	$(MAKE) experiment NAME=basis-trajectory SET="-S cluster.basis=trajectory" INTO=table2

test: setup
	pytest -m "not slow"

test-all: setup
	pytest

lint: setup
	ruff check .
	ruff format --check .
