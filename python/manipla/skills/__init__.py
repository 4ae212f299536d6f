"""Basic manipulation skills: named, parametrised actions with preconditions
and effects on a symbolic state, each realised by one control strategy.

A domain (e.g. the Rubik cell in ``manipla.rubik.domain``) defines its
skills; a plan is a timed sequence of skill steps, with steps of different
arms running in parallel where their times overlap; ``replay`` re-checks a
plan on the symbolic state and names the first violated precondition.
"""

from .control import ControlMode, position, position_force
from .plan import RawParams, SkillParams, SkillPlan, SkillStep
from .skill import PlanViolation, Skill, replay

__all__ = [
    "ControlMode",
    "PlanViolation",
    "RawParams",
    "Skill",
    "SkillParams",
    "SkillPlan",
    "SkillStep",
    "position",
    "position_force",
    "replay",
]
