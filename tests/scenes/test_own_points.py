"""The robot seeing itself (issue 26 item 9): a phantom hit that moves with the base, inside its footprint (a cable
or a bumper in the laser's view), on every scan of an HSR travelling 1.8 m ahead in open space. Both controllers
leave it out (``BeamGeometry``, ``own_points``: nav2 clears the footprint too), report it as ``own_points`` = 1 on
every tick, and drive as they do without it: the QP's base path is the same to round-off, the baseline's (whose
split reads the beams) the same within a millimetre. Before, every tick was DEGRADED and the base backed away
1.3 to 3.2 m."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml
from scene_experiments import scene_experiment

from wbqp.control.interface import Resolver
from wbqp.experiment.run import ControllerSource, run_experiment
from wbqp.experiment.spec import load_experiment
from wbqp.scan.beams import BeamGeometry


class Phantom(Resolver):
    """A resolver wrapper: the beam at 80 degrees (to the left, among the baseline's front beams) reads 0.1 m, a
    hit inside the footprint, and its point joins the believed hits (as the loop would map it). Read as an
    obstacle, its r cos(a) = 17 mm stops the baseline's base (b_cap = 0) and makes the QP's dampers push away."""

    def __init__(self, inner, robot):
        self.inner, self.name = inner, inner.name
        geom = BeamGeometry(robot)
        self.beam = int(np.argmin(np.abs(robot.scanner.angles() - math.radians(80.0))))
        self.local = geom.origin + 0.1 * geom.u[self.beam]  # base_link
        self.inside = bool(geom.own(np.where(np.arange(geom.beams) == self.beam, 0.1, np.inf))[self.beam])

    def reset(self, q0):
        self.inner.reset(q0)

    def set_scene(self, scene, localised=False):
        self.inner.set_scene(scene, localised)

    def solve(self, inp):
        ranges = inp.scan_ranges.copy()
        ranges[self.beam] = 0.1
        c, s = math.cos(inp.q[2]), math.sin(inp.q[2])
        p = inp.q[:2] + np.array([c * self.local[0] - s * self.local[1], s * self.local[0] + c * self.local[1]])
        return self.inner.solve(dataclasses.replace(inp, scan_ranges=ranges,
                                                    obstacle_points=np.vstack([inp.obstacle_points, p])))


@pytest.mark.parametrize("controller", ["qp", "baseline"])
def test_a_hit_inside_the_footprint_is_the_robot_itself(tmp_path, controller):
    data = scene_experiment("open", "hsr", trials=1)
    path = tmp_path / "open_hsr.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    exp = load_experiment(path)
    source = ControllerSource.read(exp, controller)
    clean = run_experiment(exp, source.build(exp.robot), controller_type=controller)
    phantom = Phantom(source.build(exp.robot), exp.robot)
    assert phantom.inside
    seen = run_experiment(exp, phantom, controller_type=controller)
    assert seen.outcome == clean.outcome == "reached", (seen.outcome, clean.outcome)
    names = [str(n) for n in seen.arrays["info_names"]]
    own = seen.arrays["info"][:, names.index("own_points")]
    assert np.all(own == 1.0), np.unique(own)
    a, b = seen.arrays["q_true"][:, :3], clean.arrays["q_true"][:, :3]
    n = min(a.shape[0], b.shape[0])
    tol = 1e-9 if controller == "qp" else 1e-3
    assert np.abs(a[:n] - b[:n]).max() <= tol
    assert a[:, 0].min() >= a[0, 0] - 0.005  # never backing away (before: 1.3 to 3.2 m)
