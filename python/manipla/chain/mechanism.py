"""A closed mechanism: serial arms closed through rigid grasps on one object.

Configuration q = [q_arm1, …, q_armK, θ_passive…]. The object pose is
computed through every arm; closure h(q) stacks the pose error between the
pose seen through arm 1 and through each other arm (eq. 7–9 of the seed).
A passive joint turns the part that an arm holds relative to the object
(a cube layer, a hinge): the arm's grasp is on the turned part.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..robots import casadi_fk
from ..robots.model import RobotModel
from ..robots.transforms import inverse

SOFTMIN_SHARPNESS = 2000.0  # 1/m; the soft minimum under-reports by ≤ ln(n)/2000 m
BATCHES_KEPT = 24  # mapped evaluators kept per mechanism (one per function and batch size)


class Batched:
    """A CasADi function mapped over a fixed number of points, evaluated straight into NumPy arrays.

    An ordinary call of a mapped function converts its arguments to DM and
    its results back (for 1000 points about as long as the evaluation
    itself); a FunctionBuffer reads and writes fixed arrays instead. Each
    call returns fresh arrays, shaped as the mapped function's outputs
    (column-major, as `np.asarray` of its DM results).
    """

    def __init__(self, fn: ca.Function, count: int):
        inputs = [ca.MX.sym(f"x{i}", fn.size1_in(i), fn.size2_in(i) * count) for i in range(fn.n_in())]
        mapped = fn.map(count)(*inputs)
        outputs = list(mapped) if isinstance(mapped, (list, tuple)) else [mapped]
        dense = ca.Function(f"{fn.name()}_{count}", inputs, [ca.densify(o) for o in outputs])
        self.shapes = [o.shape for o in outputs]
        self._args = [np.zeros(x.numel()) for x in inputs]
        self._res = [np.zeros(o.numel()) for o in outputs]
        self._buffer, self._evaluate = dense.buffer()
        # CasADi's stub asks for the size in bytes too; its binding takes it from the buffer.
        for i, arg in enumerate(self._args):
            self._buffer.set_arg(i, arg.data)  # type: ignore[call-arg]
        for i, res in enumerate(self._res):
            self._buffer.set_res(i, res.data)  # type: ignore[call-arg]

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        for buffer, value in zip(self._args, args):
            buffer[:] = np.asarray(value, dtype=float).ravel(order="F")
        self._evaluate()
        return [res.reshape(shape, order="F").copy() for res, shape in zip(self._res, self.shapes)]


@dataclass(frozen=True)
class PassiveJoint:
    """A revolute joint inside the object: the held part turns by θ about axis."""

    name: str
    axis: np.ndarray
    point: np.ndarray
    lower: float
    upper: float


@dataclass(frozen=True)
class Arm:
    """One arm of the mechanism: robot, base pose in the world, grasp."""

    robot: RobotModel
    base: np.ndarray
    grasp: np.ndarray  # tool pose in the frame of the part it holds
    passive: PassiveJoint | None = None
    spheres: list[tuple[str, np.ndarray, float]] = field(default_factory=list)


@dataclass(frozen=True)
class Box:
    centre: np.ndarray
    half_extents: np.ndarray
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    name: str = "box"


@dataclass(frozen=True)
class Floor:
    height: float = 0.0
    name: str = "floor"


def spheres_along(a: np.ndarray, b: np.ndarray, count: int, radius: float) -> list[tuple[np.ndarray, float]]:
    """count spheres with centres evenly spaced from a to b inclusive."""
    return [((1 - t) * a + t * b, radius) for t in np.linspace(0.0, 1.0, count)]


def capsule_spheres(robot: RobotModel) -> list[tuple[str, np.ndarray, float]]:
    """Default sphere model of a robot: its capsules, spheres ≤ 2r apart."""
    out = []
    for c in robot.capsules:
        count = max(2, int(np.ceil(np.linalg.norm(c.b - c.a) / (2 * c.radius))) + 1)
        out += [(c.body, p, r) for p, r in spheres_along(c.a, c.b, count, c.radius)]
    return out


def obstacle_clearance(centres: np.ndarray, radii: np.ndarray, obstacle: Box | Floor) -> np.ndarray:
    """Signed distance − radius of spheres (centres …×3, radii broadcast over …) to one obstacle:
    the formulas of `Mechanism._clearances`, in NumPy."""
    if isinstance(obstacle, Floor):
        return centres[..., 2] - obstacle.height - radii
    local = (centres - np.asarray(obstacle.centre, dtype=float)) @ np.asarray(obstacle.rotation, dtype=float)
    u = np.abs(local) - np.asarray(obstacle.half_extents, dtype=float)
    outside = np.sqrt(np.sum(np.maximum(u, 0.0) ** 2, axis=-1) + 1e-18)  # the same ε as the CasADi expression
    inside = np.minimum(u.max(axis=-1), 0.0)
    return outside + inside - radii


class Mechanism:
    """Arms, object spheres and obstacles, with CasADi and numpy evaluators."""

    def __init__(self, arms: list[Arm], object_spheres: list[tuple[np.ndarray, float]], obstacles: list[Box | Floor]):
        if len(arms) < 2:
            raise ValueError("a closed chain needs at least two arms")
        self.arms = arms
        self.object_spheres = object_spheres
        self.obstacles = obstacles
        sizes = [a.robot.nq for a in arms]
        self.arm_slices = [slice(sum(sizes[:k]), sum(sizes[: k + 1])) for k in range(len(arms))]
        self.passive = [a.passive for a in arms if a.passive is not None]
        self.nq = sum(sizes) + len(self.passive)
        self.lower = np.concatenate([a.robot.limits.lower for a in arms] + [[p.lower for p in self.passive]])
        self.upper = np.concatenate([a.robot.limits.upper for a in arms] + [[p.upper for p in self.passive]])
        inf = [np.inf] * len(self.passive)
        self.velocity_limit = np.concatenate([a.robot.limits.velocity for a in arms] + [inf])
        self.acceleration_limit = np.concatenate([a.robot.limits.acceleration for a in arms] + [inf])
        self.n_closure = 6 * (len(arms) - 1)
        self.n_spheres = sum(len(a.spheres) for a in arms) + len(object_spheres)
        self.solver_cache: dict = {}  # Transcription ↦ RitzNLP, filled by the planner
        self._batches: OrderedDict[tuple[str, int], Batched] = OrderedDict()
        self._compiled: dict[str, ca.Function] = {}  # helper name ↦ its compiled version (use_compiled)
        self._build()

    # --- symbolic model -------------------------------------------------
    def _object_pose_through(self, k: int, q: ca.SX):
        arm = self.arms[k]
        R, p = casadi_fk.tool_pose_function(arm.robot)(q[self.arm_slices[k]])
        Rb, pb = ca.DM(arm.base[:3, :3]), ca.DM(arm.base[:3, 3])
        Ginv = inverse(arm.grasp)
        R_tool, p_tool = ca.mtimes(Rb, R), pb + ca.mtimes(Rb, p)
        R_part = ca.mtimes(R_tool, ca.DM(Ginv[:3, :3]))
        p_part = p_tool + ca.mtimes(R_tool, ca.DM(Ginv[:3, 3]))
        if arm.passive is None:
            return R_part, p_part
        theta = q[sum(a.robot.nq for a in self.arms) + self.passive.index(arm.passive)]
        Rj = casadi_fk._axis_rotation(arm.passive.axis, -theta)
        c = ca.DM(arm.passive.point)
        # T_obj = T_part · J(θ)⁻¹ with J(θ) = Trans(c)·Rot(θ)·Trans(−c).
        return ca.mtimes(R_part, Rj), p_part + ca.mtimes(R_part, c - ca.mtimes(Rj, c))

    def _sphere_centres(self, q: ca.SX, R_obj, p_obj):
        columns, radii = [], []
        for k, arm in enumerate(self.arms):
            if not arm.spheres:
                continue
            pts = casadi_fk.points_function(arm.robot, [(b, c) for b, c, _ in arm.spheres])(q[self.arm_slices[k]])
            columns.append(ca.DM(arm.base[:3, 3]) + ca.mtimes(ca.DM(arm.base[:3, :3]), pts))
            radii += [r for _, _, r in arm.spheres]
        if self.object_spheres:
            local = ca.DM(np.array([c for c, _ in self.object_spheres]).T)
            columns.append(ca.repmat(p_obj, 1, local.shape[1]) + ca.mtimes(R_obj, local))
            radii += [r for _, r in self.object_spheres]
        return ca.horzcat(*columns), np.array(radii)

    def _clearances(self, centres, radii, obstacle) -> ca.SX:
        """Signed distance − radius of every sphere to one obstacle."""
        if isinstance(obstacle, Floor):
            return centres[2, :].T - obstacle.height - ca.DM(radii)
        local = ca.mtimes(ca.DM(obstacle.rotation.T), centres - ca.repmat(ca.DM(obstacle.centre), 1, centres.shape[1]))
        u = ca.fabs(local) - ca.repmat(ca.DM(obstacle.half_extents), 1, centres.shape[1])
        outside = ca.sqrt(ca.sum1(ca.fmax(u, 0) ** 2) + 1e-18)  # ε keeps d√ finite inside
        inside = ca.fmin(ca.fmax(ca.fmax(u[0, :], u[1, :]), u[2, :]), 0)
        return (outside + inside).T - ca.DM(radii)

    def _build(self):
        q = ca.SX.sym("q", self.nq)
        poses = [self._object_pose_through(k, q) for k in range(len(self.arms))]
        R1, p1 = poses[0]
        closure = []
        for Rk, pk in poses[1:]:
            M = ca.mtimes(R1.T, Rk)
            v = ca.vertcat(M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1])
            closure += [pk - p1, 2 * v / (1 + ca.trace(M))]
        h = ca.vertcat(*closure)
        self.closure_fn = ca.Function("closure", [q], [h])
        self.closure_jac_fn = ca.Function("closure_jac", [q], [h, ca.jacobian(h, q)])
        self.object_pose_fn = ca.Function("object_pose", [q], [R1, p1])
        centres, radii = self._sphere_centres(q, R1, p1)
        self.sphere_radii = radii
        self.sphere_centres_fn = ca.Function("sphere_centres", [q], [centres])
        per_obstacle = [self._clearances(centres, radii, o) for o in self.obstacles]
        all_clear = ca.vertcat(*per_obstacle) if per_obstacle else ca.SX.zeros(0, 1)
        self.clearances_fn = ca.Function("clearances", [q], [all_clear])
        soft = [-ca.logsumexp(-SOFTMIN_SHARPNESS * c) / SOFTMIN_SHARPNESS for c in per_obstacle]
        self.soft_clearance_fn = ca.Function("soft_clearance", [q], [ca.vertcat(*soft) if soft else ca.SX.zeros(0, 1)])
        Rd, pd, W = ca.SX.sym("Rd", 3, 3), ca.SX.sym("pd", 3), ca.SX.sym("W", 6)
        M = ca.mtimes(Rd.T, R1)
        v = ca.vertcat(M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1])
        e = ca.vertcat(p1 - pd, 2 * v / (1 + ca.trace(M)))
        self.tracking_fn = ca.Function("tracking", [q, Rd, pd, W], [ca.sum1(W * e * e)])
        self.tracking_jac_fn = ca.Function("tracking_jac", [q, Rd, pd], [e, ca.jacobian(e, q)])
        Ro, po = ca.SX.sym("Ro", 3, 3), ca.SX.sym("po", 3)
        if self.object_spheres and self.obstacles:
            local = ca.DM(np.array([c for c, _ in self.object_spheres]).T)
            obj_centres = ca.repmat(po, 1, local.shape[1]) + ca.mtimes(Ro, local)
            obj_radii = np.array([r for _, r in self.object_spheres])
            obj_clear = ca.mmin(ca.vertcat(*[self._clearances(obj_centres, obj_radii, o) for o in self.obstacles]))
        else:
            obj_clear = ca.SX(np.inf)
        self.object_clearance_fn = ca.Function("object_clearance", [Ro, po], [obj_clear])

    # --- numeric helpers ------------------------------------------------
    def helper_functions(self) -> list[ca.Function]:
        """The functions the planner evaluates in batches outside the NLP (projection, initial
        path, dense check): compiled beside the NLP when it is (`use_compiled`)."""
        return [self.closure_fn, self.closure_jac_fn, self.sphere_centres_fn, self.tracking_jac_fn]

    def use_compiled(self, library) -> None:
        """Evaluate the helper functions from a compiled library that exports them by name."""
        if not self._compiled:
            self._compiled = {fn.name(): ca.external(fn.name(), str(library)) for fn in self.helper_functions()}
            self._batches.clear()

    def batched(self, fn: ca.Function, count: int) -> Batched:
        """fn (one of this mechanism's functions) mapped over count points, kept for reuse;
        its compiled version where `use_compiled` gave one."""
        key = (fn.name(), count)
        batch = self._batches.get(key)
        if batch is None:
            batch = self._batches[key] = Batched(self._compiled.get(fn.name(), fn), count)
            if len(self._batches) > BATCHES_KEPT:
                self._batches.popitem(last=False)
        else:
            self._batches.move_to_end(key)
        return batch

    def sphere_centres(self, Q: np.ndarray) -> np.ndarray:
        """Every sphere's centre at each row of Q: points × spheres × 3."""
        Q = np.array(Q, dtype=float, ndmin=2)
        (centres,) = self.batched(self.sphere_centres_fn, Q.shape[0])(Q.T)
        return centres.T.reshape(Q.shape[0], self.n_spheres, 3)

    def min_clearance(self, Q: np.ndarray) -> np.ndarray:
        """The smallest sphere clearance at each row of Q, exact (not soft): the formulas of
        `clearances_fn` evaluated in NumPy on the sphere centres."""
        Q = np.array(Q, dtype=float, ndmin=2)
        if not self.obstacles:
            return np.full(Q.shape[0], np.inf)
        centres = self.sphere_centres(Q)
        return np.min([obstacle_clearance(centres, self.sphere_radii, o).min(axis=1) for o in self.obstacles], axis=0)

    def closure(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(self.closure_fn(q)).ravel()

    def object_pose(self, q: np.ndarray) -> np.ndarray:
        R, p = self.object_pose_fn(q)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = np.asarray(R), np.asarray(p).ravel()
        return T

    def split(self, q: np.ndarray) -> list[np.ndarray]:
        """Joint vector of each arm (passive joints left out)."""
        return [np.asarray(q)[s] for s in self.arm_slices]

    def project(self, Q: np.ndarray, tol: float = 1e-13, max_iter: int = 12) -> tuple[np.ndarray, np.ndarray]:
        """Newton (minimum-norm) projection of each row of Q onto h(q) = 0.

        Returns the projected rows and the final residual norm of each row
        (infinite or NaN for a row where the iteration broke down, e.g. at a
        singular configuration far from the manifold; it never raises).
        """
        Q = np.array(Q, dtype=float, ndmin=2)
        batch = self.batched(self.closure_jac_fn, Q.shape[0])
        for _ in range(max_iter):
            H, J = batch(Q.T)
            H = H.T  # m × nc
            J = J.reshape(self.n_closure, Q.shape[0], self.nq).transpose(1, 0, 2)
            norms = np.linalg.norm(H, axis=1)
            finite = np.isfinite(norms) & np.isfinite(J).all(axis=(1, 2))
            if not (norms[finite] > tol).any():
                return Q, norms  # the residuals at Q, just evaluated
            H[~finite], J[~finite] = 0.0, 0.0
            JJt = J @ J.transpose(0, 2, 1)
            JJt[~finite] = np.eye(self.n_closure)
            try:
                step = np.linalg.solve(JJt, H[:, :, None])
            except np.linalg.LinAlgError:  # a singular row: the pseudo-inverse there
                step = np.linalg.pinv(JJt) @ H[:, :, None]
            Q = Q - (J.transpose(0, 2, 1) @ step)[:, :, 0]
        return Q, self.closure_norms(Q)

    def closure_norms(self, Q: np.ndarray) -> np.ndarray:
        """‖h(q)‖ of every row of Q."""
        Q = np.array(Q, dtype=float, ndmin=2)
        (H,) = self.batched(self.closure_fn, Q.shape[0])(Q.T)
        return np.linalg.norm(H, axis=0)
