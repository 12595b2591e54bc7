name: seed-1-hotel
dvc_exp_rev: null
baseline_commit: 4f6b56b574264daed3a1dfaac27cf7931fd2ade5
params:
  seed: 1
  folds:
  - hotel
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/seed-1-hotel
  commit: 66b1048793ad9d43a7578a4963c515f70196c7c1
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
