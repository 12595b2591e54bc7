name: seed-2-zara2
dvc_exp_rev: null
baseline_commit: 6105457fda3e9849153019ce8ad2f232d126740a
params:
  seed: 2
  folds:
  - zara2
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/seed-2-zara2
  commit: 6c8fca47430a85d7b2054ecc2b18c244f9b23f81
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
