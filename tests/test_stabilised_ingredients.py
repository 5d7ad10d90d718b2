"""The ingredients of the stabilised method (issue 36), each against an analytic answer.

- the higher-order source of Khayyer & Gotoh (2009): the rate of the number density,
  :func:`solver.operators.number_density_rate_at`, and the mixed source built on it
  (:func:`solver.pressure.sources.mixed_source`);
- the space potential particle of Tsuruta, Khayyer & Gotoh (2015): its matrix entry
  (``missing_n0`` of :func:`solver.operators.poisson_row_at`) and its gradient term
  (:func:`solver.operators.space_potential_gradient_at`);
- the dynamic stabilisation after Tsuruta, Khayyer & Gotoh (2013),
  :func:`solver.mps.dynamic_stabilisation`;
- the scene keys that switch them.

The runs that choose their settings (still water, dam break, the two sloshing cases) are in
docs/stabilised.md; ``test_stabilised_runs.py`` (slow tier) holds the still-water and dam-break
results.
"""

import numpy as np
import pytest
from conftest import L0, RE_LAP, RE_SMALL

import solver
from solver import mps, operators, pressure
from solver.geometry import kernel_weight
from solver.kinds import DUMMY, FLUID, WALL
from solver.neighbours import neighbour_list
from solver.scene import load_scene
from solver.schema import ConfigError


def _lattice_sum(re, f):
    """sum_j f(r_j) over the ideal square lattice (0 < r < re), written out here."""
    reach = int(np.ceil(re / L0)) + 1
    i, j = np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1))
    r = L0 * np.hypot(i, j).ravel()
    r = r[(r > 0.0) & (r < re)]
    return float(f(r).sum())


def _rate(position, velocity, start, index, re, rows=None):
    everyone = np.ones(len(position), bool)
    out = np.zeros(len(position))
    operators.number_density_rate(
        position, velocity, everyone, everyone if rows is None else rows, start, index, re, out
    )
    return out


# -- the higher-order source: Dn/Dt -------------------------------------------------------------
def test_number_density_rate_of_a_uniform_expansion(lattice):
    """u = eps r: r_ij . u_ij = eps r^2, so Dn/Dt = -eps re sum_j 1/r (the lattice sum).

    At re = 2.1 l0: no lattice point sits on the edge of the support.  At re = 4 l0 four do,
    and since the pair term re (r . u) / r^3 does not vanish at r = re (dw/dr = -1/re there),
    whether they count depends on the rounding of the positions (0.3 eps l0 / l0 each)."""
    position, kind, start, index, interior, c = lattice
    eps = 0.3
    rate = _rate(position, eps * position, start, index, RE_SMALL)
    expected = -eps * RE_SMALL * _lattice_sum(RE_SMALL, lambda r: 1.0 / r)
    assert np.allclose(rate[interior], expected, rtol=1e-10)
    # the continuum limit of -(1 / n0) Dn/Dt is div u = 2 eps; on the lattice it is larger
    ratio = -rate[interior][0] / c.n0_gradient / (2.0 * eps)
    assert ratio == pytest.approx(
        RE_SMALL * _lattice_sum(RE_SMALL, lambda r: 1 / r) / 2 / 6.5397, rel=1e-4
    )
    assert 1.3 < ratio < 1.5


def test_number_density_rate_vanishes_for_rigid_motion(lattice):
    """A translation and a rotation keep every distance: Dn/Dt = 0 at every particle."""
    position, kind, start, index, interior, c = lattice
    centre = position.mean(axis=0)
    rotation = np.column_stack([-(position[:, 1] - centre[1]), position[:, 0] - centre[0]])
    for velocity in (np.tile([1.5, -0.7], (len(position), 1)), 2.0 * rotation):
        rate = _rate(position, velocity, start, index, RE_LAP)
        assert np.abs(rate).max() < 1e-9 * RE_LAP / L0**2


