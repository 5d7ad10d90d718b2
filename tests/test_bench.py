"""The benchmark's record (a smoke test of its fields, not a performance claim)."""

import json

import numpy as np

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
