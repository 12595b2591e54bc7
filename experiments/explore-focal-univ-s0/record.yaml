name: explore-focal-univ-s0
dvc_exp_rev: 04e75bb07864eda7ae2237151477417089698245
baseline_commit: d2660226c231e4c217633ecdfe012d282bfa9157
params:
  folds:
  - univ
  beyond.folds:
  - univ
  beyond.weighted.form: focal
targets:
- weighted@univ
started: '2026-12-24T07:22:03+00:00'
ended: '2026-12-24T07:38:44+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
