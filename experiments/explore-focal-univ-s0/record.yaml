name: explore-focal-univ-s0
dvc_exp_rev: 93e90ec2477f11c638908c4c809080e3290618e1
baseline_commit: 6e723489ef76c0a823d072d270d89b976763eb1f
params:
  folds:
  - univ
  beyond.folds:
  - univ
  beyond.weighted.form: focal
targets:
- weighted@univ
started: '2026-12-24T08:07:35+00:00'
ended: '2026-12-24T08:26:47+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
