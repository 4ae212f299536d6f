"""Which functions a system file may name as a kernel: registered factories only.

A system file names its kernels as "module:function". Without a check any
callable would do — `subprocess:run` would run a command — so a factory is
usable only once it declares itself with @kernel_factory (the shipped ones
do; a user's own kernel module does the same).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

MARK = "__manipla_kernel_factory__"

F = TypeVar("F", bound=Callable)


def kernel_factory(function: F) -> F:
    """Declare `function` a kernel factory that system files may name."""
    setattr(function, MARK, True)
    return function


def is_kernel_factory(function) -> bool:
    return callable(function) and getattr(function, MARK, False) is True
