//! Two-phase solver on full tables (built once into the shared cache).

use manipla_cube::coord;
use manipla_cube::cubie::CubieCube;
use manipla_cube::moves::{Move, MoveSeq};
use manipla_cube::random::random_cube;
use manipla_cube::tables::{default_cache_dir, no_progress, Tables, TwoPhasePreset};
use manipla_cube::twophase::{phase1_depth, solve, SolveOptions, SolveStatus};
use std::sync::OnceLock;

fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(|| {
        let t0 = std::time::Instant::now();
        let t = Tables::load_or_build(&default_cache_dir(), TwoPhasePreset::Small, &|name, done, total| {
            eprintln!("{name}: {done}/{total}");
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
        eprintln!("tables ready in {:?}", t0.elapsed());
        t
    })
}

/// The `fast` preset's tables (the phase-1 move table, 564 MB, built once into the shared cache).
fn fast_tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(|| Tables::load_or_build(&default_cache_dir(), TwoPhasePreset::Fast, &no_progress).unwrap())
}

fn options(max_length: Option<usize>, threads: usize) -> SolveOptions {
    SolveOptions { max_length, threads, ..Default::default() }
}

#[test]
fn random_states_are_solved_within_twenty() {
    let t = tables();
    let t0 = std::time::Instant::now();
    for seed in 0..50 {
        let c = random_cube(seed);
        let r = solve(t, &c, &options(Some(20), 1));
        assert_eq!(r.status, SolveStatus::TargetMet);
        let moves = r.moves.unwrap();
        assert!(moves.len() <= 20);
        let mut d = c;
        d.apply(&moves);
        assert!(d.is_solved(), "seed {seed}: {moves}");
    }
    eprintln!("50 solves in {:?}", t0.elapsed());
}

fn superflip() -> CubieCube {
    let mut c = CubieCube::SOLVED;
    c.eo = [1; 12];
    c
}

#[test]
fn superflip_known_sequence_and_twenty_move_solution() {
    let known = MoveSeq::parse("U R2 F B R B2 R U2 L B2 R U' D' R2 F R' L B2 U2 F2").unwrap();
    assert_eq!(CubieCube::from_moves(&known), superflip());
    let r = solve(tables(), &superflip(), &options(Some(20), 1));
    assert_eq!(r.status, SolveStatus::TargetMet);
    let moves = r.moves.unwrap();
    assert_eq!(moves.len(), 20);
    let mut c = superflip();
    c.apply(&moves);
    assert!(c.is_solved());
}

#[test]
fn loaded_tables_match_golden_histograms() {
    use manipla_cube::tables::pruning::{mod3_counts, PHASE1_DEPTHS, PHASE2_DEPTHS};
    let t = tables();
    let c1 = t.phase1.value_counts();
    assert_eq!(c1[..3], mod3_counts(PHASE1_DEPTHS));
    assert_eq!(c1[3], 0);
    let c2 = t.phase2.value_counts();
    assert_eq!(c2, PHASE2_DEPTHS, "phase 2 stores exact distances, 15 for 15 or more");
}

#[test]
fn short_scrambles_solve_within_their_length() {
    let t = tables();
    for text in ["R", "U2", "F'", "R U", "R U R' U'", "L2 D B' R2 F"] {
        let seq = MoveSeq::parse(text).unwrap();
        let c = CubieCube::from_moves(&seq);
        let r = solve(t, &c, &options(Some(seq.len()), 1));
        assert!(r.target_met(), "{text}");
        let moves = r.moves.unwrap();
        assert!(moves.len() <= seq.len(), "{text} -> {moves}");
        let mut d = c;
        d.apply(&moves);
        assert!(d.is_solved());
    }
}

#[test]
fn solved_cube_needs_no_moves() {
    let r = solve(tables(), &CubieCube::SOLVED, &options(Some(20), 1));
    assert_eq!(r.moves.unwrap().len(), 0);
}

#[test]
fn first_solution_without_target_and_several_threads() {
    let t = tables();
    for seed in 100..120 {
        let c = random_cube(seed);
        for threads in [1, 2, 6] {
            let r = solve(t, &c, &options(None, threads));
            assert!(r.target_met());
            let mut d = c;
            d.apply(&r.moves.unwrap());
            assert!(d.is_solved());
        }
    }
}

#[test]
fn single_thread_search_is_deterministic() {
    let t = tables();
    let c = random_cube(7);
    let a = solve(t, &c, &options(Some(19), 1)).moves;
    let b = solve(t, &c, &options(Some(19), 1)).moves;
    assert_eq!(a, b);
}

