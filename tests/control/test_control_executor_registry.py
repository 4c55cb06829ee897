"""Executors register and parse their own ``executor:`` section (wbqp.control.executors), as tasks do: a new
executor is one class; an unknown ``type`` or key is an error naming the file and the key."""

from __future__ import annotations

import numpy as np
import pytest

from wbqp.config import Node
from wbqp.control.executors import (
    DEFAULT_EXECUTOR,
    EXECUTOR_TYPES,
    Command,
    ExecutorSpec,
    LoadableExecutor,
    OnlineDMP,
    PathFollower,
    PathProgress,
    TimeTracker,
)
from wbqp.control.reference import Plan
from wbqp.errors import ConfigError


def _plan(dmp=None) -> Plan:
    path = np.array([[0.0, 0, 0], [0.1, 0, 0]])
    return Plan(path, np.array([0.0, 1.0]), path, np.zeros((2, 3)), path[1], dmp, {"tau": 1.0})


def test_the_shipped_executors_in_the_thesis_order():
    assert EXECUTOR_TYPES == {"path_follower": PathFollower, "path_progress": PathProgress,
                              "time_tracker": TimeTracker, "online_dmp": OnlineDMP}
    assert DEFAULT_EXECUTOR in EXECUTOR_TYPES
    assert all(cls.keys[0] == "type" and cls.kind == kind for kind, cls in EXECUTOR_TYPES.items())
    assert [k for k, cls in EXECUTOR_TYPES.items() if cls.needs_dmp] == ["online_dmp"]


def test_a_section_is_parsed_by_the_executor_it_names():
    spec = ExecutorSpec.from_dict({"type": "time_tracker", "K": 5.0})
    assert spec.kind == "time_tracker"
    assert spec.kwargs() == {"goal_tolerance": 0.001, "k_rot": 1.0, "speed_cap": 0.0, "K": 5.0}
    tt = spec.build(_plan(), None, np.zeros(3))
    assert isinstance(tt, TimeTracker) and tt.K == 5.0
    assert ExecutorSpec.from_dict({}).kind == DEFAULT_EXECUTOR


def test_bad_sections_name_the_file_and_the_key():
    with pytest.raises(ConfigError, match=r"exp\.yaml.*'executor\.type'.*expected one of \['path_follower', "
                                          r"'path_progress', 'time_tracker', 'online_dmp'\]"):
        ExecutorSpec.from_dict({"type": "pid"}, "exp.yaml")
    with pytest.raises(ConfigError, match=r"'executor\.k_f'.*did you mean 'k_ff'"):
        ExecutorSpec.from_dict({"type": "path_follower", "k_f": 1.0})
    with pytest.raises(ConfigError, match=r"'executor\.by_controller'"):
        ExecutorSpec.from_dict({"by_controller": {}})
    assert ExecutorSpec.from_node(Node({"by_controller": {}}, None, "executor"), ("by_controller",)).kind == \
        DEFAULT_EXECUTOR
    with pytest.raises(ConfigError, match=r"'executor\.type'.*online_dmp needs a learned primitive"):
        ExecutorSpec.from_dict({"type": "online_dmp"}).build(_plan(), None, np.zeros(3))


class _Hold(PathFollower):
    """A subclass without a kind (a test's variant of an executor): not loadable."""


@pytest.fixture
def registered_executor():
    class Hold(LoadableExecutor):
        """Holds the goal: v = gain (goal - p)."""

        kind = "hold"
        keys = ("type", "gain")

        @classmethod
        def from_node(cls, node):
            return {"gain": node.number("gain", 2.0, quantity="gain")}

        @classmethod
        def from_plan(cls, pl, robot, base, **params):
            return cls(pl.goal, **params)

        def __init__(self, goal, gain):
            self.goal, self.gain = goal, gain

        def reset(self, p0, R0):
            pass

        def command(self, t, p, R):  # a proportional pull to the goal, position only
            twist = np.zeros(6)
            twist[:3] = self.gain * (np.asarray(self.goal) - p)
            return Command(np.asarray(self.goal), R, done=False, twist=twist)

    yield Hold
    del EXECUTOR_TYPES["hold"]


def test_a_new_executor_is_one_class(registered_executor):
    assert "_Hold" not in {cls.__name__ for cls in EXECUTOR_TYPES.values()}
    spec = ExecutorSpec.from_dict({"type": "hold", "gain": 3.0})
    ex = spec.build(_plan(), None, np.zeros(3))
    assert isinstance(ex, registered_executor) and ex.gain == 3.0
    cmd = ex.command(0.0, np.zeros(3), np.eye(3))  # the class's own command, through the registry's build
    assert np.allclose(cmd.twist[:3], 3.0 * np.asarray(ex.goal)) and not cmd.done
    with pytest.raises(ConfigError, match=r"'executor\.K'.*unknown key"):
        ExecutorSpec.from_dict({"type": "hold", "K": 1.0})
