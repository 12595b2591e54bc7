# Table IV's forms and students tried on univ's validation before the study (docs/beyond.md):
# the weighted stage under each form; the three distill students once (under the percentile
# form's choice). reports/table4.md keeps, of each stage, the lowest validation score.
#   make grid GRID=grids/explore.yaml
# Cost on 2 CPU cores: 19 EWTA trainings on univ's split (weighted 5 + 5 + 4, the seed
# ensemble's 2, the 3 students), about 5 min each: about 1.6 h.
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