def test_number_density_rate_is_the_time_derivative_of_eq5():
    """On a jittered cloud, (n(r + h u) - n(r - h u)) / 2h -> Dn/Dt (eq. 5 differentiated)."""
    rng = np.random.default_rng(4)
    i, j = np.meshgrid(np.arange(12), np.arange(12), indexing="ij")
    position = np.column_stack([(i.ravel() + 0.5) * L0, (j.ravel() + 0.5) * L0])
    position += rng.uniform(-0.2, 0.2, position.shape) * L0
    velocity = rng.normal(size=position.shape)
    start, index = neighbour_list(position, np.zeros(len(position), np.int8), RE_LAP + L0)
    everyone = np.ones(len(position), bool)
    rate = _rate(position, velocity, start, index, RE_LAP)
    h = 1e-7
    n_plus, n_minus = np.zeros(len(position)), np.zeros(len(position))
    operators.number_density(position + h * velocity, everyone, start, index, RE_LAP, n_plus)
    operators.number_density(position - h * velocity, everyone, start, index, RE_LAP, n_minus)
    difference = (n_plus - n_minus) / (2.0 * h)
    assert np.allclose(rate, difference, rtol=1e-5, atol=1e-6 * np.abs(rate).max())


def test_mixed_source_terms(lattice):
    """rhs = (rho / (n0 dt)) Dn/Dt + gamma (rho / dt^2) (n - n0) / n0 on the unknowns, 0 else."""
    position, kind, start, index, interior, c = lattice
    n = len(position)
    rho, dt, gamma, eps = 1000.0, 1e-3, 0.02, 0.3
    velocity = eps * position
    density = np.full(n, c.n0_number_density)
    density[::7] *= 1.05
    unknown = interior.copy()
    out = np.full(n, np.nan)
    pressure.mixed_source(
        position, velocity, kind, unknown, start, index, RE_LAP, c.n0_laplacian, density,
        c.n0_number_density, rho, dt, gamma, out,
    )  # fmt: skip
    rate = _rate(position, velocity, start, index, RE_LAP)
    expected = rho / (c.n0_laplacian * dt) * rate + gamma * rho / dt**2 * (
        density / c.n0_number_density - 1.0
    )
    assert np.allclose(out[unknown], expected[unknown], rtol=1e-10)
    assert np.all(out[~unknown] == 0.0)
    # at rest on the lattice the source is zero
    pressure.mixed_source(
        position, np.zeros_like(position), kind, unknown, start, index, RE_LAP, c.n0_laplacian,
        np.full(n, c.n0_number_density), c.n0_number_density, rho, dt, gamma, out,
    )  # fmt: skip
    assert np.all(out == 0.0)


def test_assembly_rate_is_the_mixed_source_rate_on_a_disordered_block():
    """The Poisson assembly's rate (``assemble_poisson`` with ``velocity`` and ``rate``, the
    stabilised method's mixed source) is ``mixed_source``'s ``Dn/Dt``: the same source to
    round-off on a jittered block with walls and dummies, the same matrix as without it, and
    ``rate`` 0 off the unknowns."""
    rng = np.random.default_rng(5)
    i, j = np.meshgrid(np.arange(14), np.arange(12), indexing="ij")
    position = np.column_stack([i.ravel() * L0, j.ravel() * L0])
    position += rng.uniform(-0.2, 0.2, position.shape) * L0
    kind = np.full(len(position), FLUID, np.int8)
    kind[j.ravel() < 2] = DUMMY
    kind[j.ravel() == 2] = WALL
    velocity = rng.normal(size=position.shape)
    start, index = neighbour_list(position, kind, RE_LAP + 0.5 * L0)
    n = len(position)
    unknown = (kind != DUMMY) & (j.ravel() < 10)
    density = rng.uniform(14.0, 16.0, n)

    def assemble(with_rate):
        diag, row_len = np.zeros(n), np.zeros(n, np.int64)
        col, val = np.zeros(len(index) + 16, np.int32), np.zeros(len(index) + 16)
        rate = np.full(n, np.nan)
        pressure.assemble_poisson(
            position, kind, unknown, start, index, RE_LAP, 2.0, 0.1, diag, row_len, col, val,
            False, 0.0, velocity if with_rate else None, rate if with_rate else None,
        )  # fmt: skip
        return diag, row_len, rate

    diag, row_len, rate = assemble(True)
    plain_diag, plain_len, _ = assemble(False)
    assert np.array_equal(diag, plain_diag) and np.array_equal(row_len, plain_len)
    assert np.all(rate[~unknown] == 0.0) and np.abs(rate[unknown]).max() > 0.0
    args = (1.0, 15.0, 1000.0, 1e-3, 0.02)
    expected = np.full(n, np.nan)
    pressure.mixed_source(
        position, velocity, kind, unknown, start, index, RE_LAP, args[0], density, *args[1:],
        expected,
    )  # fmt: skip
    got = np.full(n, np.nan)
    pressure.mixed_source_from_rate(rate, kind, unknown, args[0], density, *args[1:], got)
    assert np.allclose(got, expected, rtol=1e-12, atol=1e-9 * np.abs(expected).max())


