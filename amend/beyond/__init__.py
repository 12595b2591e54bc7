"""Table IV: long-tail methods beyond the paper, and the diagnostics of AMEND's router.

Each method is a stage of the same DAG, run on the folds of ``beyond.folds``
(docs/beyond.md): ``weighted`` (difficulty-aware backbone training), ``ensemble`` (the C
experts' hypotheses pooled and reduced to K), ``distill`` (that ensemble distilled into one
backbone), ``soft-router`` (the router on soft targets) and ``diagnose``. Every choice
(β, τ, the best epoch) is made on the validation split; the test split is read once, by the
chosen model.
"""
