name: beyond-univ-s2
dvc_exp_rev: 5560d8a580bd5dc4b2e52ea18b6a9bc3754a9e9e
baseline_commit: 231fb9d4bfe8d1d64a76b5d444770fb587c3eab1
params:
  folds:
  - univ
  seed: 2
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
started: '2026-12-24T15:20:54+00:00'
ended: '2026-12-24T15:59:59+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
