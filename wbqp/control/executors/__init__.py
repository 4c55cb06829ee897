"""Executors (SPEC 4.3): a reference -> the desired tool twist [v; w] (world axes), shared by every resolver.

Four ways to follow a reference, one class each, all implementing :class:`Executor`: ``reset(p0, R0)`` and
``command(t, p, R) -> Command`` (``p``, ``R``: the tool pose as the controller believes it). The command carries the
twist; its arrays belong to the executor and are overwritten by the next call (the loop copies what it keeps)::

    PathFollower   (the thesis's)  v = k_ff (p[i+1] - p[i]) + k_fb (p[i+1] - p_ee), |v| <= speed cap;
                   i advances while |p[i+1] - p_ee| < waypoint_tolerance (position feedback, not time)
    PathProgress                   s = arc length of the closest path point to p_ee (never decreasing),
                                   v = k_fb (path(s + lookahead) - p_ee), |v| <= speed cap: no waypoint to fall
                                   behind, so it cannot hold still away from the goal (the thesis follower can,
                                   after an overshoot: its feed-forward cancels its feedback behind a waypoint)
    TimeTracker                    v = xd_ref(t) + K (x_ref(t) - p_ee)
    OnlineDMP                      the DMP is stepped every tick with the error coupling e = error_gain |x_ref - p_ee|
                                   (its phase slows by c = 1 / (1 + e) when the robot lags), then v as TimeTracker

Orientation, every executor: w = w_ref + K_rot log(R_ref R^T) (:func:`orientation_error`, the SO(3) log in world
axes); the position primitives hold the start orientation (w_ref = 0). A non-finite reference or pose gives a zero
twist and ``Command.valid = False`` (the loop turns it into a STOPPED status); nothing raises.

One file per executor; each names its ``executor:`` section's ``type`` and keys and parses it (``kind``, ``keys``,
``from_node``: :class:`~wbqp.control.executors.base.LoadableExecutor`), :class:`ExecutorSpec` is the section. The
modules are imported in the thesis's order (path follower first): the order in which an error about an unknown
``type`` lists the types.
"""

from wbqp.control.executors.base import (
    EXECUTOR_TYPES,
    Command,
    Executor,
    LoadableExecutor,
    cap_speed,
    orientation_error,
)

# the registration order (module doc)
# isort: off
from wbqp.control.executors.path_follower import PathFollower
from wbqp.control.executors.path_progress import PathProgress
from wbqp.control.executors.time_tracker import TimeTracker
from wbqp.control.executors.online_dmp import OnlineDMP
# isort: on
from wbqp.control.executors.spec import DEFAULT_EXECUTOR, ExecutorSpec

__all__ = [
    "DEFAULT_EXECUTOR", "EXECUTOR_TYPES", "Command", "Executor", "ExecutorSpec", "LoadableExecutor", "OnlineDMP",
    "PathFollower", "PathProgress", "TimeTracker", "cap_speed", "orientation_error",
]
