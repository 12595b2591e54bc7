# `make reproduce` runs the whole pipeline, `make test` the whole test suite; each
# first creates .venv/ and installs the project into it (again when pyproject.toml changes).
VENV := .venv
export PATH := $(CURDIR)/$(VENV)/bin:$(PATH)
export MLFLOW_DISABLE_TELEMETRY := true
export DVC_NO_ANALYTICS := true

.PHONY: setup reproduce fold readme experiment sweep seeds legacy basis-trajectory test lint

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install -e '.[dev]'
	touch $@

setup: $(VENV)/.installed

reproduce: setup
	dvc repro
	python -m amend.readme

# `make fold FOLD=eth`: every stage of one fold (AMEND, the baselines, FEND), then the
# report and the README; the whole reproduction as five shorter runs.
fold: setup
	test -n "$(FOLD)" || { echo "make fold needs FOLD=<fold>"; exit 1; }
	dvc repro evaluate@$(FOLD) fend@$(FOLD)
	dvc repro --glob 'baseline@$(FOLD)-*'
	dvc repro -s report
	python -m amend.readme

# The README's results section, regenerated from reports/ (tests check it is in sync).
readme: setup
	python -m amend.readme

# `make experiment NAME=<name> SET="-S key=value ..." [TARGETS="evaluate@hotel"]` runs a DVC
# experiment (of TARGETS and what they need only, then the report, if given), deletes the
# per-fold results, Fig. 2's matrices and learning curves of another setup that TARGETS left
# in the workspace (amend/prune.py), copies its results to reports/experiments/<name>/
# (Table II and the README read them there) and puts the workspace back to the committed
# run. Needs a committed workspace.
RESULTS := metrics plots reports/table1.md reports/table1.csv reports/table1_legacy.md \
	reports/protocols.md \
	reports/table2.md reports/table2_legacy.md reports/table3.md reports/table3_legacy.md \
	reports/fig2_radar.png reports/fig2_radar_legacy.png reports/sweeps.md reports/sweeps.png \
	reports/seeds.md reports/intervals.md reports/intervals_legacy.md reports/timings.md \
	reports/expert_cluster
experiment: setup
	test -n "$(NAME)" || { echo "make experiment needs NAME=<name>"; exit 1; }
	dvc exp run -n $(NAME) $(SET) $(TARGETS)
	python -m amend.prune
	$(if $(TARGETS),dvc repro -s report)
	rm -rf reports/experiments/$(NAME) && mkdir -p reports/experiments/$(NAME)/folds \
		reports/experiments/$(NAME)/val
	git rev-parse HEAD > reports/experiments/$(NAME)/commit
	cp -r metrics/summary.json $(filter reports/%,$(RESULTS)) dvc.lock reports/experiments/$(NAME)/
	for fold in $$(python -c 'import json; print(*json.load(open("metrics/summary.json"))["n_test"])'); do \
		cp -r metrics/folds/$$fold reports/experiments/$(NAME)/folds/ || exit 1; \
		[ ! -e metrics/val/$$fold.json ] || cp metrics/val/$$fold.json reports/experiments/$(NAME)/val/; \
	done
	git checkout HEAD -- params.yaml dvc.lock $(RESULTS)
	dvc checkout --allow-missing

# `make sweep KEY=expert.alpha VALUES="0 0.25 0.5 0.75 1" [FOLD=hotel]`: one archived
# experiment per value, named <last part of KEY>-<value>[-<FOLD>], on FOLD only if given;
# the report's reports/sweeps.md and sweeps.png read them.
sweep: setup
	test -n "$(KEY)" -a -n "$(VALUES)" || { echo 'make sweep needs KEY=<param> VALUES="<v> ..."'; exit 1; }
	for value in $(VALUES); do \
		$(MAKE) experiment NAME=$(lastword $(subst ., ,$(KEY)))-$$value$(if $(FOLD),-$(FOLD)) \
			SET="-S $(KEY)=$$value $(if $(FOLD),-S 'folds=[$(FOLD)]')" TARGETS="$(TARGETS)" || exit 1; \
	done

# `make seeds [FOLD=hotel]`: the default AMEND and EWTA pipelines (every stage up to
# evaluate, not the baselines) with seeds 1 and 2, for reports/seeds.md; with FOLD, seed 0
# too (this run's fold), since a one-fold run groups only with one-fold runs.
seeds:
	$(MAKE) sweep KEY=seed VALUES="$(if $(FOLD),0 )1 2" FOLD=$(FOLD) \
		TARGETS="evaluate$(if $(FOLD),@$(FOLD))"

# The legacy (leaking) protocol, and Table II's clustering on trajectory endpoints.
# `make legacy FOLD=eth` runs one fold (experiment legacy-central-eth); `make legacy
# FOLD=eth TARGETS=baseline@eth-trajectron NAME=legacy-central-eth-trajectron` one part of
# it. The report's reports/table1_legacy.md assembles every archived legacy experiment.
legacy:
	$(MAKE) experiment NAME=$(or $(NAME),legacy-central$(if $(FOLD),-$(FOLD))) \
		SET="-S data.derivative=central $(if $(FOLD),-S 'folds=[$(FOLD)]')" TARGETS="$(TARGETS)"

basis-trajectory:
	$(MAKE) experiment NAME=basis-trajectory SET="-S cluster.basis=trajectory"

test: setup
	pytest

lint: setup
	ruff check .
	ruff format --check .
