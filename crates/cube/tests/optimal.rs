//! Optimal IDA* solver, certified against breadth-first search.

use manipla_cube::cubie::CubieCube;
use manipla_cube::moves::{Move, MoveSeq};
use manipla_cube::optimal::{lower_bound, solve_optimal, OptimalOptions, OptimalStatus, OptimalTables, Preset};
use manipla_cube::random::random_cube;
use manipla_cube::tables::{default_cache_dir, no_progress, Tables, TwoPhasePreset};
use std::collections::HashMap;
use std::sync::{Arc, OnceLock};
use std::time::Duration;

fn tables() -> &'static OptimalTables {
    static T: OnceLock<OptimalTables> = OnceLock::new();
    T.get_or_init(|| {
        let dir = default_cache_dir();
        let base = Arc::new(Tables::load_or_build(&dir, TwoPhasePreset::Small, &no_progress).unwrap());
        OptimalTables::load_or_build(base, &dir, Preset::Small, &no_progress).unwrap()
    })
}

/// Every state within `depth` moves of solved, with its exact distance.
fn bfs(depth: usize) -> HashMap<CubieCube, usize> {
    let mut dist = HashMap::from([(CubieCube::SOLVED, 0)]);
    let mut frontier = vec![CubieCube::SOLVED];
    for d in 1..=depth {
        let mut next = Vec::new();
        for c in &frontier {
            for m in Move::all() {
                let mut n = *c;
                n.apply_move(m);
                dist.entry(n).or_insert_with(|| {
                    next.push(n);
                    d
                });
            }
        }
        frontier = next;
    }
    dist
}

fn optimal(c: &CubieCube, threads: usize) -> manipla_cube::optimal::OptimalResult {
    solve_optimal(tables(), c, &OptimalOptions { threads, ..Default::default() })
}

#[test]
fn bfs_counts_are_the_known_ones() {
    let d = bfs(3);
    let counts: Vec<usize> = (0..=3).map(|k| d.values().filter(|&&v| v == k).count()).collect();
    assert_eq!(counts, vec![1, 18, 243, 3240]);
}

#[test]
fn every_state_within_three_moves_is_solved_optimally() {
    for (c, &d) in &bfs(3) {
        let r = optimal(c, 1);
        assert_eq!(r.status, OptimalStatus::Optimal);
        assert_eq!(r.lower_bound, d);
        let sol = &r.solutions[0];
        assert_eq!(sol.len(), d);
        let mut x = *c;
        x.apply(sol);
        assert!(x.is_solved());
    }
}

#[test]
fn certified_depth_four_and_five_samples() {
    let d5 = bfs(5);
    let mut checked = 0;
    for (c, &d) in d5.iter().filter(|(_, &d)| d >= 4).step_by(997) {
        let r = optimal(c, 2);
        assert_eq!((r.status, r.solutions[0].len()), (OptimalStatus::Optimal, d));
        checked += 1;
    }
    assert!(checked > 100);
}

#[test]
fn heuristic_is_admissible_on_certified_positions() {
    for (c, &d) in &bfs(4) {
        assert!(lower_bound(tables(), c) <= d);
    }
    let mut superflip = CubieCube::SOLVED;
    superflip.eo = [1; 12];
    assert!(lower_bound(tables(), &superflip) <= 20);
}

#[test]
fn known_optimal_lengths() {
    for (text, len) in [("R U R' U'", 4), ("R U2 D' B D'", 5), ("F2 U' R2 D B2 L' U F R", 9)] {
        let c = CubieCube::from_moves(&MoveSeq::parse(text).unwrap());
        let r = optimal(&c, 2);
        assert_eq!(r.status, OptimalStatus::Optimal, "{text}");
        assert!(r.solutions[0].len() <= len, "{text}");
        assert_eq!(r.lower_bound, r.solutions[0].len());
    }
}

#[test]
fn enumerates_all_optimal_solutions() {
    let c = CubieCube::from_moves(&MoveSeq::parse("R L").unwrap());
    let r = solve_optimal(tables(), &c, &OptimalOptions { threads: 2, enumerate: true, ..Default::default() });
    assert_eq!(r.status, OptimalStatus::Optimal);
    let texts: Vec<String> = r.solutions.iter().map(|s| s.to_string()).collect();
    assert_eq!(texts, vec!["R' L'"]);
    assert!(r.enumeration_complete);
}

fn canonical_sequences(len: usize) -> Vec<MoveSeq> {
    let mut out = vec![MoveSeq::default()];
    for _ in 0..len {
        out = out
            .iter()
            .flat_map(|p| {
                Move::all().filter(|m| p.0.last().is_none_or(|l| l.face() != m.face() && l.face() != m.face() + 3)).map(
                    |m| {
                        let mut q = p.clone();
                        q.0.push(m);
                        q
                    },
                )
            })
            .collect();
    }
    out
}

