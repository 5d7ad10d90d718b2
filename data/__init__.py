"""The project's data, installed as the package ``solver.data`` (``pyproject.toml`` maps it
onto this folder) and found with :func:`importlib.resources.files`, editable or not.

``scenes/`` (built-in scenes, :mod:`solver.scene`), ``reference/`` (published data,
:mod:`solver.analysis.reference`) and ``experiments/`` (measured series,
:mod:`solver.analysis.experiments`) are package data; ``baselines/`` is the study's and is read
from the checkout.
"""
