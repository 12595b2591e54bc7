"""One thin script per DVC stage (``python -m stages.<name>``). Importing this package
imports ``amend`` first, which pins torch's CPU kernels (amend/kernels.py) before a
script's own imports load torch."""

import amend  # noqa: F401
