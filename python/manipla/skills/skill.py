"""A skill: parameters, preconditions and effects on a symbolic state."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Callable, Generic, TypeVar

from ..core import InputError
from .plan import SkillParams

State = Any  # a domain's immutable symbolic state
P = TypeVar("P")


class PlanViolation(InputError):
    """A plan step whose preconditions do not hold in the state it meets."""

    def __init__(self, index: int, skill: str, reason: str):
        super().__init__(f"step {index} ({skill}): {reason}")
        self.index, self.skill, self.reason = index, skill, reason


@dataclass(frozen=True)
class Skill(Generic[P]):
    """name; the type of its parameters (a struct whose class names the keys it needs in
    `REQUIRED`); violations(state, arm, params) → list of reasons (empty when the skill may run);
    effect(state, arm, params) → state."""

    name: str
    params_type: type[P]
    violations: Callable[[State, int | None, P], list[str]]
    effect: Callable[[State, int | None, P], State]

    @property
    def parameters(self) -> tuple[str, ...]:
        """The names of the parameters the skill needs."""
        return tuple(getattr(self.params_type, "REQUIRED", ()))

    def apply(self, state: State, arm: int | None, params: SkillParams, index: int = 0) -> State:
        if not isinstance(params, self.params_type):
            given = dict(params) if isinstance(params, Mapping) else params.to_dict()
            missing = [p for p in self.parameters if p not in given]
            if missing:
                raise PlanViolation(index, self.name, f"missing parameter(s) {', '.join(missing)}")
            raise PlanViolation(index, self.name, f"parameters {given} are not a {self.params_type.__name__}")
        reasons = self.violations(state, arm, params)
        if reasons:
            raise PlanViolation(index, self.name, "; ".join(reasons))
        return self.effect(state, arm, params)


def replay(steps, skills: dict[str, Skill], state: State) -> State:
    """Apply every step in order; raises PlanViolation at the first that cannot run."""
    for i, step in enumerate(steps):
        skill = skills.get(step.skill)
        if skill is None:
            raise PlanViolation(i, step.skill, f"unknown skill (known: {', '.join(sorted(skills))})")
        state = skill.apply(state, step.arm, step.params, i)
    return state
