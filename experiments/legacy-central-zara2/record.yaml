name: legacy-central-zara2
dvc_exp_rev: null
baseline_commit: 360e8539ba5d8e2f05d13119412088b62a3ae65f
params:
  data.derivative: central
  folds:
  - zara2
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/legacy-central-zara2
  commit: 353dd226b9f26b2383609d43c9d408b4d62eebc7
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
