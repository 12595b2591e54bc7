name: transformer-amend-univ-s0
dvc_exp_rev: ece7eba5d9ffaa32712d9463640b097441000feb
baseline_commit: d67a73d530dcf77aba87cd2959281c563e562e54
params:
  folds:
  - univ
  backbone.name: transformer
  baselines.methods:
  - trajectron
  - contrastive
targets:
- evaluate@univ
started: '2026-12-24T08:27:50+00:00'
ended: '2026-12-24T08:40:43+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
