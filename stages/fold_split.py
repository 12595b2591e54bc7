"""Stage ``fold-split@<fold>``: train/val/test arrays and ``test_index.csv`` of a fold."""

import logging

import mlflow
import pandas as pd

from amend.data import T_HIST
from amend.data.folds import build_split
from amend.data.raw import SCENES, split_files
from amend.io import save_arrays, write_csv
from amend.tracking import stage_run
from stages.common import parse_args, tracking

if __name__ == "__main__":
    args, params = parse_args(__doc__, "fold", "raw", "out")
    if params.data.derivative == "central":
        logging.warning("data.derivative=central: legacy protocol, inputs leak the future")
    with stage_run(tracking(), "fold-split", args.fold, params.flat()):
        for split in ("train", "val", "test"):
            files = [(scene, args.raw / name) for scene, name in split_files(args.fold, split)]
            history = T_HIST if split == "test" else params.data.min_history
            samples = build_split(files, params.data, history)
            save_arrays(args.out / f"{split}.npz", samples)
            difficulty = pd.Series(samples["difficulty"])
            mlflow.log_metrics(
                {
                    f"{split}.n_samples": len(difficulty),
                    f"{split}.n_neighbour_pairs": len(samples["nbr_sample"]),
                    f"{split}.difficulty_mean": difficulty.mean(),
                    f"{split}.difficulty_p95": difficulty.quantile(0.95),
                    f"{split}.difficulty_max": difficulty.max(),
                }
            )
        index = pd.DataFrame(
            {
                "scene": [SCENES[i] for i in samples["scene"]],
                "frame": samples["frame"],
                "track": samples["track"],
                "difficulty": samples["difficulty"],
            }
        )
        write_csv(args.out / "test_index.csv", index)
