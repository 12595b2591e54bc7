name: legacy-central-univ
dvc_exp_rev: null
baseline_commit: 12da909a444b16ddf6937d7c3fdc8331003b5e04
params:
  data.derivative: central
  folds:
  - univ
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/legacy-central-univ
  commit: 693d4e09b7b87cb703ca55be9f11e2c7cdc65203
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
