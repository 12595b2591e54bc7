name: legacy-central-zara1
dvc_exp_rev: null
baseline_commit: 5e34243173b68a657b0d396b231b45332cb2cad5
params:
  data.derivative: central
  folds:
  - zara1
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/legacy-central-zara1
  commit: b158a0524a7ded7eed233adb7fac8d87fde4f762
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
