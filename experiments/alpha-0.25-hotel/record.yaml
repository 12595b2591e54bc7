name: alpha-0.25-hotel
dvc_exp_rev: null
baseline_commit: 7088e2fed4cb4b08b9955c1a74d1d5149ed7a2a7
params:
  expert.alpha: 0.25
  folds:
  - hotel
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/alpha-0.25-hotel
  commit: 1e5bc5599364c4b55559ed9ecba11fc4b10d2c7d
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
