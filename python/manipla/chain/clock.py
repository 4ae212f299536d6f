"""The one clock of the planner's figures: CPU seconds.

This process's CPU time (every thread) plus that of its children it has
waited for: the C compiler, when a set-up compiles the NLP. Every figure
of `PlanStats` (the total, the set-up, the initial path) and of an NLP
solve is a difference of this clock, so a part is never larger than its
whole, however loaded the machine is.
"""

from __future__ import annotations

import resource
import time


def cpu_time() -> float:
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime
