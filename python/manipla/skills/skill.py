"""A skill: parameters, preconditions and effects on a symbolic state."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from ..core import InputError

State = Any  # a domain's immutable symbolic state


class PlanViolation(InputError):
    """A plan step whose preconditions do not hold in the state it meets."""

    def __init__(self, index: int, skill: str, reason: str):
        super().__init__(f"step {index} ({skill}): {reason}")
        self.index, self.skill, self.reason = index, skill, reason


@dataclass(frozen=True)
class Skill:
    """name; required parameter names; violations(state, arm, params) → list of
    reasons (empty when the skill may run); effect(state, arm, params) → state."""

    name: str
    parameters: tuple[str, ...]
    violations: Callable[[State, int | None, dict], list[str]]
    effect: Callable[[State, int | None, dict], State]

    def apply(self, state: State, arm: int | None, params: dict, index: int = 0) -> State:
        missing = [p for p in self.parameters if p not in params]
        if missing:
            raise PlanViolation(index, self.name, f"missing parameter(s) {', '.join(missing)}")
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
