"""Agent lifecycle, after ROS 2 managed nodes.

unconfigured ─configure→ inactive ─activate→ active
     ↑ cleanup ─────────────┘ ↑ deactivate ──┘
any state except finalized ─shutdown→ finalized
"""

from __future__ import annotations

from enum import Enum

from ..core import ManiplaError


class State(str, Enum):
    UNCONFIGURED = "unconfigured"
    INACTIVE = "inactive"
    ACTIVE = "active"
    FINALIZED = "finalized"


TRANSITIONS: dict[str, dict[State, State]] = {
    "configure": {State.UNCONFIGURED: State.INACTIVE},
    "activate": {State.INACTIVE: State.ACTIVE},
    "deactivate": {State.ACTIVE: State.INACTIVE},
    "cleanup": {State.INACTIVE: State.UNCONFIGURED},
    "shutdown": {State.UNCONFIGURED: State.FINALIZED, State.INACTIVE: State.FINALIZED, State.ACTIVE: State.FINALIZED},
}


class IllegalTransition(ManiplaError, RuntimeError):
    """A lifecycle transition asked for in a state that does not allow it."""


def next_state(state: State, transition: str) -> State:
    if transition not in TRANSITIONS:
        raise IllegalTransition(f"unknown transition {transition!r}; one of {sorted(TRANSITIONS)}")
    allowed = TRANSITIONS[transition]
    if state not in allowed:
        raise IllegalTransition(f"cannot {transition} from {state.value}")
    return allowed[state]
