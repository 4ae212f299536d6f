"""An agent-based control framework after MRROC++ (UI, MP, ECP, EDP, VSP).

Agents are an invariant shell (lifecycle, ports, loop, faults, log) around a
kernel of behaviours written as transition functions. In one process the
system is lock-stepped with simulation time and deterministic.
"""

from .agent import Agent, Kernel, Role
from .behaviour import DONE, Behaviour, Context
from .lifecycle import IllegalTransition, State
from .messages import (
    Command,
    Heartbeat,
    Image,
    JointState,
    JointTarget,
    Message,
    MessageError,
    Report,
    Wrench,
    decode,
    encode,
)
from .runlog import RunLog
from .system import System

__all__ = [
    "Agent",
    "Kernel",
    "Role",
    "DONE",
    "Behaviour",
    "Context",
    "IllegalTransition",
    "State",
    "Command",
    "Heartbeat",
    "Image",
    "JointState",
    "JointTarget",
    "Message",
    "MessageError",
    "Report",
    "Wrench",
    "decode",
    "encode",
    "RunLog",
    "System",
]
