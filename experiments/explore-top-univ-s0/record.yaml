name: explore-top-univ-s0
dvc_exp_rev: cd1a3c2dd8ce1726c87773983f577901372f6b09
baseline_commit: 6289b0c19045f4c76e2970a68a7135e10ddb8f8c
params:
  folds:
  - univ
  beyond.folds:
  - univ
  beyond.weighted.form: top
targets:
- weighted@univ
started: '2026-12-24T07:03:44+00:00'
ended: '2026-12-24T07:20:48+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
