name: beyond-univ-s0
dvc_exp_rev: 7ff2b326aa84064c8d53a6f90472a7eaa5a12c43
baseline_commit: 1198caca3e3b0593c170e2e541d4793d52e2f02e
params:
  folds:
  - univ
  beyond.folds:
  - univ
targets:
- evaluate@univ
- weighted@univ
- ensemble@univ
- distill@univ
- soft-router@univ
- diagnose@univ
started: '2026-12-18T03:20:02Z'
ended: '2026-12-18T03:48:28+00:00'
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
