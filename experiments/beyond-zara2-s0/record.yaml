name: beyond-zara2-s0
dvc_exp_rev: e4241eacf98f302cf8d6b437ece5d37573cd3580
baseline_commit: e439d31c0bebae683dca8bfa3ebf164488a58e6e
params:
  folds:
  - zara2
  beyond.folds:
  - zara2
targets:
- evaluate@zara2
- weighted@zara2
- ensemble@zara2
- seed-ensemble@zara2
- soft-router@zara2
- diagnose@zara2
- distill
started: '2026-12-24T21:53:08+00:00'
ended: '2026-12-24T22:58:53+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
