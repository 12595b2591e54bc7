name: beyond-hotel-s0
dvc_exp_rev: 8fea4a75ee8f29ded6bd6dd277762f08f190c693
baseline_commit: af748c629a0b34cf5eabfa446dcf731970e95379
params:
  folds:
  - hotel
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
started: '2026-12-24T13:36:01+00:00'
ended: '2026-12-24T15:15:59+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
