name: legacy-central-zara1-trajectron
dvc_exp_rev: null
baseline_commit: 2b8956d7fc569af47bb0cbcc9c3ace08dc432480
params:
  data.derivative: central
  folds:
  - zara1
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/legacy-central-zara1-trajectron
  commit: d38663b2c32df4c5ae55a4b30801f5110401bd0a
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
