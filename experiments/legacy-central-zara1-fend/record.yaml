name: legacy-central-zara1-fend
dvc_exp_rev: null
baseline_commit: 8625cfdf81d2b4016f52df8ee82d614807df039a
params:
  data.derivative: central
  folds:
  - zara1
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/legacy-central-zara1-fend
  commit: 87d7ed8b8e7b20b67238c366aac9e03733826302
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
