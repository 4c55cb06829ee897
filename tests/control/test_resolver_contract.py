"""The resolver contract (:class:`wbqp.control.interface.Resolver`): every shipped controller builds a Resolver
whose ``kind`` is its YAML's ``type`` (a safety filter's is its inner resolver's); a class of one's own has none."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.config import load_yaml
from wbqp.control.interface import Resolver, ResolverOutput
from wbqp.control.registry import DATA_DIR, load_controller
from wbqp.control.safety import SafetyFilter
from wbqp.robots import load_robot


@pytest.mark.parametrize("path", sorted(DATA_DIR.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_controller_is_a_resolver_of_its_type(path):
    node = load_yaml(path)
    robot = load_robot(path.stem.split("_")[1])  # <type>_<robot>[_variant].yaml
    resolver, _ = load_controller(path, robot)
    assert isinstance(resolver, Resolver)
    assert resolver.kind == node.string("type")
    assert resolver.name
    if "safety_filter" in node:
        assert isinstance(resolver, SafetyFilter) and resolver.kind == resolver.inner.kind


def test_a_foreign_resolver_has_no_kind_and_ignores_a_scene():
    class Still(Resolver):
        def reset(self, q0):
            pass

        def solve(self, inp):
            return ResolverOutput(np.zeros_like(inp.q))

    r = Still()
    assert r.kind is None and r.name == "resolver"
    r.set_scene(object())  # the default: no map used
    with pytest.raises(TypeError):
        type("NoSolve", (Resolver,), {"reset": lambda self, q0: None})()
