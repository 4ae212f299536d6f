"""Output files a command will write, checked before it does any work (a plan, a picture, a log)."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import InputError


def check_writable(flag: str, path: str | os.PathLike[str] | None) -> None:
    """InputError `FLAG: PATH: reason` when the file at `path` cannot be written: its folder missing or
    read-only, the path a folder, or the file read-only. None: nothing to write."""
    if path is None:
        return
    target = Path(path)
    folder = target.resolve().parent
    if not folder.is_dir():
        raise InputError(f"{flag}: {path}: the folder {folder} does not exist")
    if target.is_dir():
        raise InputError(f"{flag}: {path}: is a folder")
    if not os.access(folder, os.W_OK) or (target.exists() and not os.access(target, os.W_OK)):
        raise InputError(f"{flag}: {path}: cannot be written")
