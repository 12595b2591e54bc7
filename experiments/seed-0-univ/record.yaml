name: seed-0-univ
dvc_exp_rev: null
baseline_commit: 95b3568a65f1fbcf97376c860fb2c62b31f6fe8d
params:
  folds:
  - univ
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/seed-0-univ
  commit: b453e8f8619989272f4acb0abeb342e69db24dd2
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
