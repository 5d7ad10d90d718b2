"""The benchmark's record (a smoke test of its fields, not a performance claim)."""

import json

import numpy as np
import pytest

from solver import bench
from solver.cli import main


def test_measure_returns_the_documented_record():
    record = bench.measure(0.01, "subflow", steps=4, repeats=1)
    for key in ("method", "l0", "particles", "threads", "particle_steps_per_s"):
        assert key in record
    assert record["method"] == "subflow" and record["steps"] == 4
    assert record["particle_steps_per_s"] > 0
    assert record["bytes_per_particle"] > 100
    assert record["subflow_iterations_per_step"] >= 0
    assert abs(sum(record["share"].values()) - 1.0) < 0.05
    json.dumps(record)


def test_interleaved_measure_takes_every_method_in_turn():
    records = bench.measure_interleaved(0.01, ["original", "stabilised"], steps=4, repeats=2)
    assert [r["method"] for r in records] == ["original", "stabilised"]
    for record in records:
        assert record["interleaved"] and record["repeats"] == 2 and record["steps"] == 4
        assert len(record["wall_times_s"]) == 2 and record["particle_steps_per_s"] > 0
    assert "stabilised" in bench.METHODS


def test_array_bytes_counts_each_array_once():
    a = np.zeros(100)

    class Holder:
        pass

    holder = Holder()
    holder.x = a
    holder.same = a
    holder.nested = {"y": np.zeros(10, np.int32), "list": [a]}
    assert bench.array_bytes(holder) == 800 + 40


def test_bench_rejects_an_unknown_solver(capsys):
    try:
        main(["bench", "--solver", "magic"])
    except SystemExit as exit_:
        assert exit_.code == 2
    assert "magic" in capsys.readouterr().err


def test_solver_comparison_runs_every_solver_from_one_state():
    from solver.pressure import SOLVERS

    records = bench.compare_solvers(l0=0.02, capture=0.1, steps=3)
    assert [r["pressure_solver"] for r in records] == list(SOLVERS)
    tolerance = records[0]["tolerance"]
    for r in records:
        assert r["table"] == "solver" and r["steps"] == 3
        assert r["max_residual"] <= tolerance and r["pressure_ms"] > 0.0
        assert r["relative_cost"] >= 1.0
        json.dumps(r)
    assert min(r["relative_cost"] for r in records) == 1.0
    by_name = {r["pressure_solver"]: r for r in records}
    assert by_name["direct"]["iterations_per_step"] == 0.0
    assert by_name["sgs_cg"]["iterations_per_step"] < by_name["jacobi_cg"]["iterations_per_step"]


def test_amg_rebuilds_its_hierarchy_when_the_free_surface_changes():
    import pickle

    from solver.scene import load_scene
    from solver.simulation import Simulation

    scene = load_scene(
        "dambreak",
        ["resolution.l0=0.01", "snapshots=[]", "time.end=0.1", "time.output_interval=0.05"],
    )
    sim = Simulation(scene)
    sim.run()
    *_, iterations, _ = bench._steps_from(pickle.dumps(sim), "amg_cg", 6)
    # a hierarchy kept across a change of the unknowns took 530-660 iterations here
    assert max(iterations) <= 2 * min(iterations) + 2


@pytest.mark.parametrize("method", ["original", "subflow"])
def test_tolerance_effect_compares_with_the_reference_solve(method):
    spec = {"l0": 0.02, "end": 0.3, "window_start": 0.2, "tolerances": [1e-1, 1e-4]}
    records = bench.tolerance_effect({**spec, "method": method})
    assert {r["method"] for r in records} == {method}
    runs = {r["run"]: r for r in records}
    reference = runs["reference"]
    assert reference["history_max"] == 0.0 and reference["same_state_max"] == 0.0
    assert reference["peak_pa"] > 0.0
    loose, tight = runs["0.1"], runs["0.0001"]
    for r in (loose, tight):
        assert 0.0 < r["same_state_rms"] <= r["same_state_max"]
        assert r["history_rms"] <= r["history_max"]
    # the tolerance's own effect shrinks as the tolerance tightens
    assert tight["same_state_max"] < loose["same_state_max"]
    assert loose["iterations_per_step"] < reference["iterations_per_step"]


