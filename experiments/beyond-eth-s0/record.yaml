name: beyond-eth-s0
dvc_exp_rev: 9cc1f0f18a88c88c8e713910d8b153e0e0f499fc
baseline_commit: 2f2a7f61b2b75fb20948f56fde445cdda47a60f7
params:
  folds:
  - eth
  beyond.folds:
  - eth
targets:
- evaluate@eth
- weighted@eth
- ensemble@eth
- seed-ensemble@eth
- soft-router@eth
- diagnose@eth
- distill
started: '2026-12-25T13:03:42+00:00'
ended: '2026-12-25T13:21:13+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
