name: legacy-central-hotel-trajectron
dvc_exp_rev: null
baseline_commit: 4f1862dc68fce51592a86b492c8bf5572876fed6
params:
  data.derivative: central
  folds:
  - hotel
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/legacy-central-hotel-trajectron
  commit: 481051530289ff9290e50d4d3fdf892a392a9d5b
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