def test_product_records_time_the_solvers_products_on_a_run_state():
    """The product table (issue 38): one record per thread count; the entries are the matrix's
    (the rows of the pressure system) and both kernels compute w = A p (checked on the state
    against a dense product)."""
    from solver.pressure.linsolve.cg import _cg_direction

    records = bench.product_records(0.012, threads=(1,), state={"t": 0.3}, calls=3, repeats=1)
    (record,) = records
    assert record["table"] == "product" and record["threads"] == 1 and record["t"] == 0.3
    assert record["entries"] > record["rows"] > 0
    assert record["entries_per_row"] == pytest.approx(record["entries"] / record["rows"])
    for key in ("deflated_ns_per_entry", "deflated_ns_per_extended_entry", "jacobi_ns_per_entry"):
        assert record[key] > 0
    assert record["deflated_ns_per_extended_entry"] <= record["deflated_ns_per_entry"]
    json.dumps(record)
    # the Jacobi kernel's product is A z (beta 0): against the dense matrix of its rows
    n = 5
    start = np.array([0, 2, 4, 6, 8])
    row_len = np.array([1, 1, 1, 1, 0])
    col = np.array([1, -1, 0, -1, 3, -1, 2, -1])
    val = np.array([-1.0, 0, -1, 0, -2, 0, -2, 0])
    diag = np.full(n, 4.0)
    z = np.arange(1.0, n + 1)
    p, w = np.zeros(n), np.zeros(n)
    dense = np.diag(diag)
    for i in range(n):
        for k in range(start[i], start[i] + row_len[i]):
            dense[i, col[k]] = val[k]
    pw = _cg_direction(diag, start, row_len, col, val, 0.0, z, p, w)
    assert w == pytest.approx(dense @ z) and pw == pytest.approx(z @ dense @ z)


def test_kernel_records_split_a_step_into_its_compiled_passes():
    """The kernel table (issue 38): the step first, then one record per compiled kernel called
    from Python, each with its calls per step; the shares of the kernels add up to at most the
    step, and the original step's passes are there once per step."""
    records = bench.kernel_records(0.012, "original", steps=6, state={"t": 0.3})
    step, kernels = records[0], {r["kernel"]: r for r in records[1:-1]}
    assert step["kernel"] == "step" and step["share"] == 1.0 and step["ms_per_step"] > 0
    assert step["pressure_iterations_per_step"] >= 0
    for name in ("assemble_poisson", "number_density", "explicit_step", "correct"):
        assert kernels[name]["calls_per_step"] == pytest.approx(1.0), name
    assert sum(r["share"] for r in records[1:-1]) <= 1.0
    assert all(r["table"] == "kernel" and r["steps"] == 6 for r in records[:-1])
    assert not bench._compiled_kernel(bench.__file__, "kernel_records")
    json.dumps(records)


@pytest.mark.parametrize("method", ["original", "subflow", "stabilised"])
def test_pass_table_counts_every_kernel_of_a_step(method):
    """The pass table (issue 38, the last record of the kernel table): every compiled kernel
    of the step is classified (KERNEL_PASSES); the original step scans the full list twice
    (the explicit step, the assembly) and the near list three times (collisions, number
    density, gradient); the matrix passes are the solves' iterations plus their set-up, so at
    least the MPS iterations; the nanoseconds per candidate and per entry are positive."""
    records = bench.kernel_records(0.012, method, steps=6, state={"t": 0.3})
    passes = records[-1]
    assert passes["table"] == "passes" and passes["method"] == method
    assert passes["unclassified"] == []
    assert passes["matrix_passes"] >= records[0]["pressure_iterations_per_step"] + 3
    assert passes["solves_per_step"] == (2 if method == "subflow" else 1)
    if method == "original":
        assert passes["full_list_passes"] == pytest.approx(2.0)
        assert passes["near_list_passes"] == pytest.approx(3.0)
    assert 0 < passes["candidates_near"] < passes["candidates_full"]
    assert passes["pair_ns_per_candidate"] > 0 and passes["product_ns_per_entry"] > 0
    assert passes["passes"] == pytest.approx(
        sum(passes[k] for k in ("full_list_passes", "near_list_passes", "search_passes",
                                "matrix_passes", "coarse_passes"))
    )  # fmt: skip
    json.dumps(passes)
