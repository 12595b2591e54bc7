name: transformer-amend-zara2-s0
dvc_exp_rev: 233d2556421c603016d8434222148e0e87ed53c6
baseline_commit: 039eb46a7ec04684519a439195b567e88f936a5e
params:
  folds:
  - zara2
  backbone.name: transformer
  baselines.methods:
  - trajectron
  - contrastive
targets:
- evaluate@zara2
started: '2026-12-24T09:53:11+00:00'
ended: '2026-12-24T10:15:19+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
