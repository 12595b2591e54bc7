# AMEND over the second backbone, the Transformer, on the five folds, seed 0
# (docs/method.md "Adding a backbone"): reports/table2.md's rows of backbone.name
# transformer. Its pretraining writes metrics/folds/<fold>/transformer.json, the file of
# the Table I baseline of the same name, so the baseline stays out of these experiments.
#   make grid GRID=grids/transformer.yaml
# Cost on 2 CPU cores (AMD EPYC), per fold its pretraining, 3 experts side by side and the
# router: univ 13 min, hotel 29, zara1 35, zara2 31, eth 53 (its training split is the
# largest): about 2.7 h.
#   make grid GRID=grids/transformer.yaml ONLY="transformer-amend-eth-s0"   # one fold
name: transformer
experiments:
  - name: amend
    set: {backbone.name: transformer, baselines.methods: [trajectron, contrastive]}
folds: [eth, hotel, univ, zara1, zara2]
seeds: [0]
targets: ["evaluate@{fold}"]
into: ["table2"]
retries: 1
local:
  workers: 1  # each experiment trains on 2 threads: one worker per 2 cores
