name: beyond-univ-s1
dvc_exp_rev: 0d9f3ab0e4780bf587c794842d522c2c63f140f5
baseline_commit: 1198caca3e3b0593c170e2e541d4793d52e2f02e
params:
  folds:
  - univ
  seed: 1
  beyond.folds:
  - univ
targets:
- evaluate@univ
- ensemble@univ
- soft-router@univ
- diagnose@univ
started: '2026-12-18T04:17:57Z'
ended: '2026-12-18T04:20:33+00:00'
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
