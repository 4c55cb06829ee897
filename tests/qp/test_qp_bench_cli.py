"""``wbqp bench``: runs, writes the JSON of issue 6, every method solving the same problem."""

from __future__ import annotations

import json

import pytest

from wbqp.cli import main


def test_bench_writes_json(tmp_path, capfd):
    out = tmp_path / "bench.json"
    assert main(["bench", "--robot", "youbot", "--steps", "30", "--json", str(out)]) == 0
    printed = capfd.readouterr().out
    assert "wbqp / placo time" in printed and "Polishing" not in printed  # OSQP's C prints are silenced
    data = json.loads(out.read_text())
    assert set(data) >= {"machine", "results"}
    assert {r["method"] for r in data["results"]} == {"wbqp", "wbqp-qpsolvers", "pink", "placo"}
    for r in data["results"]:
        assert set(r) == {"method", "backend", "median_us", "p95_us", "err_mean_mm", "err_max_mm"}
        assert 0 < r["median_us"] <= r["p95_us"]
    ref = next(r for r in data["results"] if r["method"] == "wbqp")
    for r in data["results"]:  # the same problem: the exact solvers track identically
        if r["method"] in ("pink", "placo") or r["backend"] in ("daqp", "quadprog"):
            assert abs(r["err_mean_mm"] - ref["err_mean_mm"]) < 1e-3 * max(1.0, ref["err_mean_mm"])


def test_bench_rejects_bad_steps(capsys):
    with pytest.raises(SystemExit) as info:  # an argparse usage error
        main(["bench", "--steps", "3"])
    assert info.value.code == 2
    assert "wbqp: error: bench: argument --steps: expected an integer >= 10, got 3" in capsys.readouterr().err
