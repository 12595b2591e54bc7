# The legacy (leaking) protocol on every fold, the whole DAG each: legacy-central-<fold>,
# each method it ran the fold's legacy source (reports/*_legacy.md).
name: legacy
experiments:
  - {name: central, set: {data.derivative: central}}
folds: [eth, hotel, univ, zara1, zara2]
into: [legacy]
