name: transformer-amend-eth-s0
dvc_exp_rev: d3b1e4ddc202bcef7c8b01f542bd6af8f2832dd1
baseline_commit: 083e03a2b49cfc299c598cff67ce8ead426706bc
params:
  folds:
  - eth
  backbone.name: transformer
  baselines.methods:
  - trajectron
  - contrastive
targets:
- evaluate@eth
started: '2026-12-24T10:56:38+00:00'
ended: '2026-12-24T11:36:51+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
