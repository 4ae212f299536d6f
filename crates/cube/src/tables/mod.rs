//! Move tables, symmetry-reduced coordinates and pruning tables: everything
//! the two-phase search looks up, built once per process and cached on disk.

pub mod axis;
pub mod cache;
pub mod memory;
pub mod move_tables;
pub mod phase1_moves;
pub mod pruning;
pub mod sym_classes;

use crate::error::CubeError;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

pub use move_tables::MoveTables;
pub use phase1_moves::Phase1MoveTable;
pub use pruning::{CornSliceTable, DepthTable, Mod3Table};
pub use sym_classes::SymClasses;

/// Called with (table name, work done, work total) while tables are built,
/// from the thread that asked for them, at least every 50 ms; `Break`
/// stops the build at once (the Python layer breaks on Ctrl-C). Loads call
/// it too, with the name [`POLL`] and no counts, every 20 ms or so of a
/// long read or computation: nothing to report, only a chance to stop.
pub type Progress<'a> = &'a (dyn Fn(&str, u64, u64) -> ControlFlow<()> + Sync);

/// The table name of a call that reports nothing (see [`Progress`]): a
/// reporter shows no bar for it, and only looks for a reason to stop.
pub const POLL: &str = "";

/// A progress callback that reports nothing and never stops a build.
pub fn no_progress(_: &str, _: u64, _: u64) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

/// Asks `progress` whether to stop, at most once per [`Poller::EVERY`]:
/// cheap enough to call in a loop that loads a table.
pub struct Poller<'a> {
    progress: Progress<'a>,
    last: std::time::Instant,
}

impl<'a> Poller<'a> {
    /// Often enough that a Ctrl-C acts within a fraction of a second, seldom
    /// enough that taking Python's lock for each poll costs nothing.
    pub const EVERY: std::time::Duration = std::time::Duration::from_millis(20);

    pub fn new(progress: Progress<'a>) -> Self {
        Poller { progress, last: std::time::Instant::now() }
    }

    /// `Break` when the callback says to stop (asked only if `EVERY` has passed).
    pub fn check(&mut self) -> ControlFlow<()> {
        if self.last.elapsed() < Self::EVERY {
            return ControlFlow::Continue(());
        }
        self.last = std::time::Instant::now();
        (self.progress)(POLL, 0, 0)
    }
}

/// Which tables the two-phase solver uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TwoPhasePreset {
    /// The mod-3 phase-1 table (35 MB) with the phase-2 tables: 90 MB in all.
    Small,
    /// Adds the phase-1 move table (564 MB), which makes phase 1 about twice
    /// as fast: 654 MB in all.
    Fast,
}

impl TwoPhasePreset {
    pub fn parse(name: &str) -> Option<TwoPhasePreset> {
        match name {
            "small" => Some(TwoPhasePreset::Small),
            "fast" => Some(TwoPhasePreset::Fast),
            _ => None,
        }
    }
}

/// Every table of the two-phase solver.
pub struct Tables {
    pub moves: MoveTables,
    pub syms: SymClasses,
    /// Phase-1 distance mod 3 over (flip-slice class, conjugated twist).
    pub phase1: Mod3Table,
    /// Phase-2 distance (15 = 15 or more) over (corner class, conjugated U/D-edge permutation).
    pub phase2: DepthTable,
    /// Exact phase-2 distance over (corner permutation, slice permutation).
    pub cornslice: CornSliceTable,
    /// Per-move phase-1 distance changes (the `fast` preset only).
    pub phase1_moves: Option<Phase1MoveTable>,
    /// Where the cached files are.
    pub dir: PathBuf,
}

impl Tables {
    /// Load the pruning tables from `dir`, building (and caching) any that is
    /// missing, truncated, corrupt or of another format version. Fails with
    /// [`CubeError::Interrupted`] when `progress` stops a build.
    pub fn load_or_build(dir: &Path, preset: TwoPhasePreset, progress: Progress) -> Result<Tables, CubeError> {
        let moves = MoveTables::build();
        let syms = SymClasses::build();
        let phase1 =
            cache::load_or_build(dir, &pruning::PHASE1_FILE, progress, |p| pruning::build_phase1(&moves, &syms, p))?;
        let phase2 =
            cache::load_or_build(dir, &pruning::PHASE2_FILE, progress, |p| pruning::build_phase2(&moves, &syms, p))?;
        let cornslice =
            cache::load_or_build(dir, &pruning::CORNSLICE_FILE, progress, |_| Some(pruning::build_cornslice(&moves)))?;
        let phase1_moves = match preset {
            TwoPhasePreset::Small => None,
            TwoPhasePreset::Fast => Some(cache::load_or_build(dir, &pruning::PHASE1_MOVES_FILE, progress, |p| {
                phase1_moves::build(&moves, &syms, &phase1, p)
            })?),
        };
        Ok(Tables { moves, syms, phase1, phase2, cornslice, phase1_moves, dir: dir.to_path_buf() })
    }
}

/// `$MANIPLA_CACHE`, else the user cache folder (`$XDG_CACHE_HOME/manipla`
/// or `~/.cache/manipla`).
pub fn default_cache_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("MANIPLA_CACHE").filter(|d| !d.is_empty()) {
        return PathBuf::from(dir);
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .filter(|d| !d.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir);
    base.join("manipla")
}
