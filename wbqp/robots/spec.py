"""Plain descriptions of a robot's base footprint and base laser scanner (read from the robot YAML)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Footprint:
    """The base's outline in the ``base_link`` x-y plane.

    ``kind`` is ``"rectangle"`` (``size`` = (sx, sy) [m], centred at ``center``) or ``"circle"``
    (``radius`` [m], centred at ``center``). ``center`` is (x, y) in ``base_link`` [m].
    """

    kind: str
    size: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.0
    center: tuple[float, float] = (0.0, 0.0)

    def corners(self) -> np.ndarray:
        """Rectangle corners (4 x 2) in ``base_link``, counter-clockwise; a circle's bounding square."""
        hx, hy = (self.size[0] / 2, self.size[1] / 2) if self.kind == "rectangle" else (self.radius, self.radius)
        cx, cy = self.center
        return np.array([[cx + hx, cy + hy], [cx - hx, cy + hy], [cx - hx, cy - hy], [cx + hx, cy - hy]])


@dataclass(frozen=True)
class ScannerSpec:
    """A planar base laser scanner mounted at ``frame`` (its x-y plane is the scan plane).

    Angles [rad] are measured in the scanner frame about its z axis, ``beams`` rays evenly from ``angle_min`` to
    ``angle_max`` inclusive. Ranges [m] outside [range_min, range_max] are no return. ``noise`` is the standard
    deviation of additive Gaussian range noise [m]; ``dropout`` the probability that a beam returns nothing.
    """

    frame: str
    angle_min: float
    angle_max: float
    beams: int
    range_min: float
    range_max: float
    noise: float = 0.0
    dropout: float = 0.0

    def angles(self) -> np.ndarray:
        return np.linspace(self.angle_min, self.angle_max, self.beams)


@dataclass(frozen=True)
class PhysicsSpec:
    """Velocity actuators of the MuJoCo backend (``wbqp.sim.physics``), from the robot YAML's ``mujoco:`` section.

    Each joint's actuator applies f = kv (v_cmd - v), clipped to +-force. ``base_kv`` / ``base_force``: the planar
    base's x, y [N s/m, N] and yaw [N m s/rad, N m] actuators; ``arm_kv`` [N s/m or N m s/rad] the arm joints'
    gain (one for all, or one per joint: a lift carrying the whole arm needs more than a wrist), ``arm_force`` [N or N m] per arm joint (None: the URDF's effort limits), ``arm_armature`` [kg or kg m^2]
    the reflected rotor inertia added to every arm joint (a geared motor's; without it the light links' inertia
    makes the velocity servo stiff beyond what the engine step resolves). ``timestep`` [s]: the engine's
    step (a control tick is split into ``dt / timestep`` engine steps). A gain above M / timestep (M the joint's
    inertia) makes a servo at its force limit overshoot within one engine step and chatter between the limits
    (MuJoCo integrates a clamped force explicitly): the defaults stay below it for the youBot and the HSR. ``gravity_compensation``: the joint
    drivers cancel gravity on the robot's links (MuJoCo body ``gravcomp`` 1), as real arm controllers do.
    """

    base_kv: tuple[float, float, float] = (5.0e3, 5.0e3, 150.0)
    base_force: tuple[float, float, float] = (2.0e3, 2.0e3, 5.0e2)
    arm_kv: float | tuple[float, ...] = 20.0
    arm_force: tuple[float, ...] | None = None
    arm_armature: float = 0.05
    timestep: float = 0.002
    gravity_compensation: bool = True
    #: whether the robot YAML has a ``mujoco:`` section (False: every value above is wbqp's default)
    given: bool = False

    def defaults_note(self, source: object) -> str | None:
        """None when the robot YAML ``source`` has a ``mujoco:`` section, else what the MuJoCo backend uses
        instead (every default, for the warning of ``wbqp run --sim mujoco``)."""
        if self.given:
            return None
        force = "the URDF's effort limits" if self.arm_force is None else list(self.arm_force)
        return (f"{source}: no mujoco: section, the MuJoCo backend uses wbqp's generic actuator defaults: base kv "
                f"{list(self.base_kv)} and force {list(self.base_force)} (x, y [N s/m, N], yaw [N m s/rad, N m]), "
                f"arm kv {self.arm_kv} and force {force} [N or N m] for every arm joint, armature {self.arm_armature}, "
                f"timestep {self.timestep} s, gravity compensation {'on' if self.gravity_compensation else 'off'} "
                f"(set them in the robot YAML's mujoco: section, docs/sim.md)")
