name: explore-percentile-univ-s0
dvc_exp_rev: 608b399f285b859b1802022bf619ceb55a69ee41
baseline_commit: 9694c74581e420d6d470876787b3ef79315f0bfb
params:
  folds:
  - univ
  beyond.folds:
  - univ
targets:
- weighted@univ
- distill@univ-ensemble
- distill@univ-seed_ensemble
- distill@univ-weighted
started: '2026-12-24T06:18:59+00:00'
ended: '2026-12-24T07:02:20+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
