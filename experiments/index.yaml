# The groups of experiment records (experiments/<name>/) that the report stage reads.
# Each record is named here at least once; the report stops on a missing, duplicate or
# unknown entry. `python -m amend.cli.record NAME --into GROUP` adds a record to a group.
#   table2: Table II's AMEND rows beside this run's
#   sweeps: {id: {key: the swept parameter, records: [...]}} for reports/sweeps.md
#   seeds:  {id: [records that differ in `seed` only]} for reports/seeds.md
#   legacy: {fold: {method: record}}: the legacy protocol's Table I, each method's
#           folds/<fold>/<method>.json and .npz taken from that record
table2:
- alpha-0-hotel
- alpha-0-univ
- alpha-0.25-hotel
- alpha-0.25-univ
- alpha-0.5-hotel
- alpha-0.5-univ
- alpha-0.75-univ
- alpha-1-hotel
- alpha-1-univ
- basis-trajectory-hotel
- basis-trajectory-univ
- init-pretrained-hotel
- init-pretrained-univ
- legacy-central-eth
- legacy-central-hotel
- legacy-central-univ
- legacy-central-zara1
- legacy-central-zara2
- n_clusters-2-univ
- n_clusters-3-univ
- n_clusters-4-univ
- n_clusters-6-univ
- seed-0-eth
- seed-0-hotel
- seed-0-univ
- seed-0-zara1
- seed-0-zara2
- seed-1-eth
- seed-1-hotel
- seed-1-univ
- seed-1-zara1
- seed-1-zara2
- seed-2-eth
- seed-2-hotel
- seed-2-univ
- seed-2-zara1
- seed-2-zara2
- transformer-amend-univ-s0
- transformer-amend-hotel-s0
- transformer-amend-zara1-s0
- transformer-amend-zara2-s0
- transformer-amend-eth-s0
sweeps:
  alpha-hotel:
    key: expert.alpha
    records:
    - alpha-0-hotel
    - alpha-0.25-hotel
    - alpha-0.5-hotel
    - alpha-1-hotel
  alpha-univ:
    key: expert.alpha
    records:
    - alpha-0-univ
    - alpha-0.25-univ
    - alpha-0.5-univ
    - alpha-0.75-univ
    - alpha-1-univ
  n_clusters-univ:
    key: cluster.n_clusters
    records:
    - n_clusters-2-univ
    - n_clusters-3-univ
    - n_clusters-4-univ
    - n_clusters-6-univ
seeds:
  eth:
  - seed-0-eth
  - seed-1-eth
  - seed-2-eth
  hotel:
  - seed-0-hotel
  - seed-1-hotel
  - seed-2-hotel
  univ:
  - seed-0-univ
  - seed-1-univ
  - seed-2-univ
  zara1:
  - seed-0-zara1
  - seed-1-zara1
  - seed-2-zara1
  zara2:
  - seed-0-zara2
  - seed-1-zara2
  - seed-2-zara2
legacy:
  eth:
    ewta: legacy-central-eth
    amend: legacy-central-eth
    contrastive: legacy-central-eth
    fend: legacy-central-eth-fend
    trajectron: legacy-central-eth-trajectron
  hotel:
    ewta: legacy-central-hotel
    amend: legacy-central-hotel
    contrastive: legacy-central-hotel
    fend: legacy-central-hotel
    trajectron: legacy-central-hotel-trajectron
  univ:
    ewta: legacy-central-univ
    amend: legacy-central-univ
    contrastive: legacy-central-univ
    fend: legacy-central-univ
    trajectron: legacy-central-univ
  zara1:
    ewta: legacy-central-zara1
    amend: legacy-central-zara1
    contrastive: legacy-central-zara1
    fend: legacy-central-zara1-fend
    trajectron: legacy-central-zara1-trajectron
  zara2:
    ewta: legacy-central-zara2
    amend: legacy-central-zara2
    contrastive: legacy-central-zara2
    fend: legacy-central-zara2-fend
    trajectron: legacy-central-zara2-trajectron
beyond:
  univ:
  - beyond-univ-s0
  - beyond-univ-s1
  - beyond-univ-s2
  hotel:
  - beyond-hotel-s0
  - beyond-hotel-s1
  - beyond-hotel-s2
  zara1:
  - beyond-zara1-s0
  zara2:
  - beyond-zara2-s0
  eth:
  - beyond-eth-s0
explore:
- explore-percentile-univ-s0
- explore-top-univ-s0
- explore-focal-univ-s0
