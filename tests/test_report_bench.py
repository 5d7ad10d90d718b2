"""The benchmark tables of the study report's performance section."""

import json

import numpy as np

from study import report


def _write(path, records):
    path.write_text("".join(json.dumps(r) + "\n" for r in records), encoding="utf-8")
    return str(path)


def _throughput(method, l0, rate):
    return {
        "method": method,
        "pressure_solver": "deflated_cg",
        "l0": l0,
        "particles": 8000,
        "threads": 2,
        "particle_steps_per_s": rate,
        "pressure_iterations_per_step": 14.0,
        "bytes_per_particle": 2048.0,
    }


def test_bench_tables_mark_the_targets_at_the_paper_spacing(tmp_path):
    bench = _write(
        tmp_path / "bench.jsonl",
        [
            _throughput("original", 0.005, 5e5),
            _throughput("original", 0.0025, 1.2e6),
            {**_throughput("subflow", 0.0025, 3e5), "subflow_iterations_per_step": 11.0},
        ],
    )
    solver_record = {
        "table": "solver",
        "scene": "dambreak",
        "l0": 0.0025,
        "t": 0.3,
        "particles": 8000,
        "steps": 40,
        "tolerance": 1e-8,
        "threads": 2,
        "pressure_solver": "direct",
        "setup_ms": 30.0,
        "solve_ms": 2.0,
        "pressure_ms": 32.0,
        "relative_cost": 3.2,
        "iterations_per_step": 0.0,
        "max_residual": 1e-15,
    }
    tolerance_record = {
        "table": "tolerance",
        "scene": "dambreak",
        "l0": 0.004,
        "end": 0.45,
        "probe": "P1",
        "peak_pa": 5000.0,
        "run": "1e-06",
        "tolerance": 1e-6,
        "threads": 2,
        "window": [0.25, 0.45],
        "same_state_max": 0.001,
        "same_state_rms": 0.0001,
        "history_max": 0.5,
        "history_rms": 0.1,
        "iterations_per_step": 9.0,
        "wall_time_s": 20.0,
    }
    solvers = _write(tmp_path / "solvers.jsonl", [solver_record, tolerance_record])
    tables = report.read_bench([bench, solvers])
    assert [len(tables[k]) for k in ("throughput", "solver", "tolerance")] == [3, 1, 1]
    perf = report.Section("Runs and performance")
    report._bench_tables(perf, tables)
    titles = [title for title, _ in perf.tables]
    assert titles == ["Benchmark", "Pressure solvers", "Tolerance"]
    throughput = perf.tables[0][1]
    # a target applies at l0 = 2.5 mm only
    assert np.isnan(throughput["target"].iloc[0]) and np.isnan(throughput["meets_target"].iloc[0])
    assert list(throughput["meets_target"].iloc[1:]) == [True, False]
    assert "subflow_iterations_per_step" in throughput
    assert any("5000 Pa" in p for p in perf.paragraphs)


def test_bench_tables_say_plainly_when_the_benchmark_did_not_run():
    perf = report.Section("Runs and performance")
    report._bench_tables(perf, None)
    assert not perf.tables and perf.paragraphs[0].startswith("MISSING")
