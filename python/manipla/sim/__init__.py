"""MuJoCo simulation layer: scenes of the project's arms, effector drivers
(position and task-frame position/force modes), wrist F/T and camera sensors,
weld grasps, a physical 3×3×3 cube (puzzle_cube), and the shared world a
system file describes. Plain Python; the agent framework drives it."""

from .edp import ArmState, EffectorDriver
from .grasp import grasp, is_grasped, release
from .scene import Arm, Box, DualArmScene
from .sensors import Camera, RenderingUnavailable, wrist_wrench
from .task_frame import AXES, FORCE, POSITION, HybridGains, TaskFrameCommand
from .world import World, WorldSpecError

__all__ = [
    "AXES",
    "FORCE",
    "POSITION",
    "Arm",
    "ArmState",
    "Box",
    "Camera",
    "DualArmScene",
    "EffectorDriver",
    "HybridGains",
    "RenderingUnavailable",
    "TaskFrameCommand",
    "World",
    "WorldSpecError",
    "grasp",
    "is_grasped",
    "release",
    "wrist_wrench",
]
