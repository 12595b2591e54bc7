name: beyond-univ-s0
dvc_exp_rev: 18b38cde3629185cd0962645c05b7a39d13ec001
baseline_commit: 991abbe755d846eb3c1c045f5b53c4ddfb75bd72
params:
  folds:
  - univ
  beyond.folds:
  - univ
targets:
- evaluate@univ
- weighted@univ
- ensemble@univ
- seed-ensemble@univ
- soft-router@univ
- diagnose@univ
- distill
started: '2026-12-24T11:38:28+00:00'
ended: '2026-12-24T12:23:27+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
