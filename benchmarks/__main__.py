"""Run every benchmark: ``python -m benchmarks`` (what ``make bench`` does)."""

from benchmarks._common import single_core

single_core()

from benchmarks import (  # noqa: E402
    bench_demos,
    bench_filter,
    bench_grade,
    bench_mapping,
    bench_mcl,
    bench_world,
)

if __name__ == "__main__":
    bench_world.main()
    bench_mapping.main()
    bench_filter.main()
    bench_mcl.main()
    bench_grade.main()
    bench_demos.main()
