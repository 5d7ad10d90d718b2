"""Shared fixtures."""

import numba
import numpy as np
import pytest

from solver.geometry import lattice_constants
from solver.neighbours import neighbour_list


@pytest.fixture(autouse=True)
def _restore_numba_threads():
    """Give every test the session's numba thread count back.  A test that calls the CLI in
    process with ``--threads 1`` changes it, and the runs of later tests depend on it (the
    hydrostatic column is chaotic, see tests/test_hydrostatic.py), so the outcome would
    otherwise depend on the test order."""
    threads = numba.get_num_threads()
    yield
    numba.set_num_threads(threads)


#: spacing and radii of the regular test lattice (m)
L0 = 0.01
RE_SMALL = 2.1 * L0
RE_LAP = 4.0 * L0


@pytest.fixture(scope="session")
def lattice():
    """A 30 x 30 square fluid lattice; ``interior`` marks particles with full neighbourhoods.

    Returns ``(position, kind, start, index, interior, lattice_constants)``.
    """
    n = 30
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    position = np.column_stack([(i.ravel() + 0.5) * L0, (j.ravel() + 0.5) * L0])
    kind = np.zeros(len(position), np.int8)
    start, index = neighbour_list(position, kind, RE_LAP + 0.5 * L0)
    margin = RE_LAP + 0.1 * L0
    interior = np.all((position > margin) & (position < n * L0 - margin), axis=1)
    return position, kind, start, index, interior, lattice_constants(L0, RE_SMALL, RE_SMALL, RE_LAP)


def config_paths(value, prefix=()):
    """Every (path, value) in a nested config (dicts and lists), the root included."""
    yield prefix, value
    if isinstance(value, dict):
        for key, sub in value.items():
            yield from config_paths(sub, (*prefix, key))
    elif isinstance(value, list):
        for index, sub in enumerate(value):
            yield from config_paths(sub, (*prefix, index))


def config_node(config, path):
    """The value at ``path`` (a tuple of keys and indices) in a nested config."""
    for part in path:
        config = config[part]
    return config
