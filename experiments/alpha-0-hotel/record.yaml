name: alpha-0-hotel
dvc_exp_rev: null
baseline_commit: 98ed6a0820fb1f034aad38e0ea169d0963ac1578
params:
  expert.alpha: 0
  folds:
  - hotel
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/alpha-0-hotel
  commit: 1bbbdde9713549612cb63dd7c8f4db3025722fa8
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