# -- the space potential particle ----------------------------------------------------------------
def _half_lattice(rows=12, columns=16, dummy_rows=0):
    """A lattice with a free surface on top (and optional dummy rows at the bottom)."""
    i, j = np.meshgrid(np.arange(columns), np.arange(rows), indexing="ij")
    position = np.column_stack([(i.ravel() + 0.5) * L0, (j.ravel() + 0.5) * L0])
    kind = np.full(len(position), FLUID, np.int8)
    kind[position[:, 1] < dummy_rows * L0] = DUMMY
    start, index = neighbour_list(position, kind, RE_LAP + 0.5 * L0)
    return position, kind, start, index


def test_space_potential_entry_is_the_missing_weight():
    """diag += coef (n0 - n_i) with n_i over every neighbour (dummies too), 0 when full; the
    off-diagonal entries are those of eq. (3)."""
    position, kind, start, index = _half_lattice(dummy_rows=5)
    n = len(position)
    n0 = _lattice_sum(RE_LAP, lambda r: RE_LAP / r - 1.0)
    unknown = kind != DUMMY
    coef = 3.0

    def rows(missing_n0):
        diag, length = np.zeros(n), np.zeros(n, np.int64)
        col, val = np.zeros(len(index), np.int32), np.zeros(len(index))
        pressure.assemble_poisson(
            position, kind, unknown, start, index, RE_LAP, coef, 0.0, diag, length, col, val,
            False, missing_n0,
        )  # fmt: skip
        return diag, length, col, val

    plain, with_spp = rows(0.0), rows(n0)
    assert np.array_equal(plain[1], with_spp[1])
    for a, b in zip(plain[2:], with_spp[2:], strict=True):
        assert np.array_equal(a, b)
    diag = with_spp[0] - plain[0]
    density = np.zeros(n)
    everyone = np.ones(n, bool)
    operators.number_density(position, everyone, start, index, RE_LAP, density)
    expected = np.where(unknown, coef * np.maximum(n0 - density, 0.0), 0.0)
    assert np.allclose(diag, expected, rtol=1e-10, atol=1e-9)
    x, y = position[:, 0], position[:, 1]
    middle = np.abs(x - 8.5 * L0) < 1e-9
    top = middle & (np.abs(y - 11.5 * L0) < 1e-9)
    # the top particle misses the upper half of its support (and the row on its own level
    # is full): more than a third of n0, less than half
    assert 0.3 * n0 < diag[top][0] / coef < 0.5 * n0
    # next to the dummy rows, and deep inside, the neighbourhood is full: no virtual particle
    deep = middle & (np.abs(y - 6.5 * L0) < 1e-9)
    assert diag[deep][0] == pytest.approx(0.0, abs=1e-9)
    # the entry falls to 0 row by row below the surface (rows deeper than re: 0 to round-off)
    column = np.flatnonzero(middle & unknown)
    column = column[np.argsort(-y[column])]
    assert np.all(np.diff(diag[column]) <= 1e-9)
    assert np.abs(diag[column][4:]).max() < 1e-9 * coef * n0


