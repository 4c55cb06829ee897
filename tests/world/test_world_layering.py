"""Layering of the new packages (issue 23): nothing in world/ or scan/ imports the simulator, the control layer or
the experiments; world/ (the map) does not import scan/ (the laser). Uses the import checker of
tests/core/test_layering.py, so every import statement counts, the ones inside functions too."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

_SPEC = importlib.util.spec_from_file_location(
    "wbqp_core_layering", Path(__file__).resolve().parents[1] / "core" / "test_layering.py")
layering = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(layering)

RULES = [("world", ("wbqp.sim", "wbqp.control", "wbqp.experiment", "wbqp.scan")),
         ("scan", ("wbqp.sim", "wbqp.control", "wbqp.experiment"))]


@pytest.mark.parametrize(("layer", "forbidden"), RULES, ids=[r[0] for r in RULES])
def test_the_map_and_the_laser_import_no_simulator_control_or_experiment(layer, forbidden):
    assert (layering.PACKAGE / layer).is_dir()
    assert layering.violations(layer, forbidden) == []
