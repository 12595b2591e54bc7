name: transformer-amend-hotel-s0
dvc_exp_rev: f5c1f0b94de833ca320553e4d2960b36bf0d82b7
baseline_commit: c5fb35429f4e6a9e19c0aeb6edff7d0b250054cb
params:
  folds:
  - hotel
  backbone.name: transformer
  baselines.methods:
  - trajectron
  - contrastive
targets:
- evaluate@hotel
started: '2026-12-24T08:48:39+00:00'
ended: '2026-12-24T09:09:10+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
