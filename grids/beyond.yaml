# Table IV on five folds x three seeds (docs/beyond.md): each experiment runs AMEND and EWTA
# up to evaluate and every Table IV stage of its fold, beyond.folds = its fold.
#   make grid GRID=grids/beyond.yaml                    # this machine, local: workers
#   make grid GRID=grids/beyond.yaml CLUSTER=slurm      # SLURM jobs, slurm: below
# Cost on 2 CPU cores, per experiment (minutes, from reports/timings.md and docs/beyond.md):
# AMEND's part about 22, weighted 5 trainings about 30, the seed ensemble's 2 about 12, the
# 3 distilled students about 18, the rest about 5: about 87, so the 15 take about 22 h
# (the 15 fold splits and pretrainings are shared with the default run's where they agree).
name: beyond
experiments:
  - {name: "", set: {beyond.folds: [eth]}, folds: [eth]}
  - {name: "", set: {beyond.folds: [hotel]}, folds: [hotel]}
  - {name: "", set: {beyond.folds: [univ]}, folds: [univ]}
  - {name: "", set: {beyond.folds: [zara1]}, folds: [zara1]}
  - {name: "", set: {beyond.folds: [zara2]}, folds: [zara2]}
seeds: [0, 1, 2]
targets: ["evaluate@{fold}", "weighted@{fold}", "ensemble@{fold}", "seed-ensemble@{fold}",
          "soft-router@{fold}", "diagnose@{fold}", "distill@{fold}-ensemble",
          "distill@{fold}-seed_ensemble", "distill@{fold}-weighted"]
into: ["beyond/{fold}"]  # reports/table4.md, reports/router_diagnostics.md
retries: 1
local:
  workers: 1  # each experiment trains on 2 threads: one worker per 2 cores
slurm:
  partition: gpu
  jobs: 15
  cores: 4
  memory: 16GiB
  walltime: "12:00:00"
  extra: ["--gres=gpu:1"]  # train.device: auto trains on the job's GPU
