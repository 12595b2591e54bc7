"""Stage ``fend-autoencoder@<fold>``: FEND's trajectory autoencoder (DESIGN §7, step 1),
trained by the shared loop on reconstruction error until validation stops improving, on
seeded random subsets of ``fend.autoencoder_samples`` train and val samples."""

import mlflow
import pandas as pd
import torch

from amend.config.train import train_with
from amend.data.batches import load_split
from amend.io import save_checkpoint, write_csv
from amend.models.fend import TrajectoryAutoencoder
from amend.tracking import epoch_logger, stage_run
from amend.train import fit, loss_validation
from stages.common import CHECKPOINTS, parse_args, seed_everything, tracking

if __name__ == "__main__":
    args, params = parse_args(__doc__, "fold", "data", "model", "plots")
    seed_everything(params.seed)
    model = TrajectoryAutoencoder()
    generator = torch.Generator().manual_seed(params.seed)
    n = params.fend.autoencoder_samples
    train, val = (
        split.select(torch.randperm(len(split), generator=generator)[:n])
        for split in (load_split(args.data / f"{s}.npz") for s in ("train", "val"))
    )
    train_cfg = train_with(params.train, params.fend.autoencoder_train)
    logged = params.flat() | {f"train.{k}": v for k, v in train_cfg.model_dump().items()}
    with stage_run(tracking(), "fend-autoencoder", args.fold, logged):
        curve: list[dict[str, float]] = []
        result = fit(
            model,
            train,
            train_cfg,
            validate=loss_validation(val, train_cfg.eval_batch_size),
            seed=params.seed,
            n_start=model.n_start,
            on_epoch=epoch_logger(curve),
            checkpoints=CHECKPOINTS,
        )
        save_checkpoint(args.model, result.state_dict, {})
        write_csv(args.plots, pd.DataFrame(curve))
        best = result.history[result.best_epoch - 1].val["val_loss"]
        mlflow.log_metrics({"best_epoch": result.best_epoch, "best_val_loss": best})
