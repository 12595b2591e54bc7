name: beyond-univ-s1
dvc_exp_rev: c6fc1014a290b4cc5ad116383331db82554b165c
baseline_commit: 7812407e2eb79771d578e69ed0fb56fd3b5aafba
params:
  folds:
  - univ
  seed: 1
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
started: '2026-12-24T12:28:51+00:00'
ended: '2026-12-24T13:10:19+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
