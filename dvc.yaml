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
        - amend/io.py
        - amend/data/__init__.py
        - amend/data/raw.py
        - amend/data/folds.py
        - amend/data/difficulty.py
        - amend/data/geometry.py
      params:
        - data.min_history
        - data.radius_m
        - data.derivative
        - data.rotate_heading
        - data.heading_min_speed_mps
      outs:
        - data/folds/${item}

  pretrain:
    foreach: ${folds}
    do:
      cmd: >-
        python -m stages.pretrain --fold ${item} --data data/folds/${item}
        --model models/pretrain/${item}.pt --metrics metrics/folds/${item}.json
        --plots plots/pretrain/${item}.csv
      deps:
        - data/folds/${item}
        - stages/pretrain.py
        - amend/data/batches.py
        - amend/models
        - amend/losses.py
        - amend/train.py
        - amend/metrics.py
        - amend/io.py
      params:
        - seed
        - data.augment_rotation_deg
        - backbone
        - train
      outs:
        - models/pretrain/${item}.pt
      metrics:
        - metrics/folds/${item}.json:
            cache: false
      plots:
        - plots/pretrain/${item}.csv:
            cache: false
            x: epoch
            y: val_fde

  report:
    # Always runs (cheap), so the summary reaches MLflow even when every upstream stage
    # was restored from DVC's run cache.
    always_changed: true
    cmd: python -m stages.report --folds metrics/folds --summary metrics/summary.json --reports reports
    deps:
      - metrics/folds
      - stages/report.py
      - amend/report.py
      - amend/io.py
    params:
      - folds
      - data.derivative
    metrics:
      - metrics/summary.json:
          cache: false
    outs:
      - reports/table1.md:
          cache: false
      - reports/table1.csv:
          cache: false
