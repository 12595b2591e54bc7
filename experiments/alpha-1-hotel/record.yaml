name: alpha-1-hotel
dvc_exp_rev: null
baseline_commit: 843b1048781b59dbbc699bef39c40180d6a0b958
params:
  expert.alpha: 1
  folds:
  - hotel
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/alpha-1-hotel
  commit: 98ed6a0820fb1f034aad38e0ea169d0963ac1578
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
