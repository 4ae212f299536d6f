"""Per-user kinematics workspaces for modules that compute with robots in free functions.

A RobotModel is immutable; its scratch space is a `Kinematics`. A module
that computes kinematics often (a planner's collision checks, a checker)
keeps a `Workspaces` of its own: one Kinematics per robot and per thread,
made on first use. No two modules, and no two threads, then write the same
Pinocchio Data.
"""

from __future__ import annotations

import threading
import weakref

from .model import Kinematics, RobotModel


class Workspaces:
    def __init__(self) -> None:
        self._local = threading.local()

    def of(self, robot: RobotModel) -> Kinematics:
        """This thread's workspace for `robot` (kept while the robot lives)."""
        mine = getattr(self._local, "by_robot", None)
        if mine is None:
            mine = self._local.by_robot = weakref.WeakKeyDictionary()
        kinematics = mine.get(robot)
        if kinematics is None:
            kinematics = mine[robot] = robot.kinematics()
        return kinematics
