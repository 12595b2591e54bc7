name: seed-1-eth
dvc_exp_rev: null
baseline_commit: 6d62219a6a0c8c41ce53f5907b32c8e4969ee0e2
params:
  seed: 1
  folds:
  - eth
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/seed-1-eth
  commit: d56adce0fb8925bc1d4233c31bd20858627cfa1e
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
