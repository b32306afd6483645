"""ergsim bench --sweep: the throughput figures come from real sweeps that completed."""

import pytest

from ergsim.bench.sweeps import bench_cases, bench_sweeps


def test_bench_cases_differ_only_in_the_wall_margin():
    cases = bench_cases(3, 0.05)
    assert [case.name for case in cases] == ["bench_000", "bench_001", "bench_002"]
    zetas = [case.document["obstacles"]["walls"][0]["zeta"] for case in cases]
    assert zetas == pytest.approx([0.2, 0.21, 0.22])
    assert all(case.document["duration"] == 0.05 for case in cases)


def test_local_sweep_throughput_is_measured_per_worker_count():
    result = bench_sweeps(2, 0.05, executors=("local",))
    timings = result["timings"]
    assert [(t.executor, t.workers) for t in timings] == [("local", 1), ("local", 2)]
    for timing in timings:
        assert timing.cases == 2 and timing.wall_s > 0
        assert timing.cases_per_minute == 60 * 2 / timing.wall_s
    assert result["overhead"] == {}
