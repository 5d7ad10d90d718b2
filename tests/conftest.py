"""Shared fixtures, and the realization switch of the audit of issue 17 (requirement 5).

``SOLVER_TEST_REALIZATION=k`` (k > 0) runs every in-process simulation of the tests as ensemble
member k: fluid particles displaced by 1e-6 l0 with seed k wherever the scene asks for the exact
lattice.  With ``NUMBA_NUM_THREADS`` it checks that no test depends on one chaotic realization:
``SOLVER_TEST_REALIZATION=7 NUMBA_NUM_THREADS=1 pytest`` must pass as plain ``pytest`` does,
except tests that compare a command-line run (a subprocess, which the switch does not reach)
with an in-process one bit for bit: under the switch those are two realizations by construction
(``test_reliability.py::test_kill_9_and_resume_from_the_cli``).
"""

import os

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


#: the start displacement of an ensemble member, in l0 (issue 17: members differ only by it)
MEMBER_PERTURBATION = 1e-6
REALIZATION = int(os.environ.get("SOLVER_TEST_REALIZATION", "0"))


@pytest.fixture(autouse=True, scope="session")
def _realization():
    """Every simulation of the session as member ``SOLVER_TEST_REALIZATION`` (see above)."""
    if not REALIZATION:
        yield
        return
    import dataclasses

    import solver.simulation
    from solver.geometry import build_particles

    def member_particles(config):
        fluid = config.fluid
        if fluid.perturbation == 0.0:
            fluid = dataclasses.replace(fluid, perturbation=MEMBER_PERTURBATION, seed=REALIZATION)
        return build_particles(dataclasses.replace(config, fluid=fluid))

    solver.simulation.build_particles = member_particles
    yield
    solver.simulation.build_particles = build_particles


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
