"""placo's KinematicsSolver driven from the same task description as the QP resolver (SPEC 5).

Planar base -> placo: placo always adds a 6-dof floating base. wbqp writes a derived URDF (in a temporary folder)
whose root link ``wbqp_odom`` carries three joints ``wbqp_base_x`` (prismatic x), ``wbqp_base_y`` (prismatic y) and
``wbqp_base_yaw`` (revolute z) in front of the robot's root link, at the base height; the floating base is masked
(``mask_fbase(True)``), so placo's joints [wbqp_base_x, wbqp_base_y, wbqp_base_yaw, arm...] are exactly the
public q with the base velocity in world axes. Joints that the RobotModel locks become fixed joints.

Same problem: placo solves for dq = qd dt with the cost sum w ||A dq - b||^2 (weights not squared), so every
wbqp row W (J qd - v) becomes a placo task of weight W^2 with target "current + v dt": the frame task as a position
task (weight (weight Wx_p)^2, Wx = diag(Wx_p I3, Wx_o I3) required) and an orientation task
(target exp(w dt) R); a task of ``joint_rows`` (posture, base regularisation, base orientation: each row
w (qd_c - v) on one variable c) as one joints task per row, of weight w^2 and target q_c + v dt; the damping
lambda^2 ||Wr qd||^2 as placo's regularisation task with per-joint weights lambda^2 Wr_ii^2 minus placo's own
regularisation (:data:`PLACO_INTERNAL_REGULARIZATION`; Wr diagonal required). Every hard constraint (bounds and rows, G qd <= h) goes in as one
``add_joint_space_half_spaces_constraint`` A (q + dq) <= b with A = G, b = h dt + G q; placo's own joint and
velocity limits are off. placo has two priorities (hard, soft): problems with more than one level, the
manipulability task (placo's differs) or a non-diagonal Wx cannot be expressed and raise InputError.
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from wbqp.control.interface import Resolver, ResolverInput, ResolverOutput, Status
from wbqp.control.qp.problem import intersect_bounds
from wbqp.errors import InputError
from wbqp.tasks import FrameTask, TickContext

if TYPE_CHECKING:  # config builds this resolver (qp_from_node): a run-time import would be a cycle
    from wbqp.control.qp.config import QPParts

BASE_JOINTS = ("wbqp_base_x", "wbqp_base_y", "wbqp_base_yaw")

#: placo 0.10.2 adds this regularisation eps ||dq||^2 of its own (measured: its solutions equal the QP's with
#: lambda^2 + 1e-8 to 1e-11); the regularisation task gets lambda^2 Wr_ii^2 - eps so that the sum is the QP's.
PLACO_INTERNAL_REGULARIZATION = 1e-8


def placo_urdf(robot, folder: Path) -> Path:
    """Write the derived URDF (module docstring) into ``folder``; returns its path."""
    tree = ET.parse(robot.desc.urdf)
    root = tree.getroot()
    children = {j.find("child").get("link") for j in root.findall("joint")}
    root_link = next(lk.get("name") for lk in root.findall("link") if lk.get("name") not in children)
    for j in root.findall("joint"):
        if j.get("type") != "fixed" and j.get("name") not in robot.arm_joints:
            j.set("type", "fixed")
            for tag in ("axis", "limit", "mimic", "dynamics", "safety_controller"):
                for e in j.findall(tag):
                    j.remove(e)
    vmax = robot.v_max
    chain = [("wbqp_odom", None), ("wbqp_base_x_link", ("wbqp_base_x", "prismatic", "1 0 0", vmax[0])),
             ("wbqp_base_y_link", ("wbqp_base_y", "prismatic", "0 1 0", vmax[1])),
             (root_link, ("wbqp_base_yaw", "revolute", "0 0 1", vmax[2]))]
    parent = None
    for link, joint in chain:
        if link != root_link:
            ET.SubElement(root, "link", name=link)
        if joint is not None:
            name, kind, axis, v = joint
            el = ET.SubElement(root, "joint", name=name, type=kind)
            ET.SubElement(el, "parent", link=parent)
            ET.SubElement(el, "child", link=link)
            z = robot.base_height if name == "wbqp_base_x" else 0.0
            ET.SubElement(el, "origin", xyz=f"0 0 {float(z)!r}", rpy="0 0 0")
            ET.SubElement(el, "axis", xyz=axis)
            ET.SubElement(el, "limit", lower="-10000", upper="10000", effort="1000", velocity=repr(max(float(v), 1e-6)))
        parent = link
    path = folder / f"{robot.name}_placo.urdf"
    tree.write(path)
    return path


class PlacoResolver(Resolver):
    """The QP of :func:`wbqp.control.qp.config.qp_parts` solved by placo (module docstring)."""

    kind = "qp"

    def __init__(self, robot, parts: QPParts, dt: float = 0.01, name: str = "qp-placo"):
        import placo

        self.robot, self.name, self.parts = robot, name, parts
        tasks = parts.tasks
        if len({t.priority for t in tasks}) > 1:
            raise InputError("placo backend: placo has one soft level; the configuration has several priorities")
        if parts.base_locked:
            raise InputError("placo backend: needs a free base (the planar base is mapped to placo joints)")
        Wr = parts.Wr
        if np.any(Wr != np.diag(np.diag(Wr))):
            raise InputError("placo backend: needs a diagonal joint weight Wq")
        if parts.lm_damping > 0.0:
            raise InputError("placo backend: placo's damping is fixed; the configuration's lm_damping needs the QP "
                             "resolver (set lm_damping: 0 for placo)")
        self._dir = tempfile.TemporaryDirectory(prefix="wbqp_placo_")
        self.urdf = placo_urdf(robot, Path(self._dir.name))
        self.rw = placo.RobotWrapper(str(self.urdf), placo.Flags.ignore_collisions)
        self.solver = placo.KinematicsSolver(self.rw)
        self.solver.mask_fbase(True)
        self.solver.enable_joint_limits(False)
        self.solver.enable_velocity_limits(False)
        self.solver.dt = dt
        self.names = list(BASE_JOINTS) + list(robot.arm_joints)
        model = self.rw.model
        self._v_idx = np.array([model.joints[model.getJointId(n)].idx_v for n in self.names])
        self._q_idx = np.array([model.joints[model.getJointId(n)].idx_q for n in self.names])
        self.nq_placo, self.nv_placo = model.nq, model.nv
        self._hs_cols = self._q_idx if self._half_space_width() == model.nq else self._v_idx
        reg = self.solver.add_regularization_task(1.0)
        lam2 = parts.damping ** 2
        for k, n in enumerate(self.names):
            reg.set_joint_weight(n, max(lam2 * Wr[k, k] ** 2 - PLACO_INTERNAL_REGULARIZATION, 0.0))
        self._frame, self._joint_tasks = [], []
        q0 = robot.neutral()  # the context of the constant rows read below (joint_rows tasks)
        self._ctx = TickContext(robot, ResolverInput(0.0, dt, q0, np.zeros(robot.nv), np.zeros(6), np.zeros(3),
                                                     np.eye(3)), self._terms())
        robot.update(q0)
        for t in tasks:
            self._add_task(t)
        nrows = 2 * robot.nv + sum(r.max_rows for r in parts.rows)
        self._A = np.zeros((nrows, self._hs_width))
        self._b = np.zeros(nrows)
        self._hs = None
        self._lo = np.zeros(robot.nv)
        self._hi = np.zeros(robot.nv)

    def _half_space_width(self) -> int:
        """placo's versions differ on the column count of A (nq or nv): probe it once."""
        for width in (self.rw.model.nv, self.rw.model.nq):
            c = self.solver.add_joint_space_half_spaces_constraint(np.zeros((1, width)), np.ones(1))
            try:
                self.solver.solve(False)
                ok = True
            except RuntimeError:
                ok = False
            self.solver.remove_constraint(c)
            if ok:
                self._hs_width = width
                return width
        raise InputError("placo backend: cannot set up a joint-space half-space constraint")

    def _add_task(self, t) -> None:
        s = self.solver
        if isinstance(t, FrameTask):
            W = t.W
            wp, wo = W[0, 0], W[3, 3]
            if np.any(W != np.diag([wp] * 3 + [wo] * 3)):
                raise InputError("placo backend: the frame task's Wx must be diag(wp, wp, wp, wo, wo, wo)")
            pos = s.add_position_task(t.frame, np.zeros(3))
            pos.configure(f"{t.name}_position", "soft", wp ** 2)
            ori = None
            if wo != 0.0:
                ori = s.add_orientation_task(t.frame, np.eye(3))
                ori.configure(f"{t.name}_orientation", "soft", wo ** 2)
            self._frame.append((t, pos, ori))
        elif t.joint_rows:  # each row w (qd_c - v): its column and weight from the task's rows (constant)
            A = t.objective(self._ctx).A
            for row in range(A.shape[0]):
                nz = np.flatnonzero(A[row])
                if nz.shape[0] != 1:
                    raise InputError(f"placo backend: task '{t.name}' row {row} is not on one joint")
                col = int(nz[0])
                jt = s.add_joints_task()
                jt.configure(f"{t.name}_{self.names[col]}", "soft", float(A[row, col]) ** 2)
                self._joint_tasks.append((t, row, col, float(A[row, col]), jt))
        else:
            raise InputError(f"placo backend: task '{t.name}' ({type(t).__name__}) has no placo equivalent")

    def set_scene(self, scene, localised: bool = False) -> None:
        """The known map for the constraints that use one (:meth:`QPResolver.set_scene`)."""
        for c in self._terms():
            c.set_scene(scene, localised)

    def _terms(self) -> list:
        p = self.parts
        return [*p.tasks, *p.bounds, *p.rows]

    def reset(self, q0: np.ndarray) -> None:
        """No warm start to clear; the terms forget what they remember."""
        for c in self._terms():
            c.reset()

    def solve(self, inp: ResolverInput) -> ResolverOutput:
        robot, rw, dt, q = self.robot, self.rw, inp.dt, inp.q
        self.solver.dt = dt
        for n, v in zip(self.names, q):
            rw.set_joint(n, float(v))
        rw.update_kinematics()
        robot.update(q)  # wbqp's kinematics, for the terms' rows
        ctx = self._ctx.read(inp)
        for t, pos, ori in self._frame:
            T = rw.get_T_world_frame(t.frame)
            v = inp.twist
            if t.gain:  # the task's own v (twist plus pose feedback)
                v = np.linalg.lstsq(t.W, t.objective(ctx).b, rcond=None)[0]
            pos.target_world = T[:3, 3] + v[:3] * dt
            if ori is not None:
                ori.R_world_frame = pin.exp3(v[3:] * dt) @ T[:3, :3]
        rows = {}
        for t, row, col, w, jt in self._joint_tasks:  # row w (qd_c - v) -> target q_c + v dt
            b = rows.get(id(t))
            if b is None:
                b = rows[id(t)] = t.objective(ctx).b
            jt.set_joint(self.names[col], float(q[col]) + dt * float(b[row]) / w)
        self._set_half_spaces(ctx, q, dt)
        try:
            dq = self.solver.solve(False)
        except RuntimeError as exc:
            return ResolverOutput(np.zeros(robot.nv), Status.STOPPED, f"placo: {exc}", {})
        qd = dq[self._v_idx] / dt
        return ResolverOutput(qd, Status.OK, "", {})

    def _set_half_spaces(self, ctx: TickContext, q: np.ndarray, dt: float) -> None:
        lo, hi = self._lo, self._hi
        lo[:] = -np.inf
        hi[:] = np.inf
        for bc in self.parts.bounds:  # by precedence, as the QP resolver
            intersect_bounds(lo, hi, *bc.bounds(ctx))
        A, b = self._A, self._b
        A[:] = 0.0
        cols = self._hs_cols
        m = 0
        for sign, lim in ((1.0, hi), (-1.0, lo)):  # bounds as rows: sign qd_k <= sign lim_k
            k = np.flatnonzero(np.isfinite(lim))
            A[m + np.arange(k.size), cols[k]] = sign
            b[m:m + k.size] = sign * lim[k] * dt + sign * q[k]
            m += k.size
        for rc in self.parts.rows:
            G, h = rc.inequality(ctx)
            r = h.shape[0]
            A[m:m + r, cols] = G
            b[m:m + r] = h * dt + G @ q
            m += r
        if self._hs is None or self._hs.A.shape[0] != m:
            if self._hs is not None:
                self.solver.remove_constraint(self._hs)
            self._hs = self.solver.add_joint_space_half_spaces_constraint(A[:m], b[:m])
            self._hs.configure("limits_and_obstacles", "hard", 1.0)
        else:
            self._hs.A = A[:m]
            self._hs.b = b[:m]