def test_space_potential_gradient_term():
    """(d / n0) w_s phi e_s / r_s with w_s = n0 - n_i, r_s = re / (w_s + 1), e_s opposite the
    weighted centroid: on a top particle of a half lattice it points up, and it cancels most of
    the spurious downward term 2 phi sum_j w r_ij / r^2 of the symmetric gradient."""
    position, kind, start, index = _half_lattice()
    re, n0 = RE_SMALL, _lattice_sum(RE_SMALL, lambda r: RE_SMALL / r - 1.0)
    phi = 250.0
    x, y = position[:, 0], position[:, 1]
    top = np.flatnonzero((np.abs(x - 8.5 * L0) < 1e-9) & (np.abs(y - 11.5 * L0) < 1e-9))[0]
    gx, gy = operators.space_potential_gradient_at(top, position, start, index, re, re**2, n0, phi)
    r = np.hypot(*(position - position[top]).T)
    inside = (r > 0.0) & (r < re)
    ni = kernel_weight(r[inside], re).sum()
    ws = n0 - ni
    rs = re / (ws + 1.0)
    assert kernel_weight(rs, re) == pytest.approx(ws)
    assert gx == pytest.approx(0.0, abs=1e-9 * abs(gy))
    assert gy == pytest.approx(2.0 / n0 * ws * phi / rs, rel=1e-12)
    value = np.full(len(position), phi)
    sx, sy = operators.symmetric_gradient_at(
        top, position, value, kind, operators.NON_DUMMY, start, index, re, re**2, n0
    )
    assert sy < 0.0 < gy
    assert abs(sy + gy) < 0.5 * abs(sy)
    # a full neighbourhood has no virtual particle
    deep = np.flatnonzero((np.abs(x - 8.5 * L0) < 1e-9) & (np.abs(y - 5.5 * L0) < 1e-9))[0]
    assert operators.space_potential_gradient_at(
        deep, position, start, index, re, re**2, n0, phi
    ) == (0.0, 0.0)


def test_one_loop_symmetric_and_space_potential_gradient_is_their_sum():
    """``symmetric_space_potential_gradient_at`` (the stabilised method's eq. 7 in one loop)
    equals ``symmetric_gradient_at`` over the non-dummy neighbours plus
    ``space_potential_gradient_at``, bit for bit, on a jittered half lattice with dummies and a
    non-uniform pressure, at the surface and in the interior."""
    position, kind, start, index = _half_lattice(dummy_rows=2)
    rng = np.random.default_rng(7)
    position = position + rng.uniform(-0.15, 0.15, position.shape) * L0
    re, n0 = RE_SMALL, _lattice_sum(RE_SMALL, lambda r: RE_SMALL / r - 1.0)
    value = rng.uniform(0.0, 500.0, len(position))
    for i in np.flatnonzero(kind == FLUID):
        gx, gy = operators.symmetric_gradient_at(
            i, position, value, kind, operators.NON_DUMMY, start, index, re, re**2, n0
        )
        sx, sy = operators.space_potential_gradient_at(
            i, position, start, index, re, re**2, n0, value[i]
        )
        fused = operators.symmetric_space_potential_gradient_at(
            i, position, value, kind, start, index, re, re**2, n0
        )
        assert fused == (gx + sx, gy + sy)


def test_space_potential_marks_every_fluid_and_wall_particle():
    kind = np.array([FLUID, WALL, DUMMY, FLUID], np.int8)
    density = np.array([1.0, 0.5, 1.0, 0.99])
    unknown = np.zeros(4, bool)
    below = pressure.space_potential_unknowns(kind, density, 1.0, 0.97, unknown)
    assert unknown.tolist() == [True, True, False, True]
    assert below == 1


