name: basis-trajectory-hotel
dvc_exp_rev: null
baseline_commit: 1bbbdde9713549612cb63dd7c8f4db3025722fa8
params:
  cluster.basis: trajectory
  folds:
  - hotel
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/basis-trajectory-hotel
  commit: 7088e2fed4cb4b08b9955c1a74d1d5149ed7a2a7
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
