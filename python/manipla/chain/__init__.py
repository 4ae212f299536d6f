"""Closed-chain path planning: the seed's variational B-spline (Ritz) method.

>>> from manipla.chain import load_scene, plan_closed_chain
>>> problem, options, _ = load_scene("examples/chain/beam_over_box.yaml")
>>> result = plan_closed_chain(problem, options)
>>> result.status, result.stats.dense_residual
"""

from .mechanism import Arm, Box, Floor, Mechanism, PassiveJoint
from .planner import ClosedChainPath, ClosedChainProblem, ClosedChainResult, PlannerOptions, plan_closed_chain
from .scene import load_scene, scene_from_dict

__all__ = [
    "Arm",
    "Box",
    "Floor",
    "Mechanism",
    "PassiveJoint",
    "ClosedChainPath",
    "ClosedChainProblem",
    "ClosedChainResult",
    "PlannerOptions",
    "plan_closed_chain",
    "load_scene",
    "scene_from_dict",
]