# -- the dynamic stabilisation -------------------------------------------------------------------
def test_dynamic_stabilisation_pushes_a_close_pair_apart():
    """Two fluid particles 0.5 l0 apart, distance 0.9 l0, coefficient 0.2: each moves by
    0.2 * 1/2 * 0.4 l0 along the pair, the velocity by that over dt, momentum kept; a pair
    against a wall: the fluid particle takes the whole share; a far pair is untouched."""
    position = np.array([[0.0, 0.0], [0.5 * L0, 0.0], [5 * L0, 0.0], [5 * L0, 0.6 * L0],
                         [10 * L0, 0.0], [12 * L0, 0.0]])  # fmt: skip
    kind = np.array([FLUID, FLUID, FLUID, WALL, FLUID, FLUID], np.int8)
    velocity = np.zeros_like(position)
    start, index = neighbour_list(position, kind, 3 * L0)
    scratch = np.zeros_like(position)
    dt = 1e-3
    before = position.copy()
    moved = mps.dynamic_stabilisation(
        position, velocity, kind, start, index, 0.9 * L0, 0.2, dt, scratch
    )
    assert moved == 3
    step = 0.2 * 0.5 * 0.4 * L0
    assert position[0] == pytest.approx(before[0] - [step, 0.0], abs=1e-15)
    assert position[1] == pytest.approx(before[1] + [step, 0.0], abs=1e-15)
    assert velocity[0] + velocity[1] == pytest.approx([0.0, 0.0], abs=1e-12)
    assert velocity[1, 0] == pytest.approx(step / dt)
    assert position[2] == pytest.approx(before[2] - [0.0, 0.2 * 0.3 * L0], abs=1e-15)
    assert np.array_equal(position[3:], before[3:])


# -- the keys ------------------------------------------------------------------------------------
def test_the_keys_and_their_errors():
    scene = load_scene("hydrostatic", ["method=stabilised"])
    section = scene["stabilised"]
    assert set(section) == {
        "pressure_gradient",
        "laplacian",
        "free_surface",
        "source",
        "mixed_gamma",
        "dynamic_stabilisation",
        "stabilisation_distance",
    }
    for key, value in (("free_surface", "spp"), ("source", "hs"), ("mixed_gamma", "2")):
        with pytest.raises(ConfigError, match=f"stabilised.{key}") as error:
            load_scene("hydrostatic", ["method=stabilised", f"stabilised.{key}={value}"])
        assert "\n" not in str(error.value)
    with pytest.raises(ConfigError, match="stabilised.free_surface") as error:
        load_scene(
            "hydrostatic",
            [
                "method=stabilised",
                "stabilised.free_surface=space_potential",
                "stabilised.laplacian=higher_order",
            ],
        )
    assert "laplacian" in str(error.value)


SHORT = ["resolution.l0=0.03", "time.end=0.2", "time.output_interval=0.02"]
ISSUE22 = [
    "stabilised.free_surface=threshold",
    "stabilised.source=paper",
    "stabilised.dynamic_stabilisation=0",
]


@pytest.mark.parametrize(
    "key",
    [
        "stabilised.free_surface=space_potential",
        "stabilised.source=mixed",
        "stabilised.dynamic_stabilisation=0.2",
    ],
)
def test_each_ingredient_changes_the_run_and_the_others_off_are_issue_22(key):
    """Each switch changes the run; with all three off the step is the issue-22 step, which
    with the minimum gradient is the original run bit for bit."""
    base = solver.run(load_scene("hydrostatic", [*SHORT, "method=stabilised", *ISSUE22]))
    assert base.attrs["status"] == "completed"
    changed = solver.run(load_scene("hydrostatic", [*SHORT, "method=stabilised", *ISSUE22, key]))
    assert changed.attrs["status"] == "completed"
    assert not np.array_equal(base.pressure.values, changed.pressure.values)
    original = solver.run(load_scene("hydrostatic", SHORT))
    minimum = solver.run(
        load_scene(
            "hydrostatic",
            [*SHORT, "method=stabilised", *ISSUE22, "stabilised.pressure_gradient=minimum"],
        )
    )
    assert np.array_equal(original.pressure.values, minimum.pressure.values)
