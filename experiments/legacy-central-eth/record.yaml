name: legacy-central-eth
dvc_exp_rev: null
baseline_commit: 6e05eff4bff8367bd26dec205f491d0819215951
params:
  data.derivative: central
  folds:
  - eth
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/legacy-central-eth
  commit: a88835e42c6ae098b3b5f6c2367c87a77ec4c869
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
