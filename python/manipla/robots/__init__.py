"""Robot and scene models: MJCF/URDF arms via Pinocchio, CasADi kinematics."""

from .errors import RobotModelError, SceneError
from .model import Capsule, JointLimits, Kinematics, RobotModel
from .workspace import Workspaces

__all__ = ["Capsule", "JointLimits", "Kinematics", "RobotModel", "RobotModelError", "SceneError", "Workspaces"]
