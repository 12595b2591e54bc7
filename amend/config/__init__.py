"""The typed, validated view of ``params.yaml``: one module per section (``train.py`` is
the ``train`` section), so a stage's code depends on the sections it reads alone."""
