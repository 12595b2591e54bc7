name: alpha-0.5-hotel
dvc_exp_rev: null
baseline_commit: f650330fbd3f6158ecc4204f3e2fbed043b4b13d
params:
  folds:
  - hotel
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/alpha-0.5-hotel
  commit: 843b1048781b59dbbc699bef39c40180d6a0b958
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
