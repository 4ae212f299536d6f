//! Where the time of loading each preset's tables goes, step by step, from
//! a warm page cache: `cargo run --release --example load_cost` (reads the
//! tables in `$MANIPLA_CACHE` or the user cache; builds nothing that is
//! cached, so a missing table fails here rather than take minutes).
//! Each step's time is the fastest of five runs: the machine may be shared.

use manipla_cube::optimal::{OptimalTables, Preset};
use manipla_cube::tables::cache::{self, Cached};
use manipla_cube::tables::pruning::{
    CornSliceTable, DepthTable, Mod3Table, CORNER_PDB_FILE, CORNSLICE_FILE, LARGE_FILE, PHASE1_FILE, PHASE1_MOVES_FILE,
    PHASE2_FILE,
};
use manipla_cube::tables::sym_classes::reduce_flipslicesorted;
use manipla_cube::tables::{
    default_cache_dir, no_progress, MoveTables, Phase1MoveTable, SymClasses, Tables, TwoPhasePreset, POLL,
};
use std::sync::Arc;
use std::time::{Duration, Instant};

const RUNS: usize = 5;

/// The fastest of `RUNS` runs of `step`, in milliseconds.
fn best<T>(step: impl Fn() -> T) -> f64 {
    let mut fastest = Duration::MAX;
    for _ in 0..RUNS {
        let t = Instant::now();
        let out = step();
        fastest = fastest.min(t.elapsed());
        drop(out);
    }
    fastest.as_secs_f64() * 1e3
}

fn cached<T: Cached>(dir: &std::path::Path, file: &cache::TableFile) -> T {
    cache::load_or_build::<T>(dir, file, &no_progress, |_| panic!("{} is not cached in {}", file.name, dir.display()))
        .expect("cache readable")
}

fn main() {
    let dir = default_cache_dir();
    println!("tables in {}, fastest of {RUNS} runs each", dir.display());
    let steps: [(&str, f64); 7] = [
        ("MoveTables::build", best(MoveTables::build)),
        ("SymClasses::build", best(SymClasses::build)),
        ("phase1_prune read", best(|| cached::<Mod3Table>(&dir, &PHASE1_FILE))),
        ("phase2_prune read", best(|| cached::<DepthTable>(&dir, &PHASE2_FILE))),
        ("cornslice_prune read", best(|| cached::<CornSliceTable>(&dir, &CORNSLICE_FILE))),
        ("corners_pdb read", best(|| cached::<DepthTable>(&dir, &CORNER_PDB_FILE))),
        ("reduce_flipslicesorted", best(|| reduce_flipslicesorted(&no_progress))),
    ];
    for (name, ms) in steps {
        println!("{name:<28} {ms:>8.1} ms");
    }
    let large = best(|| cached::<Mod3Table>(&dir, &LARGE_FILE));
    println!("{:<28} {large:>8.1} ms", "optimal_large_prune read");
    let fail = |name: &str, _: u64, _: u64| {
        assert_eq!(name, POLL, "a table is not cached");
        std::ops::ControlFlow::Continue(())
    };
    let two_phase = || Arc::new(Tables::load_or_build(&dir, TwoPhasePreset::Small, &fail).expect("tables load"));
    let small = best(|| OptimalTables::load_or_build(two_phase(), &dir, Preset::Small, &fail).expect("tables load"));
    let large = best(|| OptimalTables::load_or_build(two_phase(), &dir, Preset::Large, &fail).expect("tables load"));
    println!("{:<28} {small:>8.1} ms", "optimal small preset, whole");
    println!("{:<28} {large:>8.1} ms", "optimal large preset, whole");
    // The two-phase `fast` preset, where its move table is cached (a build takes 20 s).
    if cache::state(&dir, &PHASE1_MOVES_FILE) == cache::FileState::Valid {
        let moves = best(|| cached::<Phase1MoveTable>(&dir, &PHASE1_MOVES_FILE));
        let fast = best(|| Tables::load_or_build(&dir, TwoPhasePreset::Fast, &fail).expect("tables load"));
        println!("{:<28} {moves:>8.1} ms", "phase1_moves read");
        println!("{:<28} {fast:>8.1} ms", "two-phase fast preset, whole");
    }
}
