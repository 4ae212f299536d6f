//! Optimally solve seeded random states (or random scrambles of a given
//! length) and print time, length and node rate.
//!
//! cargo run --release --example optimal_random -- [states] [scramble length|random] [threads] [small|large]

use manipla_cube::cubie::CubieCube;
use manipla_cube::moves::{Move, MoveSeq};
use manipla_cube::optimal::{solve_optimal, OptimalOptions, OptimalTables, Preset};
use manipla_cube::random::{random_cube, Rng};
use manipla_cube::tables::{default_cache_dir, no_progress, Tables, TwoPhasePreset};
use std::sync::Arc;

fn main() {
    let mut args = std::env::args().skip(1);
    let states: u64 = args.next().map_or(3, |s| s.parse().expect("states"));
    let scramble: Option<usize> = args.next().and_then(|s| s.parse().ok());
    let threads: usize = args.next().map_or(2, |s| s.parse().expect("threads"));
    let preset = if args.next().as_deref() == Some("large") { Preset::Large } else { Preset::Small };
    let dir = default_cache_dir();
    let base = Arc::new(Tables::load_or_build(&dir, TwoPhasePreset::Small, &no_progress).expect("tables"));
    let t = OptimalTables::load_or_build(base, &dir, preset, &|name, done, total| {
        eprintln!("{name}: {done}/{total}");
        std::ops::ControlFlow::Continue(())
    })
    .expect("tables");
    for seed in 0..states {
        let cube = match scramble {
            None => random_cube(seed),
            Some(n) => {
                let mut rng = Rng::new(seed);
                let moves: Vec<Move> = (0..n).map(|_| Move::from_index(rng.below(18) as usize)).collect();
                CubieCube::from_moves(&MoveSeq(moves))
            }
        };
        let r = solve_optimal(&t, &cube, &OptimalOptions { threads, ..Default::default() });
        let secs = r.elapsed.as_secs_f64();
        println!(
            "seed {seed}: {:?} length {} in {:.3} s, {} nodes ({:.1} M nodes/s)",
            r.status,
            r.solutions[0].len(),
            secs,
            r.nodes,
            r.nodes as f64 / secs / 1e6
        );
    }
}
