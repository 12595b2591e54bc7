name: beyond-hotel-s1
dvc_exp_rev: 09db27a9dd2cb06754426f619251197423032ede
baseline_commit: e70772e3397aec9000423a248a9abad7ab6ce77f
params:
  folds:
  - hotel
  seed: 1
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
started: '2026-12-25T04:11:00+00:00'
ended: '2026-12-25T05:07:47+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
