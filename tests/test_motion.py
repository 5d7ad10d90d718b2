"""Tank motion: sway with a smooth ramp, table motion, and their scene validation."""

import numpy as np
import pytest

from solver.motion import make_motion
from solver.scene import load_scene
from solver.schema import ConfigError

G = 9.81


def _sway(ramp_periods=3.0):
    return make_motion(
        {"kind": "sway", "amplitude": 0.06, "period": 1.3, "ramp_periods": ramp_periods}, G
    )


def test_sway_acceleration_is_the_second_derivative():
    m = _sway()
    t = np.linspace(0.0, 8.0, 80001)
    fd = np.gradient(np.gradient(m.displacement(t), t), t)
    assert np.abs(m.acceleration(t) - fd)[10:-10].max() < 1e-5


def test_sway_ramp_starts_at_rest_and_ends_in_pure_sine():
    m = _sway()
    assert m.displacement(0.0) == 0.0 and m.acceleration(0.0) == 0.0
    t = np.linspace(3 * 1.3, 6 * 1.3, 1000)
    w = 2 * np.pi / 1.3
    assert np.allclose(m.displacement(t), 0.06 * np.sin(w * t), atol=1e-14)
    assert np.allclose(m.acceleration(t), -0.06 * w**2 * np.sin(w * t), atol=1e-12)
    # no jump in acceleration where the ramp ends
    end = 3 * 1.3
    assert abs(m.acceleration(end - 1e-7) - m.acceleration(end + 1e-7)) < 1e-5


def test_body_force_is_minus_tank_acceleration():
    m = _sway(0.0)
    t = 0.2
    position = np.array([[0.1, 0.2], [0.5, 0.05], [0.3, 0.3]])
    force = m.body_force(t, position, np.zeros_like(position), np.full_like(position, np.nan))
    # a translation: the same force on every particle, wherever it is and however it moves
    assert np.all(force[:, 0] == pytest.approx(-float(m.acceleration(t)))) and np.all(
        force[:, 1] == -G
    )


def test_table_motion_acceleration_from_quintic_spline(tmp_path):
    t = np.arange(0.0, 2.0001, 0.01)
    w = 2 * np.pi / 0.8
    x = 0.01 * np.sin(w * t)
    path = tmp_path / "motion.csv"
    np.savetxt(path, np.column_stack([t, x]), delimiter=",", header="t,x", comments="")
    m = make_motion({"kind": "table", "file": str(path)}, G)
    inner = np.linspace(0.2, 1.8, 200)
    exact = -0.01 * w**2 * np.sin(w * inner)
    assert np.abs(m.acceleration(inner) - exact).max() < 0.01 * 0.01 * w**2
    assert m.acceleration(-1.0) == 0.0 and m.acceleration(3.0) == 0.0
    assert m.displacement(3.0) == pytest.approx(x[-1])


def _scene(motion):
    return {
        "name": "s",
        "tank": {"length": 0.6, "height": 0.3},
        "fluid": {"blocks": [{"x0": 0.0, "y0": 0.0, "x1": 0.6, "y1": 0.06}]},
        "resolution": {"l0": 0.01},
        "time": {"end": 1.0, "output_interval": 0.01},
        "motion": motion,
    }


def test_sway_needs_amplitude_and_period():
    with pytest.raises(ConfigError, match="period"):
        load_scene(_scene({"kind": "sway", "amplitude": 0.06}))
    scene = load_scene(_scene({"kind": "sway", "amplitude": 0.06, "period": 1.3}))
    assert scene["motion"]["ramp_periods"] == 3.0


def test_table_file_must_exist_and_be_valid(tmp_path):
    with pytest.raises(ConfigError, match="motion.file"):
        load_scene(_scene({"kind": "table", "file": str(tmp_path / "missing.csv")}))
    bad = tmp_path / "bad.csv"
    bad.write_text("time,x\n0,0\n1,0\n")
    with pytest.raises(ConfigError, match="motion.file"):
        load_scene(_scene({"kind": "table", "file": str(bad)}))


@pytest.mark.parametrize("period", ["0.8", "1.3", "1.7"])
def test_builtin_sloshing_scenes(period):
    scene = load_scene(f"sloshing_T{period}")
    assert scene["motion"] == {
        "kind": "sway",
        "amplitude": 0.06,
        "period": float(period),
        "ramp_periods": 3,
    }
    assert scene["time"]["end"] == pytest.approx(18 * float(period))
    assert len(scene["snapshots"]) == 8
    assert scene["probes"]["P1_right"] == {"x": 0.6, "y": 0.05}


def test_the_motion_schema_is_made_from_the_kinds():
    from solver.motion import MOTIONS, Motion
    from solver.scene import SCENE_SCHEMA

    motion = SCENE_SCHEMA["properties"]["motion"]
    assert motion["properties"]["kind"]["enum"] == list(MOTIONS)
    for kind, cls in MOTIONS.items():
        assert issubclass(cls, Motion) and cls.kind == kind
        assert set(cls.parameters) <= set(motion["properties"])
    # a parameter of another kind is refused for this one
    with pytest.raises(ConfigError, match="not a parameter of motion kind 'sway'"):
        load_scene("sloshing_T1.3", ["motion.file=x.csv"])
