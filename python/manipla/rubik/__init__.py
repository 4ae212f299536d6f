"""Dual-arm Rubik's cube task planning: from a scrambled cube to a checked skill plan.

>>> from manipla.cube import Cube
>>> from manipla.rubik import load_cell, plan_rubik
>>> plan = plan_rubik(Cube.from_moves("R U F'"), load_cell())   # doctest: +SKIP
>>> plan.status, plan.chosen.moves, plan.skills.duration        # doctest: +SKIP

See docs/rubik.md for the method; ``manipla rubik --help`` for the CLI. The
names below load on first use, so that the command line's other parts do not
import CasADi, Pinocchio and OMPL.
"""

from importlib import import_module

_EXPORTS = {
    "Cell": "cell",
    "CellError": "cell",
    "load_cell": "cell",
    "CheckReport": "check",
    "check_plan": "check",
    "CostModel": "costs",
    "ALL_GRASPS": "grasps",
    "Grasp": "grasps",
    "PlanFileError": "planfile",
    "plan_to_dict": "planfile",
    "read_plan": "planfile",
    "write_plan": "planfile",
    "RubikOptions": "planner",
    "RubikPlan": "planner",
    "plan_rubik": "planner",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'manipla.rubik' has no attribute {name!r}")
    return getattr(import_module(f".{_EXPORTS[name]}", __name__), name)
