"""Write a trained backbone's test predictions as a prediction file ``amend.cli.score`` reads.

    python -m amend.cli.predict CHECKPOINT --fold FOLD --out PRED.npz
                                [--folds data/folds] [--batch-size 4096]

CHECKPOINT is a backbone's ``.pt`` (``models/pretrain/<fold>.pt``, a baseline's, an
expert's). The file holds ``scene``, ``frame``, ``track`` and ``pred`` (N, 20, 12, 2) in
metres in the raw files' world frame: the model's positions, in the split's frame centred
on each file's mean, plus that mean (the split's ``offset_m``), in float64 so that the
scorer takes it off again exactly. The format, and a template, for anyone's model.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from amend.data.batches import load_split
from amend.io import load_arrays, save_arrays
from amend.models.registry import load_backbone
from amend.scoring import split_keys
from amend.train import predict


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument("--fold", required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--folds", type=Path, default=Path("data/folds"))
    parser.add_argument("--batch-size", type=int, default=4096)  # train.eval_batch_size
    args = parser.parse_args()
    path = args.folds / args.fold / "test.npz"
    split = load_arrays(path)
    scenes, frames, tracks = zip(*split_keys(split), strict=True)
    pred = predict(load_backbone(args.checkpoint), load_split(path), args.batch_size)
    world = pred.numpy() + split["offset_m"][:, None, None]  # (N, K, T_pred, 2), float64
    save_arrays(
        args.out,
        {"scene": np.array(scenes), "frame": np.array(frames), "track": np.array(tracks),
         "pred": world},
    )  # fmt: skip
    print(f"wrote {len(pred)} test samples' predictions to {args.out}")


if __name__ == "__main__":
    main()
