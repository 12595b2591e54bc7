name: init-pretrained-hotel
dvc_exp_rev: null
baseline_commit: eeadf03b1ff6753d4a0acb7a02987cdcc0a20990
params:
  expert.init: pretrained
  folds:
  - hotel
targets: null
started: null
ended: null
migrated_from:
  path: reports/experiments/init-pretrained-hotel
  commit: 39716e47bed4be01814fc0bd8f148a208cf967b7
machine:  # made before amend/kernels.py pinned torch's kernels
  kernels: before-pin
