"""Why a robot or scene description was rejected."""


class RobotModelError(ValueError):
    """A robot file cannot be used: unreadable, unsupported joint, no tool frame."""


class SceneError(ValueError):
    """A scene file breaks its schema or names something that does not exist."""
