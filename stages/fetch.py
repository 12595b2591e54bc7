"""Stage ``fetch``: the 24 pinned ETH-UCY raw files into ``--out``.

Downloads from the Trajectron++ repository, or copies from ``AMEND_DATA_MIRROR``.
"""

import mlflow

from amend.data.raw import SOURCE_URL, fetch, manifest
from amend.tracking import stage_run
from stages.common import data_mirror, parse_args, tracking

if __name__ == "__main__":
    args, _ = parse_args(__doc__, "out")
    mirror = data_mirror()
    with stage_run(tracking(), "fetch", None, {}):
        fetch(args.out, mirror)
        mlflow.log_params({"source": str(mirror) if mirror else SOURCE_URL})
        mlflow.log_metric("n_files", len(manifest()))
