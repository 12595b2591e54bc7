name: legacy-central-zara2-trajectron
dvc_exp_rev: null
baseline_commit: 002763fea4f9e0822e0118750cc412c94bc25672
params:
  data.derivative: central
  folds:
  - zara2
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/legacy-central-zara2-trajectron
  commit: 50b1808e2bd6f81f59416a56741b47903ade10b3
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
