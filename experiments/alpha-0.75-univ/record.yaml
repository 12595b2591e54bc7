name: alpha-0.75-univ
dvc_exp_rev: null
baseline_commit: 18495c8318ec6d9af1b59a23a648ff31759c1b70
params:
  expert.alpha: 0.75
  folds:
  - univ
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/alpha-0.75-univ
  commit: deba0aad88afac317411fdc1c82cfc6157e720f3
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
