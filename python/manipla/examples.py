"""Where the example files are: the repository's ``examples/`` folder.

The demos read a few of them (the dual-arm agents system, the closed-chain
scene). They are not part of the installed package, so they are looked for in
``$MANIPLA_EXAMPLES`` (a copy of the repository's ``examples/`` folder), then in
the source checkout this package runs from; a demo also takes the file itself
from its user (``--system``, ``--scene``).
"""

from __future__ import annotations

import os
from pathlib import Path

from .core import InputError

ENV = "MANIPLA_EXAMPLES"


class ExampleNotFound(InputError, FileNotFoundError):
    """An example file that is in none of the places it is looked for; the message says where it was
    looked for and how to give it (a ValueError too: the command line reports it as its bad input)."""


def checkout_examples() -> Path | None:
    """The ``examples/`` folder of the source checkout this package runs from (python/manipla in the
    repository), or None when the package is installed elsewhere."""
    package = Path(__file__).resolve().parent
    folder = package.parents[1] / "examples"
    return folder if package.parent.name == "python" and folder.is_dir() else None


def example(name: str, given: str | os.PathLike[str] | None = None, option: str | None = None) -> Path:
    """The example file ``examples/<name>``, or `given` (the user's file) when there is one.

    Looked for in ``$MANIPLA_EXAMPLES``, then in the source checkout; `option` names the command-line
    option that gives the file, for the error's advice."""
    if given is not None:
        path = Path(given)
        if not path.is_file():
            raise ExampleNotFound(f"{path}: no such file")
        return path
    tried = []
    env = os.environ.get(ENV)
    if env:
        tried.append(Path(env) / name)
    checkout = checkout_examples()
    if checkout is not None:
        tried.append(checkout / name)
    for path in tried:
        if path.is_file():
            return path
    where = f" (looked in {', '.join(str(p) for p in tried)})" if tried else ""
    advice = f"give the file with {option}, or " if option else ""
    raise ExampleNotFound(
        f"example file examples/{name} not found{where}: manipla is installed without the "
        f"repository's examples/; {advice}set {ENV} to a copy of that folder"
    )
