"""2D MPS solver for impulsive sloshing loads.

The original MPS method (Koshizuka & Oka 1996, eqs. 1-7 of Sueyoshi, Kisev & Kashiwagi) and the
paper's *present* method, which adds an auxiliary sub-flow pressure computation (eqs. 8-11).

    import solver
    dataset = solver.run(solver.load_scene("dambreak"))
"""

from solver.scene import load_scene
from solver.simulation import run
from solver.version import __version__

__all__ = ["__version__", "load_scene", "run"]
