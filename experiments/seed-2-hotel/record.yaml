name: seed-2-hotel
dvc_exp_rev: null
baseline_commit: 66b1048793ad9d43a7578a4963c515f70196c7c1
params:
  seed: 2
  folds:
  - hotel
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/seed-2-hotel
  commit: 930642c0060448a4c2dfa00f61036e62488a7573
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
