"""Grids of DVC experiments as tasks on a Dask cluster (``python -m amend.grid``)."""
