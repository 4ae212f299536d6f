"""The cache folder every package keeps its built tables, graphs and libraries in.

One rule, the same as the cube's Rust core (`_cube.default_cache_dir`,
checked by a test): the folder given, else ``$MANIPLA_CACHE``, else
``$XDG_CACHE_HOME/manipla``, else ``~/.cache/manipla``. Each package uses a
sub-folder of its own (the cube's tables at the top, ``rubik/``, ``chain/``).
"""

from __future__ import annotations

import functools
import os
from pathlib import Path


def cache_folder(path: str | os.PathLike[str] | None = None) -> Path:
    """The cache folder: `path`, else ``$MANIPLA_CACHE``, else the user cache."""
    return Path(cache_folder_text(path))


def cache_folder_text(path: str | os.PathLike[str] | None = None) -> str:
    """`cache_folder` as a string, cheaply: a solve of a fraction of a
    millisecond looks the folder up on every call."""
    if path is not None:
        return os.fspath(path)
    return _default_folder(os.environ.get("MANIPLA_CACHE"), os.environ.get("XDG_CACHE_HOME"), os.environ.get("HOME"))


@functools.lru_cache(maxsize=16)
def _default_folder(manipla_cache: str | None, xdg_cache_home: str | None, home: str | None) -> str:
    if manipla_cache:
        return manipla_cache
    base = xdg_cache_home or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "manipla")
