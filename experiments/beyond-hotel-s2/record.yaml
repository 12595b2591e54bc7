name: beyond-hotel-s2
dvc_exp_rev: 79ee7821ddb440fe632cbbf3dd17f30a8a6fbec1
baseline_commit: 511d033c9ca3d583c6065c0c4a128b0699a5f7ce
params:
  folds:
  - hotel
  seed: 2
  beyond.folds:
  - hotel
targets:
- evaluate@hotel
- weighted@hotel
- ensemble@hotel
- seed-ensemble@hotel
- soft-router@hotel
- diagnose@hotel
- distill
started: '2026-12-25T07:04:40+00:00'
ended: '2026-12-25T09:03:24+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
