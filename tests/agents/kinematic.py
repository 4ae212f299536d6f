"""A kinematic EDP kernel for framework tests: joints follow targets at a bounded speed.

The framework tests are about processes, messages and faults, not dynamics;
the MuJoCo EDP is tested on its own in tests/sim.
"""

from dataclasses import dataclass

import numpy as np

from manipla.agents import JointState, Kernel


@dataclass
class Follow:
    edp: str
    n: int
    speed: float
    name: str = "follow"

    def initialise(self, ctx):
        ctx.memory["q"] = np.zeros(self.n)

    def step(self, ctx):
        target = ctx.latest(f"{self.edp}/target")
        if target is not None:
            q = ctx.memory["q"]
            ctx.memory["q"] = q + np.clip(np.asarray(target.q) - q, -self.speed * ctx.period,
                                          self.speed * ctx.period)
        return [(f"{self.edp}/state", JointState(ctx.memory["q"].tolist(), [0.0] * self.n))]

    def terminal(self, ctx):
        return None


def kinematic_edp(name: str, n: int = 5, speed: float = 1.0) -> Kernel:
    return Kernel([Follow(name, n, speed)], subscriptions=[f"{name}/target"])
