# Table IV's forms and students tried on univ's validation before the study (docs/beyond.md):
# the weighted stage under each form; the three distill students once (under the percentile
# form's choice). reports/table4.md keeps, of each stage, the lowest validation score.
#   make grid GRID=grids/explore.yaml
# Cost on 2 CPU cores (AMD EPYC), EWTA trainings on univ's split of about 3.5 min each:
# percentile (AMEND's part for the teacher, 5 values, the seed ensemble's 2, 3 students)
# 43 min, top (5 values) 17 min, focal (6 values) 20 min.
#   make grid GRID=grids/explore.yaml ONLY="explore-focal-univ-s0"   # one of them
name: explore
experiments:
  - name: percentile
    set: {beyond.folds: [univ], beyond.weighted.form: percentile,
          beyond.distill.students: [ensemble, seed_ensemble, weighted]}
    targets: ["weighted@{fold}", "distill"]
  - {name: top, set: {beyond.folds: [univ], beyond.weighted.form: top}, targets: ["weighted@{fold}"]}
  - {name: focal, set: {beyond.folds: [univ], beyond.weighted.form: focal}, targets: ["weighted@{fold}"]}
folds: [univ]
seeds: [0]
into: ["explore"]
retries: 1
local:
  workers: 1  # each experiment trains on 2 threads: one worker per 2 cores
