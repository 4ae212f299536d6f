"""The cache folder every package keeps its built tables, graphs and libraries in.

One rule, the same as the cube's Rust core (`_cube.default_cache_dir`,
checked by a test): the folder given, else ``$MANIPLA_CACHE``, else
``$XDG_CACHE_HOME/manipla``, else ``~/.cache/manipla``. Each package uses a
sub-folder of its own (the cube's tables at the top, ``rubik/``, ``chain/``).
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_folder(path: str | os.PathLike[str] | None = None) -> Path:
    """The cache folder: `path`, else ``$MANIPLA_CACHE``, else the user cache."""
    if path is not None:
        return Path(path)
    if os.environ.get("MANIPLA_CACHE"):
        return Path(os.environ["MANIPLA_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "manipla"
