# Table IV on five folds x three seeds (docs/beyond.md): each experiment runs AMEND and EWTA
# up to evaluate and every Table IV stage of its fold, beyond.folds = its fold.
#   make grid GRID=grids/beyond.yaml                    # this machine, local: workers
#   make grid GRID=grids/beyond.yaml CLUSTER=slurm      # SLURM jobs, slurm: below
# Cost per experiment: AMEND's part and 8 more EWTA trainings (weighted's 5 values of gamma
# but 0, the seed ensemble's 2 more seeds, the distilled student); the minutes each record
# took and the hours of the whole study: docs/beyond.md, "What ran".
# `distill` is params.yaml's students (the one the exploration kept); the fold splits and
# pretrainings are shared where they agree.
name: beyond
experiments:
  - {name: "", set: {beyond.folds: [eth]}, folds: [eth]}
  - {name: "", set: {beyond.folds: [hotel]}, folds: [hotel]}
  - {name: "", set: {beyond.folds: [univ]}, folds: [univ], seeds: [0, 1]}
  # univ seed 2 chose gamma = 8, the grid's upper end: its grid goes on to 16
  - {name: "", set: {beyond.folds: [univ], beyond.weighted.gammas: [0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0]},
     folds: [univ], seeds: [2]}
  - {name: "", set: {beyond.folds: [zara1]}, folds: [zara1]}
  - {name: "", set: {beyond.folds: [zara2]}, folds: [zara2]}
seeds: [0, 1, 2]
targets: ["evaluate@{fold}", "weighted@{fold}", "ensemble@{fold}", "seed-ensemble@{fold}",
          "soft-router@{fold}", "diagnose@{fold}", "distill"]  # distill: every student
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
