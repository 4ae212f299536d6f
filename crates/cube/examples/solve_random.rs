//! Solve seeded random states on one thread and print timing percentiles.
//!
//! cargo run --release --example solve_random -- [states] [max_length|none] [small|fast]

use manipla_cube::random::random_cube;
use manipla_cube::tables::{default_cache_dir, no_progress, Tables, TwoPhasePreset};
use manipla_cube::twophase::{solve, SolveOptions};
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let states: u64 = args.next().map_or(200, |s| s.parse().expect("states: a number"));
    let max_length = args.next().and_then(|s| s.parse().ok());
    let preset =
        args.next().map_or(TwoPhasePreset::Small, |s| TwoPhasePreset::parse(&s).expect("preset: small or fast"));
    let t0 = Instant::now();
    let tables = Tables::load_or_build(&default_cache_dir(), preset, &no_progress).expect("tables");
    eprintln!("tables ready in {:?}", t0.elapsed());
    let options = SolveOptions { max_length, threads: 1, ..Default::default() };
    let mut times = Vec::new();
    let (mut nodes, mut length) = (0u64, 0usize);
    for seed in 0..states {
        let cube = random_cube(seed);
        let t = Instant::now();
        let r = solve(&tables, &cube, &options);
        times.push(t.elapsed().as_secs_f64() * 1e3);
        nodes += r.nodes;
        length += r.moves.expect("solved").len();
    }
    times.sort_by(f64::total_cmp);
    let pct = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
    println!(
        "{states} states, {preset:?}, max_length {max_length:?}: median {:.3} ms, p90 {:.3} ms, max {:.3} ms, mean length {:.2}, mean nodes {}",
        pct(0.5),
        pct(0.9),
        pct(1.0),
        length as f64 / states as f64,
        nodes / states
    );
}
