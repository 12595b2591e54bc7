name: legacy-central-eth-fend
dvc_exp_rev: null
baseline_commit: 8b62c8f9f529c46b1af3a1b81e43b2cf4c107871
params:
  data.derivative: central
  folds:
  - eth
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/legacy-central-eth-fend
  commit: bfe40538a7afad38801ac9a078c9a0bb7922dd6d
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
