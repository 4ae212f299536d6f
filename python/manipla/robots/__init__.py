"""Robot and scene models: MJCF/URDF arms via Pinocchio, CasADi kinematics."""

from .errors import RobotModelError, SceneError
from .model import Capsule, JointLimits, RobotModel

__all__ = ["Capsule", "JointLimits", "RobotModel", "RobotModelError", "SceneError"]
