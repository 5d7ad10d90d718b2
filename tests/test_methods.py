"""The method interface (solver.methods): the registry, what each method declares, and that a
new method runs through the loop with one class and one registry entry."""

import inspect

import numpy as np
import pytest

import solver
from solver import simulation
from solver.methods import METHODS, Method, PressureField, method_class
from solver.methods.original import OriginalMethod
from solver.output import SNAPSHOT_VARIABLES, VARIABLES
from solver.scene import SCENE_SCHEMA, load_scene
from solver.simulation import Simulation


def _tiny(method="original", *overrides):
    return load_scene(
        "dambreak",
        [
            f"method={method}",
            "resolution.l0=0.02",
            "time.end=0.03",
            "time.output_interval=0.01",
            "snapshots=[0.02]",
            *overrides,
        ],
    )


@pytest.mark.parametrize("name", list(METHODS))
def test_each_registered_method_declares_the_interface(name):
    cls = METHODS[name]
    assert issubclass(cls, Method) and cls.name == name and cls.label
    assert cls.bytes_per_particle > 0
    # its own pressure first, under the names every method's runs share
    own = cls.fields[0]
    assert (
        own.probe_variable,
        own.sensor_variable,
        own.force_variable,
        own.snapshot_variable,
    ) == ("pressure", "sensor_pressure", "wall_force", "pressure")
    # every output it writes has units and a long name, in the common tables or its own
    variables = VARIABLES | cls.variables
    for field in cls.fields:
        names = (field.probe_variable, field.sensor_variable, field.force_variable)
        assert {*names, field.momentum_variable} <= set(variables)
        assert "particle_" + field.snapshot_variable in SNAPSHOT_VARIABLES | cls.snapshot_variables
    assert set(cls.diagnostics) <= set(variables)
    # its scene sections are in the scene schema
    for key, piece in cls.schema_pieces.items():
        assert SCENE_SCHEMA["properties"][key] is piece


def test_the_scene_schema_offers_the_registered_methods():
    assert SCENE_SCHEMA["properties"]["method"]["enum"] == list(METHODS)
    with pytest.raises(KeyError, match="original, subflow"):
        method_class("magic")


def test_the_loop_has_no_method_branch():
    # the time loop asks the method through its interface, never which method it runs
    source = inspect.getsource(simulation)
    assert "subflow" not in source and "velocity_ale" not in source


class ScaledPressure(OriginalMethod):
    """A third method for the test: the MPS step, reporting twice its pressure beside it."""

    name = "scaled_test"
    label = "scaled"
    fields = OriginalMethod.fields + (
        PressureField(
            probe_variable="pressure_scaled",
            sensor_variable="sensor_pressure_scaled",
            force_variable="wall_force_scaled",
            momentum_variable="scaled_momentum",
            snapshot_variable="pressure_scaled",
        ),
    )
    variables = {
        "pressure_scaled": ("Pa", "twice the MPS pressure at the probe"),
        "sensor_pressure_scaled": ("Pa", "twice the MPS pressure over the sensor face"),
        "wall_force_scaled": ("N m-1", "wall force from twice the MPS pressure"),
        "scaled_momentum": ("kg s-1", "fluid momentum (the particles')"),
        "scaled_solves": ("1", "steps since the last sample"),
    }
    snapshot_variables = {"particle_pressure_scaled": ("Pa", "twice the particle pressure")}
    diagnostics = ("scaled_solves",)

    def __init__(self, sim):
        super().__init__(sim)
        self.scaled = np.zeros_like(sim.pressure)
        self.steps_since = 0

    def step(self, t, dt, timers):
        iterations, vmax = super().step(t, dt, timers)
        np.multiply(self.sim.pressure, 2.0, out=self.scaled)
        self.steps_since += 1
        return iterations, vmax

    permuted = OriginalMethod.permuted + ("scaled",)

    def field_arrays(self):
        return super().field_arrays() + ((self.scaled, self.sim.velocity),)

    def interval(self, steps):
        return {"scaled_solves": steps}


def test_a_new_method_runs_with_one_class_and_one_registry_entry(monkeypatch):
    monkeypatch.setitem(METHODS, ScaledPressure.name, ScaledPressure)
    scene = _tiny("original", "outputs.wall_forces=true")
    reference = solver.run(scene)
    scene["method"] = ScaledPressure.name  # past the schema, which was made at import
    ds = Simulation(scene).run().to_dataset()
    assert ds.attrs["status"] == "completed"
    # the particle step is the original one, bit for bit; the added field is what it computes
    assert np.array_equal(ds.pressure.values, reference.pressure.values)
    assert np.array_equal(ds.particle_x.values, reference.particle_x.values)
    assert np.allclose(ds.pressure_scaled.values, 2.0 * ds.pressure.values)
    assert np.allclose(ds.wall_force_scaled.values, 2.0 * ds.wall_force.values)
    assert np.allclose(ds.particle_pressure_scaled.values, 2.0 * ds.particle_pressure.values)
    assert ds.pressure_scaled.attrs["units"] == "Pa"
    assert (ds.scaled_solves.values[1:] > 0).all()
