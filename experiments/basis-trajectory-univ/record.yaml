name: basis-trajectory-univ
dvc_exp_rev: null
baseline_commit: 6c8fca47430a85d7b2054ecc2b18c244f9b23f81
params:
  cluster.basis: trajectory
  folds:
  - univ
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/basis-trajectory-univ
  commit: ab93896ac16110950523bdf013ba7269c0f7d6d0
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
