"""Why a robot or scene description was rejected."""

from ..core import InputError


class RobotModelError(InputError):
    """A robot file cannot be used: unreadable, unsupported joint, no tool frame."""


class SceneError(InputError):
    """A scene file breaks its schema or names something that does not exist."""