/// Every canonical sequence up to `len` moves that solves `c`.
fn brute_force(c: &CubieCube, len: usize) -> Vec<String> {
    fn go(c: &CubieCube, path: &mut Vec<Move>, left: usize, out: &mut Vec<String>) {
        if c.is_solved() {
            out.push(MoveSeq(path.clone()).to_string());
        }
        if left == 0 {
            return;
        }
        for m in Move::all() {
            if let Some(l) = path.last() {
                if l.face() == m.face() || l.face() == m.face() + 3 {
                    continue;
                }
            }
            let mut n = *c;
            n.apply_move(m);
            path.push(m);
            go(&n, path, left - 1, out);
            path.pop();
        }
    }
    let mut out = Vec::new();
    go(c, &mut Vec::new(), len, &mut out);
    out.sort();
    out
}

#[test]
fn enumeration_matches_brute_force() {
    // A depth-4 position with two different canonical optimal solutions.
    let mut by_state: HashMap<CubieCube, usize> = HashMap::new();
    for seq in canonical_sequences(4) {
        *by_state.entry(CubieCube::from_moves(&seq)).or_default() += 1;
    }
    assert_eq!(by_state.len(), 43239, "positions at distance 4 (with 43254 canonical sequences)");
    let depth4 = bfs(4);
    let (c, _) = by_state
        .iter()
        .filter(|(c, &n)| n >= 2 && depth4[c] == 4)
        .min_by_key(|(c, _)| c.cp)
        .expect("depth 4 has duplicates");
    let c = c.inverse();
    let r =
        solve_optimal(tables(), &c, &OptimalOptions { threads: 2, enumerate: true, within: 1, ..Default::default() });
    assert!(r.enumeration_complete);
    let mut texts: Vec<String> = r.solutions.iter().map(|s| s.to_string()).collect();
    texts.sort();
    let expected = brute_force(&c, 5);
    assert!(expected.len() >= 2);
    assert_eq!(texts, expected);
}

#[test]
fn timeout_never_claims_optimality() {
    let c = random_cube(1);
    let r = solve_optimal(
        tables(),
        &c,
        &OptimalOptions { threads: 2, timeout: Some(Duration::from_millis(300)), ..Default::default() },
    );
    assert_eq!(r.status, OptimalStatus::Timeout);
    let best = &r.solutions[0];
    assert!(best.len() > r.lower_bound || best.len() >= 17);
    let mut x = c;
    x.apply(best);
    assert!(x.is_solved());
    assert!(r.lower_bound >= lower_bound(tables(), &c) && r.lower_bound <= 20);
}

fn large_tables() -> &'static OptimalTables {
    static T: OnceLock<OptimalTables> = OnceLock::new();
    T.get_or_init(|| {
        OptimalTables::load_or_build(tables().base.clone(), &default_cache_dir(), Preset::Large, &no_progress).unwrap()
    })
}

#[test]
fn large_preset_is_admissible_and_dominates_the_small_one() {
    let large = large_tables();
    assert_eq!(large.preset(), Preset::Large);
    for (c, &d) in &bfs(4) {
        let (small_bound, large_bound) = (lower_bound(tables(), c), lower_bound(large, c));
        assert!(small_bound <= large_bound && large_bound <= d);
    }
    for seed in 0..200 {
        let c = random_cube(seed);
        assert!(lower_bound(tables(), &c) <= lower_bound(large, &c));
    }
}

#[test]
fn large_preset_solves_certified_positions_optimally() {
    let d5 = bfs(5);
    for (c, &d) in d5.iter().step_by(331) {
        let r = solve_optimal(large_tables(), c, &OptimalOptions { threads: 2, ..Default::default() });
        assert_eq!((r.status, r.solutions[0].len(), r.lower_bound), (OptimalStatus::Optimal, d, d));
        let mut x = *c;
        x.apply(&r.solutions[0]);
        assert!(x.is_solved());
    }
}

#[test]
fn a_large_preset_load_stops_at_its_first_poll() {
    // The symmetry classes and the 795 MiB read poll the callback every 20 ms: the first poll's
    // `Break` stops the load there, as a Ctrl-C does in Python.
    let polls = std::sync::atomic::AtomicUsize::new(0);
    let stop = |name: &str, _: u64, _: u64| {
        assert_eq!(name, manipla_cube::tables::POLL, "a load of cached tables builds nothing");
        polls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        std::ops::ControlFlow::Break(())
    };
    let t = std::time::Instant::now();
    let r = OptimalTables::load_or_build(tables().base.clone(), &default_cache_dir(), Preset::Large, &stop);
    match r {
        // The corner database's read (2 ms) polls only on a machine slowed tenfold.
        Err(manipla_cube::CubeError::Interrupted { table }) => {
            assert!(table == "optimal_large_prune" || table == "corners_pdb", "{table}")
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("the load went on after it was told to stop"),
    }
    assert_eq!(polls.into_inner(), 1);
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    // Nothing was written or removed: the next load reads the same table.
    assert_eq!(large_tables().preset(), Preset::Large);
}
