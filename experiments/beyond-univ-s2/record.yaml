name: beyond-univ-s2
dvc_exp_rev: f76cffdf89b49780d79f1944c5cafb61f2bdde77
baseline_commit: a35fc7bcce66fbc1e548d3bc3cee74ef131ddcd6
params:
  folds:
  - univ
  seed: 2
  beyond.folds:
  - univ
  beyond.weighted.gammas:
  - 0.0
  - 0.5
  - 1.0
  - 2.0
  - 4.0
  - 8.0
  - 16.0
targets:
- evaluate@univ
- weighted@univ
- ensemble@univ
- seed-ensemble@univ
- soft-router@univ
- diagnose@univ
- distill
started: '2026-12-24T19:49:19+00:00'
ended: '2026-12-24T20:32:42+00:00'
machine:
  cpu: AMD EPYC
  kernels: pinned
  torch: 2.13.0+cpu
