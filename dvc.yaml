stages:
  fetch:
    cmd: python -m stages.fetch --out data/raw
    deps:
      - amend/__init__.py
      - amend/config/__init__.py
      - amend/config/core.py
      - amend/config/stage.py
      - amend/config/tracking.py
      - amend/data/__init__.py
      - amend/data/eth_ucy.sha256
      - amend/data/raw.py
      - amend/errors.py
      - amend/kernels.py
      - amend/tracking.py
      - stages/__init__.py
      - stages/common.py
      - stages/fetch.py
    outs:
      - data/raw

  fold-split:
    foreach: ${folds}
    do:
      cmd: python -m stages.fold_split --fold ${item} --raw data/raw --out data/folds/${item}
      deps:
        - data/raw
        - amend/__init__.py
        - amend/config/__init__.py
        - amend/config/core.py
        - amend/config/data.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/data/__init__.py
        - amend/data/difficulty.py
        - amend/data/eth_ucy.sha256
        - amend/data/folds.py
        - amend/data/geometry.py
        - amend/data/raw.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/tracking.py
        - stages/__init__.py
        - stages/common.py
        - stages/fold_split.py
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
        --model models/pretrain/${item}.pt --metrics metrics/folds/${item}/${backbone.name}.json
        --errors metrics/folds/${item}/${backbone.name}.npz --plots plots/pretrain/${item}.csv
      deps:
        - data/folds/${item}
        - amend/__init__.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/core.py
        - amend/config/data.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/encoder.py
        - amend/models/registry.py
        - amend/pipeline.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/pretrain.py
        - amend/models/${backbone.name}.py
      params:
        - seed
        - data.augment_rotation_deg
        - backbone
        - backbones.${backbone.name}
        - train
      outs:
        - models/pretrain/${item}.pt
        - metrics/folds/${item}/${backbone.name}.npz:
            cache: false
      metrics:
        - metrics/folds/${item}/${backbone.name}.json:
            cache: false
      plots:
        - plots/pretrain/${item}.csv:
            cache: false
            x: epoch
            y: val_fde

  baseline:
    matrix:
      fold: ${folds}
      method: ${baselines.methods}
    cmd: >-
      python -m stages.baseline --fold ${item.fold} --method ${item.method}
      --data data/folds/${item.fold} --model models/baseline/${item.fold}/${item.method}.pt
      --metrics metrics/folds/${item.fold}/${item.method}.json
      --errors metrics/folds/${item.fold}/${item.method}.npz
      --plots plots/baseline/${item.fold}/${item.method}.csv
    deps:
      - data/folds/${item.fold}
      - amend/__init__.py
      - amend/config/__init__.py
      - amend/config/backbone.py
      - amend/config/backbones.py
      - amend/config/baselines.py
      - amend/config/core.py
      - amend/config/data.py
      - amend/config/stage.py
      - amend/config/tracking.py
      - amend/config/train.py
      - amend/data/__init__.py
      - amend/data/batches.py
      - amend/errors.py
      - amend/io.py
      - amend/kernels.py
      - amend/losses.py
      - amend/metrics.py
      - amend/models/__init__.py
      - amend/models/encoder.py
      - amend/models/ewta.py
      - amend/models/registry.py
      - amend/pipeline.py
      - amend/tracking.py
      - amend/train.py
      - stages/__init__.py
      - stages/baseline.py
      - stages/common.py
      - amend/models/${item.method}.py
    params:
      - seed
      - data.augment_rotation_deg
      - backbone.n_hypotheses
      - backbone.dropout
      - backbones.${item.method}
      - train
      - baselines.train.${item.method}
    outs:
      - models/baseline/${item.fold}/${item.method}.pt
      - metrics/folds/${item.fold}/${item.method}.npz:
          cache: false
    metrics:
      - metrics/folds/${item.fold}/${item.method}.json:
          cache: false
    plots:
      - plots/baseline/${item.fold}/${item.method}.csv:
          cache: false
          x: epoch
          y: val_fde

  fend-autoencoder:
    foreach: ${folds}
    do:
      cmd: >-
        python -m stages.fend_autoencoder --fold ${item} --data data/folds/${item}
        --model models/fend/${item}/autoencoder.pt --plots plots/fend/${item}/autoencoder.csv
      deps:
        - data/folds/${item}
        - amend/__init__.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/core.py
        - amend/config/fend.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/contrastive.py
        - amend/models/encoder.py
        - amend/models/ewta.py
        - amend/models/fend.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/fend_autoencoder.py
      params:
        - seed
        - train
        - fend.autoencoder_samples
        - fend.autoencoder_train
      outs:
        - models/fend/${item}/autoencoder.pt
      plots:
        - plots/fend/${item}/autoencoder.csv:
            cache: false
            x: epoch
            y: val_loss

  fend-classes:
    foreach: ${folds}
    do:
      cmd: >-
        python -m stages.fend_classes --fold ${item} --data data/folds/${item}
        --autoencoder models/fend/${item}/autoencoder.pt --out models/fend/${item}/classes.npz
        --metrics metrics/fend/${item}.json
      deps:
        - data/folds/${item}
        - models/fend/${item}/autoencoder.pt
        - amend/__init__.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/core.py
        - amend/config/fend.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/contrastive.py
        - amend/models/encoder.py
        - amend/models/ewta.py
        - amend/models/fend.py
        - amend/moe/__init__.py
        - amend/moe/clustering.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/fend_classes.py
      params:
        - seed
        - train.eval_batch_size
        - fend.granularities
        - fend.n_init
      outs:
        - models/fend/${item}/classes.npz
      metrics:
        - metrics/fend/${item}.json:
            cache: false

  fend:
    foreach: ${folds}
    do:
      cmd: >-
        python -m stages.fend --fold ${item} --data data/folds/${item}
        --classes models/fend/${item}/classes.npz --model models/fend/${item}/fend.pt
        --metrics metrics/folds/${item}/fend.json --errors metrics/folds/${item}/fend.npz
        --plots plots/fend/${item}/fend.csv
      deps:
        - data/folds/${item}
        - models/fend/${item}/classes.npz
        - amend/__init__.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/core.py
        - amend/config/data.py
        - amend/config/fend.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/contrastive.py
        - amend/models/encoder.py
        - amend/models/ewta.py
        - amend/models/fend.py
        - amend/models/registry.py
        - amend/pipeline.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/fend.py
      params:
        - seed
        - data.augment_rotation_deg
        - backbone.n_hypotheses
        - backbone.dropout
        - backbones.fend
        - train
        - fend.epochs
        - fend.train
      outs:
        - models/fend/${item}/fend.pt
        - metrics/folds/${item}/fend.npz:
            cache: false
      metrics:
        - metrics/folds/${item}/fend.json:
            cache: false
      plots:
        - plots/fend/${item}/fend.csv:
            cache: false
            x: epoch
            y: val_fde

  cluster:
    foreach: ${folds}
    do:
      cmd: >-
        python -m stages.cluster --fold ${item} --data data/folds/${item}
        --pretrained models/pretrain/${item}.pt --out models/cluster/${item}.npz
        --metrics metrics/cluster/${item}.json --plots plots/cluster/${item}
      deps:
        - data/folds/${item}
        - models/pretrain/${item}.pt
        - amend/__init__.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/cluster.py
        - amend/config/core.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/figures.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/encoder.py
        - amend/models/registry.py
        - amend/moe/__init__.py
        - amend/moe/clustering.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/cluster.py
        - stages/common.py
        - amend/models/${backbone.name}.py
      params:
        - seed
        - cluster
        - train.eval_batch_size
      outs:
        - models/cluster/${item}.npz
      metrics:
        - metrics/cluster/${item}.json:
            cache: false
      plots:
        - plots/cluster/${item}:
            cache: false

  experts:
    foreach: ${folds}
    do:
      cmd: >-
        python -m stages.experts --fold ${item} --data data/folds/${item}
        --pretrained models/pretrain/${item}.pt --clusters models/cluster/${item}.npz
        --out models/experts/${item} --metrics metrics/experts/${item}.json
        --plots plots/experts/${item}
      deps:
        - data/folds/${item}
        - models/pretrain/${item}.pt
        - models/cluster/${item}.npz
        - amend/__init__.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/cluster.py
        - amend/config/core.py
        - amend/config/data.py
        - amend/config/expert.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/encoder.py
        - amend/models/registry.py
        - amend/moe/__init__.py
        - amend/moe/experts.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/experts.py
        - amend/models/${backbone.name}.py
      params:
        - seed
        - data.augment_rotation_deg
        - backbone
        - backbones.${backbone.name}
        - train
        - cluster.n_clusters
        - expert
      outs:
        - models/experts/${item}
      metrics:
        - metrics/experts/${item}.json:
            cache: false
      plots:
        - plots/experts/${item}:
            cache: false
            x: epoch
            y: val_fde

  rank:
    foreach: ${folds}
    do:
      cmd: >-
        python -m stages.rank --fold ${item} --data data/folds/${item}
        --experts models/experts/${item} --clusters models/cluster/${item}.npz
        --out models/rank/${item}.npz --metrics metrics/rank/${item}.json
      deps:
        - data/folds/${item}
        - models/experts/${item}
        - models/cluster/${item}.npz
        - amend/__init__.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/cluster.py
        - amend/config/core.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/encoder.py
        - amend/models/registry.py
        - amend/moe/__init__.py
        - amend/moe/experts.py
        - amend/moe/ranking.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/rank.py
        - amend/models/${backbone.name}.py
      params:
        - seed
        - cluster.n_clusters
        - train.eval_batch_size
      outs:
        - models/rank/${item}.npz
      metrics:
        - metrics/rank/${item}.json:
            cache: false

  router:
    foreach: ${folds}
    do:
      cmd: >-
        python -m stages.router --fold ${item} --data data/folds/${item}
        --pretrained models/pretrain/${item}.pt --ranking models/rank/${item}.npz
        --out models/router/${item}.pt --metrics metrics/router/${item}.json
        --plots plots/router/${item}.csv
      deps:
        - data/folds/${item}
        - models/pretrain/${item}.pt
        - models/rank/${item}.npz
        - amend/__init__.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/cluster.py
        - amend/config/core.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/encoder.py
        - amend/models/registry.py
        - amend/moe/__init__.py
        - amend/moe/router.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/router.py
        - amend/models/${backbone.name}.py
      params:
        - seed
        - train
        - cluster.n_clusters
      outs:
        - models/router/${item}.pt
      metrics:
        - metrics/router/${item}.json:
            cache: false
      plots:
        - plots/router/${item}.csv:
            cache: false
            x: epoch
            y: val_accuracy

  evaluate:
    foreach: ${folds}
    do:
      cmd: >-
        python -m stages.evaluate --fold ${item} --data data/folds/${item}
        --pretrained models/pretrain/${item}.pt --clusters models/cluster/${item}.npz
        --experts models/experts/${item} --router models/router/${item}.pt
        --metrics metrics/folds/${item}/amend.json --val_metrics metrics/val/${item}.json
        --errors metrics/folds/${item}/amend.npz --matrix metrics/expert_cluster/${item}.csv
      deps:
        - data/folds/${item}
        - models/pretrain/${item}.pt
        - models/cluster/${item}.npz
        - models/experts/${item}
        - models/router/${item}.pt
        - amend/__init__.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/cluster.py
        - amend/config/core.py
        - amend/config/route.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/encoder.py
        - amend/models/registry.py
        - amend/moe/__init__.py
        - amend/moe/clustering.py
        - amend/moe/evaluation.py
        - amend/moe/experts.py
        - amend/moe/ranking.py
        - amend/moe/router.py
        - amend/moe/routing.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/evaluate.py
        - amend/models/${backbone.name}.py
      params:
        - seed
        - cluster.n_clusters
        - route
        - train.eval_batch_size
      metrics:
        - metrics/folds/${item}/amend.json:
            cache: false
        - metrics/val/${item}.json:
            cache: false
      outs:
        - metrics/expert_cluster/${item}.csv:
            cache: false
        - metrics/folds/${item}/amend.npz:
            cache: false

  # Table IV and the router diagnostics (docs/beyond.md): stages of beyond.folds only
  weighted:
    foreach: ${beyond.folds}
    do:
      cmd: >-
        python -m stages.weighted --fold ${item} --data data/folds/${item}
        --pretrained models/pretrain/${item}.pt --model models/weighted/${item}.pt --metrics metrics/folds/${item}/weighted.json
        --errors metrics/folds/${item}/weighted.npz --choice metrics/beyond/${item}/weighted.json
        --plots plots/weighted/${item}
      deps:
        - data/folds/${item}
        - models/pretrain/${item}.pt
        - amend/__init__.py
        - amend/beyond/__init__.py
        - amend/beyond/select.py
        - amend/beyond/weighting.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/beyond.py
        - amend/config/core.py
        - amend/config/data.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/encoder.py
        - amend/models/registry.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/weighted.py
        - amend/models/${backbone.name}.py
      params:
        - seed
        - data.augment_rotation_deg
        - backbone
        - backbones.${backbone.name}
        - train
        - beyond.weighted
      outs:
        - models/weighted/${item}.pt
        - metrics/folds/${item}/weighted.npz:
            cache: false
      metrics:
        - metrics/folds/${item}/weighted.json:
            cache: false
        - metrics/beyond/${item}/weighted.json:
            cache: false
      plots:
        - plots/weighted/${item}:
            cache: false

  ensemble:
    foreach: ${beyond.folds}
    do:
      cmd: >-
        python -m stages.ensemble --fold ${item} --data data/folds/${item}
        --experts models/experts/${item} --teacher models/ensemble/${item}.npz
        --metrics metrics/folds/${item}/ensemble.json --errors metrics/folds/${item}/ensemble.npz
      deps:
        - data/folds/${item}
        - models/experts/${item}
        - amend/__init__.py
        - amend/beyond/__init__.py
        - amend/beyond/ensemble.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/beyond.py
        - amend/config/cluster.py
        - amend/config/core.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/encoder.py
        - amend/models/ewta.py
        - amend/models/registry.py
        - amend/moe/__init__.py
        - amend/moe/experts.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/ensemble.py
      params:
        - seed
        - cluster.n_clusters
        - backbone.n_hypotheses
        - train.eval_batch_size
        - beyond.ensemble
      outs:
        - models/ensemble/${item}.npz
        - metrics/folds/${item}/ensemble.npz:
            cache: false
      metrics:
        - metrics/folds/${item}/ensemble.json:
            cache: false

  seed-ensemble:
    foreach: ${beyond.folds}
    do:
      cmd: >-
        python -m stages.seed_ensemble --fold ${item} --data data/folds/${item}
        --pretrained models/pretrain/${item}.pt --models models/seed_ensemble/${item}
        --teacher models/seed_ensemble/${item}.npz
        --metrics metrics/folds/${item}/seed_ensemble.json
        --errors metrics/folds/${item}/seed_ensemble.npz --plots plots/seed_ensemble/${item}
      deps:
        - data/folds/${item}
        - models/pretrain/${item}.pt
        - amend/__init__.py
        - amend/beyond/__init__.py
        - amend/beyond/ensemble.py
        - amend/beyond/weighting.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/beyond.py
        - amend/config/core.py
        - amend/config/data.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/encoder.py
        - amend/models/registry.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/seed_ensemble.py
        - amend/models/${backbone.name}.py
      params:
        - seed
        - data.augment_rotation_deg
        - backbone
        - backbones.${backbone.name}
        - train
        - beyond.ensemble.iterations
        - beyond.seed_ensemble
      outs:
        - models/seed_ensemble/${item}
        - models/seed_ensemble/${item}.npz
        - metrics/folds/${item}/seed_ensemble.npz:
            cache: false
      metrics:
        - metrics/folds/${item}/seed_ensemble.json:
            cache: false
      plots:
        - plots/seed_ensemble/${item}:
            cache: false

  distill:
    matrix:
      fold: ${beyond.folds}
      student: ${beyond.distill.students}
    cmd: >-
      python -m stages.distill --fold ${item.fold} --method ${item.student}
      --data data/folds/${item.fold} --ensemble models/ensemble/${item.fold}.npz
      --seeds models/seed_ensemble/${item.fold}.npz --choice metrics/beyond/${item.fold}/weighted.json
      --model models/distill/${item.fold}/${item.student}.pt
      --metrics metrics/folds/${item.fold}/distilled_${item.student}.json
      --errors metrics/folds/${item.fold}/distilled_${item.student}.npz
      --score metrics/beyond/${item.fold}/distilled_${item.student}.json
      --plots plots/distill/${item.fold}/${item.student}.csv
    deps:
      - data/folds/${item.fold}
      - models/ensemble/${item.fold}.npz
      - models/seed_ensemble/${item.fold}.npz
      - metrics/beyond/${item.fold}/weighted.json
      - amend/__init__.py
      - amend/beyond/__init__.py
      - amend/beyond/ensemble.py
      - amend/beyond/select.py
      - amend/beyond/weighting.py
      - amend/config/__init__.py
      - amend/config/backbone.py
      - amend/config/backbones.py
      - amend/config/beyond.py
      - amend/config/core.py
      - amend/config/data.py
      - amend/config/stage.py
      - amend/config/tracking.py
      - amend/config/train.py
      - amend/data/__init__.py
      - amend/data/batches.py
      - amend/errors.py
      - amend/io.py
      - amend/kernels.py
      - amend/losses.py
      - amend/metrics.py
      - amend/models/__init__.py
      - amend/models/encoder.py
      - amend/models/ewta.py
      - amend/models/registry.py
      - amend/pipeline.py
      - amend/tracking.py
      - amend/train.py
      - stages/__init__.py
      - stages/common.py
      - stages/distill.py
    params:
      - seed
      - data.augment_rotation_deg
      - backbone
      - backbones.ewta
      - train
      - beyond.weighted
      - beyond.distill.weight
    outs:
      - models/distill/${item.fold}/${item.student}.pt
      - metrics/folds/${item.fold}/distilled_${item.student}.npz:
          cache: false
    metrics:
      - metrics/folds/${item.fold}/distilled_${item.student}.json:
          cache: false
      - metrics/beyond/${item.fold}/distilled_${item.student}.json:
          cache: false
    plots:
      - plots/distill/${item.fold}/${item.student}.csv:
          cache: false
          x: epoch
          y: val_fde

  soft-router:
    foreach: ${beyond.folds}
    do:
      cmd: >-
        python -m stages.soft_router --fold ${item} --data data/folds/${item}
        --pretrained models/pretrain/${item}.pt --experts models/experts/${item}
        --ranking models/rank/${item}.npz --out models/soft_router/${item}.pt
        --metrics metrics/folds/${item}/soft_router.json
        --errors metrics/folds/${item}/soft_router.npz
        --choice metrics/beyond/${item}/soft_router.json --plots plots/soft_router/${item}
      deps:
        - data/folds/${item}
        - models/pretrain/${item}.pt
        - models/experts/${item}
        - models/rank/${item}.npz
        - amend/__init__.py
        - amend/beyond/__init__.py
        - amend/beyond/routing.py
        - amend/beyond/select.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/beyond.py
        - amend/config/cluster.py
        - amend/config/core.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/encoder.py
        - amend/models/registry.py
        - amend/moe/__init__.py
        - amend/moe/experts.py
        - amend/moe/ranking.py
        - amend/moe/router.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/soft_router.py
        - amend/models/${backbone.name}.py
      params:
        - seed
        - train
        - cluster.n_clusters
        - beyond.soft_router
      outs:
        - models/soft_router/${item}.pt
        - metrics/folds/${item}/soft_router.npz:
            cache: false
      metrics:
        - metrics/folds/${item}/soft_router.json:
            cache: false
        - metrics/beyond/${item}/soft_router.json:
            cache: false
      plots:
        - plots/soft_router/${item}:
            cache: false

  diagnose:
    foreach: ${beyond.folds}
    do:
      cmd: >-
        python -m stages.diagnose --fold ${item} --data data/folds/${item}
        --pretrained models/pretrain/${item}.pt --clusters models/cluster/${item}.npz
        --ranking models/rank/${item}.npz --metrics metrics/beyond/${item}/diagnose.json
        --labels metrics/beyond/${item}/labels.npz
      deps:
        - data/folds/${item}
        - models/pretrain/${item}.pt
        - models/cluster/${item}.npz
        - models/rank/${item}.npz
        - amend/__init__.py
        - amend/beyond/__init__.py
        - amend/beyond/diagnostics.py
        - amend/config/__init__.py
        - amend/config/backbone.py
        - amend/config/backbones.py
        - amend/config/cluster.py
        - amend/config/core.py
        - amend/config/stage.py
        - amend/config/tracking.py
        - amend/config/train.py
        - amend/data/__init__.py
        - amend/data/batches.py
        - amend/errors.py
        - amend/io.py
        - amend/kernels.py
        - amend/losses.py
        - amend/metrics.py
        - amend/models/__init__.py
        - amend/models/encoder.py
        - amend/models/registry.py
        - amend/moe/__init__.py
        - amend/moe/clustering.py
        - amend/tracking.py
        - amend/train.py
        - stages/__init__.py
        - stages/common.py
        - stages/diagnose.py
        - amend/models/${backbone.name}.py
      params:
        - seed
        - train.eval_batch_size
        - cluster.n_clusters
      outs:
        - metrics/beyond/${item}/labels.npz:
            cache: false
      metrics:
        - metrics/beyond/${item}/diagnose.json:
            cache: false

  report:
    # Always runs (cheap), so the summary reaches MLflow even when every upstream stage
    # was restored from DVC's run cache.
    always_changed: true
    cmd: >-
      python -m stages.report --folds metrics/folds --matrices metrics/expert_cluster
      --experiments experiments --plots plots --costs metrics/inference_cost.json
      --summary metrics/summary.json
      --reports reports
    deps:
      - metrics/folds
      - metrics/expert_cluster
      - experiments
      - plots
      - metrics/inference_cost.json
      - amend/__init__.py
      - amend/beyond/__init__.py
      - amend/beyond/diagnostics.py
      - amend/config/__init__.py
      - amend/config/backbone.py
      - amend/config/backbones.py
      - amend/config/cluster.py
      - amend/config/core.py
      - amend/config/data.py
      - amend/config/expert.py
      - amend/config/route.py
      - amend/config/stage.py
      - amend/config/tracking.py
      - amend/config/train.py
      - amend/data/__init__.py
      - amend/data/batches.py
      - amend/errors.py
      - amend/figures.py
      - amend/io.py
      - amend/kernels.py
      - amend/metrics.py
      - amend/moe/__init__.py
      - amend/moe/ranking.py
      - amend/records.py
      - amend/report/__init__.py
      - amend/report/beyond.py
      - amend/report/common.py
      - amend/report/intervals.py
      - amend/report/long.py
      - amend/report/pages.py
      - amend/report/run.py
      - amend/report/studies.py
      - amend/report/tables.py
      - amend/report/timings.py
      - amend/tracking.py
      - amend/train.py
      - stages/__init__.py
      - stages/common.py
      - stages/report.py
    params:
      - folds
      - seed
      - data.derivative
      - backbone.name
      - backbones
      - cluster
      - expert
      - route
    metrics:
      - metrics/summary.json:
          cache: false
    outs:
      # every page and figure of amend.report.pages, and table1.csv
      - reports:
          cache: false
