name: seed-0-zara1
dvc_exp_rev: null
baseline_commit: af0a61a8dd5ddfdaabd25925cf500bc9b1ca34e9
params:
  folds:
  - zara1
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/seed-0-zara1
  commit: c0b3017319d8985d27f92a16df1a3abc479357d0
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
