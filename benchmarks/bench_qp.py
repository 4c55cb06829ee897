"""QP resolver benchmark (issue 6): wbqp's default path, every qpsolvers backend, pink and placo, interleaved.

    /work/venv/bin/python benchmarks/bench_qp.py [robot] [steps]

Same as ``wbqp bench``: the table and the ratios measured in this run (docs/qp.md).
"""

from __future__ import annotations

import sys

from wbqp.bench.runner import format_results, run_bench

if __name__ == "__main__":
    if any(a in ("-h", "--help") for a in sys.argv[1:]):
        print(__doc__)
        sys.exit(0)
    robot = sys.argv[1] if len(sys.argv) > 1 else "youbot"
    steps = int(sys.argv[2]) if len(sys.argv) > 2 else 3000
    print(format_results(run_bench(robot, steps)))
