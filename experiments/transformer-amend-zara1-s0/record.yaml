name: transformer-amend-zara1-s0
dvc_exp_rev: 853e7c9a6b342fc8c5d7e9f8231ca9a3db991f82
baseline_commit: 17f7ee76fb35ca2a34baa71235bd47bc6f0b8581
params:
  folds:
  - zara1
  backbone.name: transformer
  baselines.methods:
  - trajectron
  - contrastive
targets:
- evaluate@zara1
started: '2026-12-24T09:18:44+00:00'
ended: '2026-12-24T09:44:13+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