#[test]
fn time_budget_returns_best_and_does_not_claim_the_target() {
    let t = tables();
    let c = random_cube(3);
    let opts = SolveOptions {
        max_length: Some(12),
        timeout: Some(std::time::Duration::from_millis(200)),
        threads: 2,
        ..Default::default()
    };
    let r = solve(t, &c, &opts);
    assert_eq!(r.status, SolveStatus::Timeout);
    assert!(r.elapsed < std::time::Duration::from_secs(2));
    let moves = r.moves.unwrap();
    assert!(moves.len() > 12);
    let mut d = c;
    d.apply(&moves);
    assert!(d.is_solved());
}

#[test]
fn cancellation_stops_the_search() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let t = tables();
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    let stopper = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(100));
        flag.store(true, Ordering::Relaxed);
    });
    let opts =
        SolveOptions { max_length: Some(12), timeout: None, threads: 1, cancel: Some(cancel), ..Default::default() };
    let r = solve(t, &random_cube(5), &opts);
    stopper.join().unwrap();
    assert_eq!(r.status, SolveStatus::Cancelled);
    assert!(r.elapsed < std::time::Duration::from_secs(2));
}

/// The phase-1 state of a cube: (flip, twist, ordered slice edges).
fn phase1_state(c: &CubieCube) -> (usize, usize, usize) {
    (coord::flip(c), coord::twist(c), coord::slice_sorted(c))
}

#[test]
fn the_move_table_names_every_childs_distance_exactly() {
    let t = fast_tables();
    let moves = t.phase1_moves.as_ref().expect("the fast preset has the move table");
    // Random states, and states near H (where the search decides most).
    let mut cubes: Vec<CubieCube> = (0..150).map(random_cube).collect();
    for text in ["R", "R U", "F2 R", "U R2 D' F", "R2 U F2 D L2 B", "L U2 R' D2 F B2"] {
        cubes.push(CubieCube::from_moves(&MoveSeq::parse(text).unwrap()));
    }
    for c in &cubes {
        let (flip, twist, slice) = phase1_state(c);
        let d = phase1_depth(t, flip, twist, slice);
        let raw = coord::N_FLIP * (slice / coord::N_PERM_4) + flip;
        let (class, sym) = t.syms.flipslice.class_sym(raw);
        let idx = coord::N_TWIST * class + t.syms.twist_conj[16 * twist + sym] as usize;
        let classes = moves.classes(idx, sym);
        assert_eq!(classes.closer & classes.same, 0);
        for m in Move::all() {
            let mut child = *c;
            child.apply_move(m);
            let (f1, t1, s1) = phase1_state(&child);
            let d1 = phase1_depth(t, f1, t1, s1);
            let bit = 1 << m.index();
            let named = if classes.closer & bit != 0 {
                d - 1
            } else if classes.same & bit != 0 {
                d
            } else {
                d + 1
            };
            assert_eq!(named, d1, "move {m} from a state at distance {d}");
        }
    }
}

#[test]
fn the_fast_preset_finds_the_small_presets_solutions() {
    // Both searches visit the same phase-1 sequences in the same order; the
    // fast one only reads fewer table entries to do it.
    let (small, fast) = (tables(), fast_tables());
    let (mut small_nodes, mut fast_nodes) = (0, 0);
    for seed in 200..260 {
        let c = random_cube(seed);
        for target in [Some(20), None] {
            let a = solve(small, &c, &options(target, 1));
            let b = solve(fast, &c, &options(target, 1));
            assert_eq!(a.moves, b.moves, "seed {seed}, target {target:?}");
            (small_nodes, fast_nodes) = (small_nodes + a.nodes, fast_nodes + b.nodes);
        }
    }
    // The small search counts every child it looks up, the fast one the children it visits.
    assert!(fast_nodes * 3 < small_nodes, "the fast preset took {fast_nodes} nodes, the small {small_nodes}");
}

#[test]
fn the_fast_preset_solves_on_several_threads() {
    let t = fast_tables();
    for seed in 300..320 {
        let c = random_cube(seed);
        for (target, threads) in [(Some(20), 2), (None, 2), (Some(20), 6), (None, 6)] {
            let r = solve(t, &c, &options(target, threads));
            assert!(r.target_met(), "seed {seed}, {threads} threads");
            let moves = r.moves.unwrap();
            assert!(target.is_none_or(|n| moves.len() <= n));
            let mut d = c;
            d.apply(&moves);
            assert!(d.is_solved(), "seed {seed}, {threads} threads: {moves}");
        }
    }
}
