"""The package's public entry point stays the function ``solver.run(scene) -> Dataset``, whatever
submodules are imported (a submodule named ``run`` would replace it on first import)."""

import importlib
import pkgutil

import solver


def test_solver_run_is_the_function_after_every_submodule_is_imported():
    for module in pkgutil.walk_packages(solver.__path__, "solver."):
        if module.name.startswith("solver.data") or module.name == "solver.__main__":
            continue
        importlib.import_module(module.name)
    from solver.simulation import run

    assert solver.run is run and callable(solver.run)
    assert solver.load_scene.__module__ == "solver.scene"
