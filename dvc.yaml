stages:
  fetch:
    cmd: python -m stages.fetch --out data/raw
    deps:
      - stages/fetch.py
      - amend/data/raw.py
      - amend/data/eth_ucy.sha256
    outs:
      - data/raw

  fold-split:
    foreach: ${folds}
    do:
      cmd: python -m stages.fold_split --fold ${item} --raw data/raw --out data/folds/${item}
      deps:
        - data/raw
        - stages/fold_split.py
        - amend/data
      params:
        - data.min_history
        - data.radius_m
        - data.derivative
        - data.rotate_heading
        - data.heading_min_speed_mps
      outs:
        - data/folds/${item}
