"""The sane range of every physical quantity wbqp reads: one table, used by every YAML reader (through the
:class:`wbqp.config.Node` accessors' ``quantity=`` keyword), the URDF check and the command-line numeric flags
(:func:`wbqp.cli.quantity_arg`).

A value outside its quantity's range is finite but absurd (a velocity limit of 1e308 m/s, a box 1e308 m wide, a
gain of 1e308 1/s, an angle of 270 written in degrees): it is rejected with the range it exceeds, before anything
runs. The ranges admit every shipped file and every plausible robot and scene (a warehouse base at 2 m/s, a 20 m
hall, a 60 m laser, a 1 kHz servo loop); what lies beyond them is a typo, a unit mistake or an overflow. Each key
adds its own finer bounds (a size > 0, a ratio <= 1) on top.

Only the standard library here: ``wbqp --help`` imports this through the command modules.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Range:
    """``lo <= x <= hi`` [``unit``] for a quantity named ``what`` (with its article: "a length")."""

    what: str
    unit: str
    lo: float
    hi: float
    #: a hint added to the error (e.g. that angles are in radians)
    hint: str = ""

    def describe(self) -> str:
        """"a length [m] from 0 to 1000"."""
        unit = f" [{self.unit}]" if self.unit else ""
        return f"{self.what}{unit} from {self.lo:g} to {self.hi:g}"

    def violation(self, value: float) -> str | None:
        """None when ``value`` is within the range, else the reason (names the range)."""
        if self.lo <= value <= self.hi:
            return None
        hint = f"; {self.hint}" if self.hint else ""
        return f"expected {self.describe()} (wbqp's sane range), got {value:g}{hint}"


_DEG = "angles are in radians (270 degrees = 4.712 rad)"

#: quantity name -> its sane range (module docstring). Units: SI, angles in radians.
RANGES: dict[str, Range] = {
    # -- geometry
    "position": Range("a position coordinate", "m", -1e3, 1e3),  # scene, goals, demos, start poses: a 2 km site
    "length": Range("a length or distance", "m", 0.0, 1e3),  # sizes, ranges, tolerances, influence distances
    "robot_length": Range("a length on the robot", "m", -10.0, 10.0),  # footprint, frames, mount, base height
    "angle": Range("an angle", "rad", -2 * math.pi, 2 * math.pi, _DEG),  # yaw, rpy, scanner angles, half angles
    "joint_position": Range("a joint position", "rad or m", -1e3, 1e3),  # configurations (limits checked apart)
    "quaternion": Range("a quaternion entry (normalised after)", "", -1e3, 1e3),
    "axis": Range("a joint axis entry (normalised after)", "", -1e3, 1e3),
    "demo_position": Range("a demonstration position", "m, or rad for a joint-space demo", -1e3, 1e3),
    # -- motion
    "speed": Range("a linear speed", "m/s", 0.0, 10.0),  # base limits, speed caps, damper gains, slip
    "angular_speed": Range("an angular speed", "rad/s", 0.0, 100.0),  # yaw rate limits, joint velocity limits
    "joint_speed": Range("a joint velocity", "rad/s or m/s", 0.0, 100.0),
    # URDF velocity limits: published URDFs write 1000 or 10000 for "no limit" (example-robot-data: baxter, solo,
    # bolt, borinot, finger_edu); 1e9 or 1e308 is still an error
    "urdf_joint_speed": Range("a URDF joint velocity limit", "rad/s or m/s", 0.0, 1e4),
    "acceleration": Range("an acceleration", "rad/s^2 or m/s^2", 0.0, 1e4),
    "gain": Range("a feedback gain", "1/s", 0.0, 1e3),  # executor and task gains: error -> velocity
    "error_gain": Range("an error coupling gain", "1/m", 0.0, 1e6),
    "weight": Range("a weight", "", 0.0, 1e6),  # task weights, Wx, Wq, joint and base weights
    "damping": Range("a damping", "", 0.0, 1e3),  # lambda of the WDLS and the QP regularisation
    "ratio": Range("a ratio", "", 0.0, 1.0),  # shares, probabilities, scales, per-tick fractions
    "singular_value": Range("a singular value of the arm Jacobian", "m/rad", 0.0, 100.0),
    "manipulability": Range("a manipulability", "m^3", 0.0, 100.0),
    # -- time
    "time_step": Range("a time step", "s", 1e-6, 1.0),  # control, simulation, engine, DMP and demo periods
    "duration": Range("a duration", "s", 0.0, 86400.0),  # run lengths, time constants, timeouts, ages: a day
    "time": Range("a time stamp", "s", -1e6, 1e6),  # demo timestamps, --start / --end of a recording
    "time_scale": Range("a DMP time scale (tau, or a run time in the DMP's phase time)", "", 1e-3, 1e4),
    "frequency": Range("a frequency", "Hz", 0.0, 1e4),  # camera fps, filter cutoffs, control rates
    # -- DMP
    "dmp_gain": Range("a DMP gain (alpha_y, beta_y, alpha_x, goal_alpha)", "", 0.0, 1e4),
    "dmp_weight": Range("a DMP forcing-term weight", "", -1e9, 1e9),  # learned ones: |w| ~ 1e2 to 1e4
    # -- dynamics (MuJoCo backend, URDF)
    "mass": Range("a link mass", "kg", 0.0, 1e4),
    "inertia": Range("a moment of inertia", "kg m^2", -1e4, 1e4),
    "force": Range("a force or torque limit", "N or N m", 0.0, 1e6),
    "servo_gain": Range("a velocity servo gain", "N s/m or N m s/rad", 0.0, 1e8),
    "armature": Range("an armature (reflected rotor inertia)", "kg or kg m^2", 0.0, 1e3),
    # -- camera
    "pixels": Range("an image size or focal length", "px", 0.0, 1e5),
    "pixel_error": Range("a reprojection error", "px", 0.0, 1e3),
    "blur": Range("a blur standard deviation", "px", 0.0, 100.0),
    "gray_level": Range("a gray level", "of 255", 0.0, 255.0),
    "angle_deg": Range("an angle in degrees", "deg", -360.0, 360.0),
    "distortion": Range("a distortion coefficient", "", -1e3, 1e3),
    # -- counts and the network
    "port": Range("a TCP port", "", 1, 65535),
}


#: the most samples one time series may have (run ticks, DMP rollout steps, demo samples): checked before allocating
MAX_SAMPLES = 500_000
#: the most basis functions of one DMP (the banded fit keeps them cheap; beyond this the centres alone are large)
MAX_BFS = 100_000
#: the most trials per goal of a comparison
MAX_TRIALS = 100_000


def violation(quantity: str, value: float) -> str | None:
    """None when ``value`` is within the sane range of ``quantity`` (a key of :data:`RANGES`), else the reason."""
    return RANGES[quantity].violation(value)
