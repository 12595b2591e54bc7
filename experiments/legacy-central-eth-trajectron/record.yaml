name: legacy-central-eth-trajectron
dvc_exp_rev: null
baseline_commit: 2b5957ace8393f4de99772b81a9429e071afe2ab
params:
  data.derivative: central
  folds:
  - eth
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/legacy-central-eth-trajectron
  commit: 9d3a719e489f61d95e371be466b9713a667cd430
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
