"""The benchmark of the real work (issue 13): both shipped QP configurations on their experiments' recorded states.

    python benchmarks/bench_qp_config.py [ticks]

Same as ``wbqp bench --config qp_youbot --experiment experiments/youbot_whole_body.yaml`` followed by
``wbqp bench --config qp_hsr --experiment experiments/hsr_pick_place.yaml`` (goal 1, seed 0, the whole run unless
``ticks`` is given): the contenders, the replay check, the ratios and the phase table of each (docs/qp.md).
"""

from __future__ import annotations

import sys
from pathlib import Path

from wbqp.bench.replay import format_config_bench, run_config_bench

ROOT = Path(__file__).resolve().parents[1]
CASES = (("qp_youbot", ROOT / "experiments" / "youbot_whole_body.yaml"),
         ("qp_hsr", ROOT / "experiments" / "hsr_pick_place.yaml"))

if __name__ == "__main__":
    if any(a in ("-h", "--help") for a in sys.argv[1:]):
        print(__doc__)
        sys.exit(0)
    ticks = int(sys.argv[1]) if len(sys.argv) > 1 else None
    for config, exp in CASES:
        print(format_config_bench(run_config_bench(exp, config, ticks=ticks, progress=sys.stderr)))
        print()
