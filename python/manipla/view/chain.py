"""A closed-chain trajectory in the viewer: the arms (their MJCF files, in MuJoCo at their bases),
the object they carry (its collision spheres) and the obstacles, along q(t).

The trajectory file (`manipla chain plan SCENE --trajectory FILE`) holds
the scene and where it is, so the mechanism is built as the planner built
it (`chain.scene.scene_from_dict`); the object rides with the first arm's
grasp (`Mechanism.object_pose`), and the panel gives the joints, the
object's pose and how far the chain is from closed at that time.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import trimesh

from .mjscene import MujocoScene, merged
from .timeline import Step


class ChainScene:
    title = "closed-chain trajectory"

    def __init__(self, server, trajectory: dict, source: Path):
        from manipla.chain.scene import scene_from_dict
        from manipla.robots.transforms import pose
        from manipla.sim.scene import Box, DualArmScene

        scene_file = trajectory.get("scene_file")
        base_dir = (source.parent / scene_file).parent if scene_file else source.parent
        problem, _, data = scene_from_dict(trajectory["scene"], base_dir=base_dir)
        self.mechanism = mech = problem.mechanism
        self.t = np.asarray(trajectory["t"], float)
        self.q = np.asarray(trajectory["q"], float)
        if self.q.ndim != 2 or self.q.shape != (len(self.t), mech.nq) or len(self.t) < 2:
            raise ValueError(f"the trajectory needs {mech.nq} joint values at each of its times")
        if np.any(np.diff(self.t) <= 0):
            raise ValueError("the trajectory's times must increase")
        arms = []
        for k, spec in enumerate(data["arms"]):
            robot = spec["robot"]
            if robot.endswith((".urdf", ".URDF")):
                raise ValueError(f"arms/{k}: the viewer draws arms from MJCF; {robot} is URDF")
            arms.append(
                (
                    str(base_dir / robot) if robot.endswith(".xml") else robot,
                    mech.arms[k].base,
                    spec.get("name", f"arm{k}"),
                )
            )
        blocks = [
            Box(f"obstacle{i}", ob.half_extents, pose(ob.centre, ob.rotation), rgba=(0.75, 0.55, 0.35, 1.0))
            for i, ob in enumerate(mech.obstacles)
            if hasattr(ob, "half_extents")
        ]
        self.sim = DualArmScene.build(arms, blocks=blocks)
        self.names = [name for _, _, name in arms]
        self.view = MujocoScene(server, self.sim.model, "/chain")
        spheres = [
            trimesh.creation.icosphere(subdivisions=2, radius=r).apply_translation(c) for c, r in mech.object_spheres
        ]
        self.object = server.scene.add_frame("/object", show_axes=False)
        if spheres:
            whole = merged(spheres)
            server.scene.add_mesh_simple(
                "/object/spheres",
                np.asarray(whole.vertices, np.float32),
                np.asarray(whole.faces, np.uint32),
                color=(70, 130, 180),
            )
        self.duration = float(self.t[-1])
        name = data.get("object", {}).get("name", "the object")
        self.steps = [
            Step(
                f"carry {name} from start to goal",
                0.0,
                self.duration,
                f"{len(mech.arms)} arms, {mech.nq} joints, {len(self.t)} samples over "
                f"{self.duration:.2f} s; scene {data.get('name', '')}".rstrip(),
            )
        ]
        bases = np.array([a.base[:3, 3] for a in mech.arms])
        centre = (bases.mean(axis=0) + mech.object_pose(self.q[0])[:3, 3]) / 2
        span = max(1.0, float(np.ptp(bases[:, 0])), float(np.ptp(bases[:, 1])))
        self.views = {
            "arms": (tuple(centre + [0.2 * span, -1.1 * span, 0.6 * span]), tuple(centre)),
            "from above": (tuple(centre + [0.0, -0.05, 1.6 * span]), tuple(centre)),
            "along the bases": (tuple(centre + [-1.1 * span, -0.3 * span, 0.4 * span]), tuple(centre)),
        }

    def q_at(self, t: float) -> np.ndarray:
        """Joints at time t, linear between the samples."""
        return np.array([np.interp(t, self.t, self.q[:, j]) for j in range(self.q.shape[1])])

    def pose(self, t: float) -> np.ndarray:
        q = self.q_at(t)
        for name, qk in zip(self.names, self.mechanism.split(q)):
            self.sim.data.qpos[self.sim.arm(name).qpos] = qk
        mujoco.mj_kinematics(self.sim.model, self.sim.data)
        return q

    def show(self, t: float) -> str:
        from scipy.spatial.transform import Rotation

        q = self.pose(t)
        T = self.mechanism.object_pose(q)
        x, y, z, w = Rotation.from_matrix(T[:3, :3]).as_quat()
        self.view.update(self.sim.data)
        self.object.position, self.object.wxyz = tuple(T[:3, 3]), (w, x, y, z)
        rpy = np.degrees(Rotation.from_matrix(T[:3, :3]).as_euler("xyz"))
        joints = "\n".join(
            f"- {name}: " + ", ".join(f"{np.degrees(v):.1f}" for v in qk) + " °"
            for name, qk in zip(self.names, self.mechanism.split(q))
        )
        return (
            f"joints\n{joints}\n\nobject at ({T[0, 3]:.3f}, {T[1, 3]:.3f}, {T[2, 3]:.3f}) m, "
            f"roll/pitch/yaw {rpy[0]:.1f}/{rpy[1]:.1f}/{rpy[2]:.1f}°\n\n"
            f"closure residual {np.linalg.norm(self.mechanism.closure(q)):.1e} (joints linear between samples)"
        )
