name: beyond-zara1-s0
dvc_exp_rev: 2b76f1179aeb3c4830ca418a0a586093c577018c
baseline_commit: 689b793ecfb5aab482f28d2c6176fb41a09d091d
params:
  folds:
  - zara1
  beyond.folds:
  - zara1
targets:
- evaluate@zara1
- weighted@zara1
- ensemble@zara1
- seed-ensemble@zara1
- soft-router@zara1
- diagnose@zara1
- distill
started: '2026-12-24T16:53:33+00:00'
ended: '2026-12-24T19:00:43+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
