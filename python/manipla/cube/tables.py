"""Where the two-phase tables live, and building them with a progress bar.

Tables are built on first use (about 9 s on 2 cores) and cached under
``$MANIPLA_CACHE`` (default: the user cache folder, ``~/.cache/manipla``).
Each file carries a format version and a checksum, its values must be
counted as the committed depth histogram says, and its payload's checksum
must be the committed table's (which sees two entries swapped); a missing, truncated,
corrupt, altered or stale file is rebuilt, never used. A table path that is
not a regular file (a FIFO, say) raises
:class:`~manipla.cube.errors.TableCacheError`, as does a
folder that cannot be written (before any build). Ctrl-C stops a build, or a load (within 0.15 s);
nothing is cached then. Temporary files of writers that died are removed
(docs/cube.md, *The table cache*, gives the rule).
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

from manipla import _cube
from manipla.core import cache_folder
from manipla.core.cache import cache_folder_text
from manipla.cube.errors import TableCacheError, brief


def cache_dir(path: str | os.PathLike[str] | None = None) -> Path:
    """The table folder: ``path``, else ``$MANIPLA_CACHE``, else the user cache (`core.cache_folder`,
    whose rule the Rust core's default follows)."""
    return cache_folder(path)


def core_dir(path: str | os.PathLike[str] | None = None) -> str:
    """The table folder as the Rust core is handed it. A path that is no file name at all (a lone
    surrogate that stands for no undecodable byte, such as ``"\\ud800"``) raises
    :class:`~manipla.cube.errors.TableCacheError` here, where the binding's own conversion would panic."""
    folder = cache_folder_text(path)
    try:
        os.fsencode(folder)
    except UnicodeEncodeError as e:
        raise TableCacheError(
            f"table cache: {brief(folder)} is no file name: character {e.start} is a lone surrogate"
        ) from None
    return folder


@dataclass(frozen=True)
class TableFile:
    name: str
    path: Path
    size_bytes: int | None
    state: str  # "valid", "missing" or "invalid: <why>"


def table_files(path: str | os.PathLike[str] | None = None) -> list[TableFile]:
    """Every table file, its size and whether it is usable."""
    return [TableFile(n, Path(p), s, st) for n, p, s, st in _cube.table_files(core_dir(path))]


class _ProgressBar:
    """tqdm bars, one per table, fed by the Rust builder."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.bars: dict[str, object] = {}
        self.making: str | None = None  # the bar being made (and drawn, before it is kept)

    def __call__(self, name: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        from tqdm import tqdm

        bar = self.bars.get(name)
        if bar is None:
            self.making = name
            bar = self.bars[name] = tqdm(
                total=total, desc=f"building {name}", unit=" entries", unit_scale=True, file=sys.stderr
            )
            self.making = None
        bar.update(done - bar.n)  # type: ignore[attr-defined]
        if done >= total:
            bar.close()  # type: ignore[attr-defined]

    def callback(self) -> _ProgressBar | None:
        return self if self.enabled else None

    def __enter__(self) -> _ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        # A build stopped (Ctrl-C) leaves its bar open mid-line: end it, so that what is printed
        # next (the command line's "interrupted") starts a line of its own. A Ctrl-C soon after a
        # bar shows can land while tqdm makes it, after its first drawing and before it is kept.
        if self.making is not None and self.making not in self.bars:
            sys.stderr.write("\n")
        for bar in self.bars.values():
            bar.close()  # type: ignore[attr-defined]


PRESETS = ("small", "fast", "large")
# Files each preset needs: "fast" adds the two-phase solver's 564 MB phase-1
# move table, "large" the optimal solver's 795 MiB edge table.
TWO_PHASE_FILES = ("phase1_prune", "phase2_prune", "cornslice_prune")
PRESET_FILES = {
    "small": (*TWO_PHASE_FILES, "corners_pdb"),
    "fast": (*TWO_PHASE_FILES, "phase1_moves", "corners_pdb"),
    "large": (*TWO_PHASE_FILES, "corners_pdb", "optimal_large_prune"),
}


def load(
    path: str | os.PathLike[str] | None = None,
    progress: bool | None = None,
    optimal: bool = False,
    preset: str = "small",
) -> Path:
    """Load the two-phase tables of ``preset`` into this process, building
    any that is not valid; with ``optimal``, the optimal solver's tables of
    ``preset`` too. Presets: ``"small"``; ``"fast"``, the two-phase
    solver's move table (564 MB more, about twice as fast); ``"large"``,
    the optimal solver's edge table (795 MiB more; its two-phase tables are
    ``small``'s).

    ``progress``: show bars while building (default: when stderr is a terminal).
    """
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {PRESETS}, not {brief(preset)}")
    folder = cache_dir(path)
    core = core_dir(folder)
    if progress is None:
        progress = sys.stderr.isatty()
    with _ProgressBar(progress) as bars:
        _cube.load_tables(core, bars.callback(), preset)
        if optimal:
            _cube.load_optimal_tables(core, preset, bars.callback())
    return folder
