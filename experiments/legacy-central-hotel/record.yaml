name: legacy-central-hotel
dvc_exp_rev: null
baseline_commit: bc10a93cf7d91cd68fede838eaa03f84df8be7a5
params:
  data.derivative: central
  folds:
  - hotel
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/legacy-central-hotel
  commit: 8b62c8f9f529c46b1af3a1b81e43b2cf4c107871
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
