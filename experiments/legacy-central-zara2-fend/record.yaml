name: legacy-central-zara2-fend
dvc_exp_rev: null
baseline_commit: 353dd226b9f26b2383609d43c9d408b4d62eebc7
params:
  data.derivative: central
  folds:
  - zara2
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/legacy-central-zara2-fend
  commit: 3eff0c81945cf167a47c45078bb9ae6abe2a7781
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
