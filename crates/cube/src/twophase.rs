//! Kociemba's two-phase algorithm.
//!
//! Phase 1 brings the cube into H = <U, D, R2, F2, L2, B2> (no twist, no
//! flip, slice edges in the slice); phase 2 solves it inside H. Phase-1
//! solutions of increasing length are each completed by an optimal phase 2,
//! and the shortest total is kept. The search runs from six directions at
//! once — the cube seen along each of its three axes, and its inverse — the
//! speed-up used by the fastest public solvers.
//!
//! Reference: H. Kociemba, "Close to God's algorithm", Cubism For Fun 28
//! (1992); https://kociemba.org/cube.htm.

use crate::coord::*;
use crate::cubie::CubieCube;
use crate::moves::{redundant, Move, MoveSeq, N_MOVE};
use crate::symmetry::{symmetries, N_SYM_D4H, SYM_URF3};
use crate::tables::axis::AxisTable;
use crate::tables::move_tables::{is_phase2_move, PHASE2_MOVES};
use crate::tables::pruning::neighbour_distance;
use crate::tables::{Phase1MoveTable, Tables};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::Relaxed};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Longest phase-2 part tried beyond what a length target asks for: longer
/// ones are rare and slow to find, and a longer phase 1 usually gives a
/// shorter total.
const MAX_PHASE2: usize = 10;
/// With no length target, phase 2 may still run past `MAX_PHASE2` where the
/// total stays within this (God's number): the first solution then comes
/// about twice as soon, no longer on average (20.14 moves against 20.13 on
/// 400 random states).
const FIRST_SOLUTION_TOTAL: usize = 20;
const MAX_PHASE1: usize = 20;
const MAX_DEPTH: usize = 32;

/// Polled every few milliseconds from the calling thread; true stops the
/// search as a cancellation (the Python layer checks for Ctrl-C here).
pub type Interrupt = Arc<dyn Fn() -> bool + Send + Sync>;

#[derive(Clone, Default)]
pub struct SolveOptions {
    /// Stop at the first solution at most this long; None: stop at the first solution.
    pub max_length: Option<usize>,
    /// Return the best solution found when this much time has passed.
    pub timeout: Option<Duration>,
    /// Worker threads (at least 1); the six search directions are shared among them.
    pub threads: usize,
    /// Set to true from another thread to stop the search.
    pub cancel: Option<Arc<AtomicBool>>,
    pub interrupt: Option<Interrupt>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveStatus {
    /// A solution within `max_length` (or the first solution, with no target).
    TargetMet,
    /// The time budget ran out first; the best solution found is returned.
    Timeout,
    /// The solver's search space was exhausted (phase-1 lengths up to the
    /// best found, phase 2 up to 10 moves or as long as the target allows);
    /// not a proof that nothing shorter exists.
    Exhausted,
    /// Cancelled from outside; the best solution found (if any) is returned.
    Cancelled,
}

#[derive(Debug, Clone)]
pub struct SolveResult {
    pub status: SolveStatus,
    /// The best solution found; None only when cancelled before any.
    pub moves: Option<MoveSeq>,
    pub nodes: u64,
    pub elapsed: Duration,
}

impl SolveResult {
    pub fn target_met(&self) -> bool {
        self.status == SolveStatus::TargetMet
    }
}

/// Solve `cube`; the solution turns `cube` into the solved cube.
pub fn solve(tables: &Tables, cube: &CubieCube, options: &SolveOptions) -> SolveResult {
    let start = Instant::now();
    if cube.is_solved() {
        return SolveResult {
            status: SolveStatus::TargetMet,
            moves: Some(MoveSeq::default()),
            nodes: 0,
            elapsed: start.elapsed(),
        };
    }
    let shared = Shared {
        best_len: AtomicUsize::new(usize::MAX),
        best: Mutex::new(None),
        stop: AtomicBool::new(false),
        timed_out: AtomicBool::new(false),
        nodes: AtomicU64::new(0),
        target: options.max_length.unwrap_or(usize::MAX),
        deadline: options.timeout.and_then(|t| start.checked_add(t)),
        cancel: options.cancel.clone().unwrap_or_default(),
        interrupt: options.interrupt.clone(),
        interrupted: AtomicBool::new(false),
        start,
        last_poll_us: AtomicU64::new(0),
    };
    let directions = directions(tables, cube);
    let threads = options.threads.clamp(1, directions.len());
    let share = |t: usize| -> Vec<Direction> { directions.iter().skip(t).step_by(threads).cloned().collect() };
    // The calling thread searches too (so that it can poll `interrupt`).
    std::thread::scope(|scope| {
        let others: Vec<_> = (1..threads)
            .map(|t| {
                let (mine, shared) = (share(t), &shared);
                scope.spawn(move || Searcher::new(tables, shared, false).run(&mine))
            })
            .collect();
        Searcher::new(tables, &shared, true).run(&share(0));
        // Done with its own share, the calling thread keeps watching the
        // clock, the cancel flag and the interrupt hook for the others.
        while !others.iter().all(|w| w.is_finished()) {
            shared.should_stop(true);
            std::thread::sleep(Duration::from_millis(2));
        }
    });
    let moves = shared.best.lock().expect("no search thread panicked").clone();
    let cancelled = shared.cancel.load(Relaxed) || shared.interrupted.load(Relaxed);
    let status = if moves.as_ref().is_some_and(|m: &MoveSeq| m.len() <= shared.target) {
        SolveStatus::TargetMet
    } else if cancelled {
        SolveStatus::Cancelled
    } else if shared.timed_out.load(Relaxed) {
        SolveStatus::Timeout
    } else {
        SolveStatus::Exhausted
    };
    SolveResult { status, moves, nodes: shared.nodes.load(Relaxed), elapsed: start.elapsed() }
}

/// State shared by the search threads.
struct Shared {
    best_len: AtomicUsize,
    best: Mutex<Option<MoveSeq>>,
    stop: AtomicBool,
    timed_out: AtomicBool,
    nodes: AtomicU64,
    target: usize,
    deadline: Option<Instant>,
    cancel: Arc<AtomicBool>,
    interrupt: Option<Interrupt>,
    /// Set by the interrupt hook; kept apart from the caller's cancel token.
    interrupted: AtomicBool,
    start: Instant,
    last_poll_us: AtomicU64,
}

impl Shared {
    fn offer(&self, moves: MoveSeq) {
        let mut best = self.best.lock().expect("no search thread panicked");
        if moves.len() < self.best_len.load(Relaxed) {
            self.best_len.store(moves.len(), Relaxed);
            if moves.len() <= self.target {
                self.stop.store(true, Relaxed);
            }
            *best = Some(moves);
        }
    }

    /// Check the clock and the cancel flag (and, on the calling thread,
    /// the interrupt hook); true when the search must end.
    fn should_stop(&self, calling_thread: bool) -> bool {
        if self.stop.load(Relaxed) {
            return true;
        }
        if calling_thread && self.poll_interrupt() {
            self.interrupted.store(true, Relaxed);
        }
        if self.cancel.load(Relaxed) || self.interrupted.load(Relaxed) {
            self.stop.store(true, Relaxed);
            return true;
        }
        if let Some(deadline) = self.deadline {
            if Instant::now() >= deadline && self.best_len.load(Relaxed) != usize::MAX {
                self.timed_out.store(true, Relaxed);
                self.stop.store(true, Relaxed);
                return true;
            }
        }
        false
    }
}

impl Shared {
    fn poll_interrupt(&self) -> bool {
        let Some(interrupt) = &self.interrupt else { return false };
        let now = self.start.elapsed().as_micros() as u64;
        if now < self.last_poll_us.load(Relaxed) + 20_000 {
            return false;
        }
        self.last_poll_us.store(now, Relaxed);
        interrupt()
    }
}

/// The cube seen from one of the six search directions.
#[derive(Clone)]
struct Direction {
    /// Index of the symmetry `s` with searched cube `s * c * s^-1`.
    sym: usize,
    inverse: bool,
    root: Phase1Node,
    u_edges: usize,
    d_edges: usize,
    lower_bound: usize,
}

#[derive(Clone, Copy)]
struct Phase1Node {
    flip: usize,
    twist: usize,
    slice_sorted: usize,
    corners: usize,
}

fn directions(tables: &Tables, cube: &CubieCube) -> Vec<Direction> {
    let syms = symmetries();
    let mut seen: Vec<CubieCube> = Vec::new();
    let mut dirs = Vec::new();
    for inverse in [false, true] {
        for rot in 0..3 {
            let sym = SYM_URF3 * rot;
            let mut c = syms.conjugate(cube, sym);
            if inverse {
                c = c.inverse();
            }
            if seen.contains(&c) {
                continue;
            }
            seen.push(c);
            let root =
                Phase1Node { flip: flip(&c), twist: twist(&c), slice_sorted: slice_sorted(&c), corners: corners(&c) };
            let lower_bound = match &tables.phase1_moves {
                Some(pm) => phase1_depth_by_moves(tables, pm, root),
                None => phase1_depth(tables, root.flip, root.twist, root.slice_sorted),
            };
            dirs.push(Direction {
                sym,
                inverse,
                root,
                u_edges: edge4(&c, U_EDGES),
                d_edges: edge4(&c, D_EDGES),
                lower_bound,
            });
        }
    }
    // Interleave normal and inverse directions so that threads get a mix.
    let (a, b): (Vec<_>, Vec<_>) = dirs.into_iter().partition(|d| !d.inverse);
    let mut mixed = Vec::new();
    for i in 0..a.len().max(b.len()) {
        mixed.extend(a.get(i).cloned());
        mixed.extend(b.get(i).cloned());
    }
    mixed
}

/// Index of a phase-1 state in the phase-1 pruning table.
#[inline(always)]
fn phase1_index(t: &Tables, flip: usize, twist: usize, slice_sorted: usize) -> usize {
    let fs = &t.syms.flipslice;
    let raw = N_FLIP * (slice_sorted / N_PERM_4) + flip;
    let (class, sym) = fs.class_sym(raw);
    N_TWIST * class + t.syms.twist_conj[N_SYM_D4H * twist + sym] as usize
}

/// Ask the CPU to start loading the cache line of `value`.
#[inline(always)]
fn prefetch<T>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: prefetching is a hint and never faults; the reference is valid.
    unsafe {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        _mm_prefetch(value as *const T as *const i8, _MM_HINT_T0);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}

/// The phase-1 table entry of a node and its symmetry to the class representative.
fn entry_of(t: &Tables, node: &Phase1Node) -> (usize, usize) {
    let raw = N_FLIP * (node.slice_sorted / N_PERM_4) + node.flip;
    let (class, sym) = t.syms.flipslice.class_sym(raw);
    (N_TWIST * class + t.syms.twist_conj[N_SYM_D4H * node.twist + sym] as usize, sym)
}

/// Whether a phase-1 child at distance `dist` with `togo` moves left is
/// searched. It must be able to reach H in time; and near the end of phase
/// 1 a child with moves to spare is skipped: the solutions through it are
/// found from a shorter phase 1 (Rokicki's rule, as rob-twophase applies it).
#[inline(always)]
fn worth_visiting(dist: usize, togo: usize) -> bool {
    dist <= togo && (dist == togo || dist + togo >= 5)
}

const ALL_MOVES_MASK: u32 = (1 << N_MOVE) - 1;

const PHASE2_MOVES_MASK: u32 = {
    let mut mask = 0;
    let mut k = 0;
    while k < PHASE2_MOVES.len() {
        mask |= 1 << PHASE2_MOVES[k];
        k += 1;
    }
    mask
};

/// `ALLOWED_AFTER[last]`: the moves that may follow `last` in a canonical sequence.
const ALLOWED_AFTER: [u32; N_MOVE] = {
    let mut table = [0u32; N_MOVE];
    let mut last = 0;
    while last < N_MOVE {
        let mut m = 0;
        while m < N_MOVE {
            let (a, b) = (last / 3, m / 3);
            if !(a == b || a == b + 3) {
                table[last] |= 1 << m;
            }
            m += 1;
        }
        last += 1;
    }
    table
};

/// Exact phase-1 distance, by following moves the move table names closer
/// (one entry a step, where the mod-3 walk reads up to 18).
fn phase1_depth_by_moves(t: &Tables, pm: &Phase1MoveTable, mut node: Phase1Node) -> usize {
    let mv = &t.moves;
    let mut depth = 0;
    loop {
        let (idx, sym) = entry_of(t, &node);
        let closer = pm.classes(idx, sym).closer;
        if closer == 0 {
            return depth; // only a state in H has no move closer to H
        }
        let m = closer.trailing_zeros() as usize;
        node.flip = mv.flip[N_MOVE * node.flip + m] as usize;
        node.twist = mv.twist[N_MOVE * node.twist + m] as usize;
        node.slice_sorted = mv.slice_sorted[N_MOVE * node.slice_sorted + m] as usize;
        depth += 1;
    }
}

/// Exact phase-1 distance, by walking down the mod-3 table.
pub fn phase1_depth(t: &Tables, flip: usize, twist: usize, slice_sorted: usize) -> usize {
    AxisTable::phase1(t).depth(t, flip, twist, slice_sorted) as usize
}

/// Phase-2 distance of corners and U/D edges (15 means 15 or more).
#[inline(always)]
pub fn phase2_depth(t: &Tables, corners: usize, ud_edges: usize) -> usize {
    let cs = &t.syms.corners;
    let (class, sym) = cs.class_sym(corners);
    t.phase2.get(N_UD_EDGES * class + t.syms.ud_edges_conj[N_SYM_D4H * ud_edges + sym] as usize) as usize
}

/// One thread's search over its directions.
struct Searcher<'a> {
    t: &'a Tables,
    shared: &'a Shared,
    path: [u8; MAX_DEPTH],
    /// `ud_along[k]`: (U-edge, D-edge) coordinates after the first k moves,
    /// valid for k up to `ud_valid`.
    ud_along: [(u16, u16); MAX_DEPTH + 1],
    ud_valid: usize,
    n1: usize,
    n2: usize,
    nodes: u64,
    next_check: u64,
    calling_thread: bool,
    dir: Option<Direction>,
}

impl<'a> Searcher<'a> {
    fn new(t: &'a Tables, shared: &'a Shared, calling_thread: bool) -> Self {
        Searcher {
            t,
            shared,
            path: [0; MAX_DEPTH],
            ud_along: [(0, 0); MAX_DEPTH + 1],
            ud_valid: 0,
            n1: 0,
            n2: 0,
            nodes: 0,
            next_check: 0,
            calling_thread,
            dir: None,
        }
    }

    /// Iterative deepening over the phase-1 length, all directions per length.
    fn run(mut self, dirs: &[Direction]) {
        'outer: for depth1 in 0..=MAX_PHASE1 {
            for dir in dirs {
                if depth1 >= self.shared.best_len.load(Relaxed) || self.shared.should_stop(self.calling_thread) {
                    break 'outer;
                }
                if depth1 < dir.lower_bound {
                    continue;
                }
                self.dir = Some(dir.clone());
                self.n1 = 0;
                self.ud_along[0] = (dir.u_edges as u16, dir.d_edges as u16);
                self.ud_valid = 0;
                match &self.t.phase1_moves {
                    Some(pm) => {
                        let (idx, sym) = entry_of(self.t, &dir.root);
                        self.search1_fast(pm, dir.root, idx, sym, dir.lower_bound, depth1)
                    }
                    None => self.search1(dir.root, dir.lower_bound, depth1),
                }
            }
        }
        self.shared.nodes.fetch_add(self.nodes, Relaxed);
    }

    fn search1(&mut self, node: Phase1Node, dist: usize, togo: usize) {
        if togo == 0 {
            self.phase1_leaf(node);
            return;
        }
        // First compute every child and prefetch its pruning-table entry,
        // then visit: the table is far larger than the caches, and waiting
        // for one entry at a time is what a phase-1 node costs.
        let mv = &self.t.moves;
        let mut children = [(0u8, Phase1Node { flip: 0, twist: 0, slice_sorted: 0, corners: 0 }, 0usize); N_MOVE];
        let mut n = 0;
        for m in 0..N_MOVE {
            // In H with few moves left, phase-2 moves are generated by phase 2.
            if dist == 0 && togo < 5 && is_phase2_move(m) {
                continue;
            }
            if self.n1 > 0 && redundant(self.path[self.n1 - 1] as usize, m) {
                continue;
            }
            let flip1 = mv.flip[N_MOVE * node.flip + m] as usize;
            let twist1 = mv.twist[N_MOVE * node.twist + m] as usize;
            let slice1 = mv.slice_sorted[N_MOVE * node.slice_sorted + m] as usize;
            // With one move left the child must be in H: test it directly.
            if togo == 1 && (flip1 != 0 || twist1 != 0 || slice1 >= N_PERM_4) {
                continue;
            }
            let idx = if togo == 1 { 0 } else { phase1_index(self.t, flip1, twist1, slice1) };
            if togo > 1 {
                self.t.phase1.prefetch(idx);
            }
            let child = Phase1Node { flip: flip1, twist: twist1, slice_sorted: slice1, corners: node.corners };
            children[n] = (m as u8, child, idx);
            n += 1;
        }
        self.nodes += n as u64;
        for &(m, mut child, idx) in &children[..n] {
            let dist1 = if togo == 1 { 0 } else { neighbour_distance(dist, self.t.phase1.get(idx)) };
            if !worth_visiting(dist1, togo - 1) {
                continue;
            }
            child.corners = mv.corners[N_MOVE * node.corners + m as usize] as usize;
            self.path[self.n1] = m;
            self.ud_valid = self.ud_valid.min(self.n1);
            self.n1 += 1;
            self.search1(child, dist1, togo - 1);
            self.n1 -= 1;
            if self.stopping() {
                return;
            }
        }
    }

    /// Phase 1 with the move table (`fast` preset): the node's one entry
    /// names the children worth visiting and their exact distances, so only
    /// those children's entries are read, each prefetched before the first
    /// of them is searched.
    fn search1_fast(
        &mut self,
        pm: &Phase1MoveTable,
        node: Phase1Node,
        idx: usize,
        sym: usize,
        dist: usize,
        togo: usize,
    ) {
        if togo == 0 {
            self.phase1_leaf(node);
            return;
        }
        let classes = pm.classes(idx, sym);
        let farther = ALL_MOVES_MASK & !(classes.closer | classes.same);
        let mut allowed = 0;
        if dist > 0 && worth_visiting(dist - 1, togo - 1) {
            allowed |= classes.closer;
        }
        if worth_visiting(dist, togo - 1) {
            allowed |= classes.same;
        }
        if worth_visiting(dist + 1, togo - 1) {
            allowed |= farther;
        }
        if self.n1 > 0 {
            allowed &= ALLOWED_AFTER[self.path[self.n1 - 1] as usize];
        }
        // In H with few moves left, phase-2 moves are generated by phase 2.
        if dist == 0 && togo < 5 {
            allowed &= !PHASE2_MOVES_MASK;
        }
        let mv = &self.t.moves;
        let fs = &self.t.syms.flipslice;
        if togo == 1 && allowed != 0 {
            // The children are phase-1 leaves, and each needs the U/D edges at its end:
            // bring them up to this node now, once, and start loading the next step's rows.
            let (u, d) = self.ud_edges_at_end();
            prefetch(&mv.u_edges[N_MOVE * u as usize]);
            prefetch(&mv.d_edges[N_MOVE * d as usize]);
        }
        let mut children =
            [(0u8, Phase1Node { flip: 0, twist: 0, slice_sorted: 0, corners: 0 }, 0usize, 0usize); N_MOVE];
        let mut n = 0;
        let mut bits = allowed;
        while bits != 0 {
            let m = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let flip1 = mv.flip[N_MOVE * node.flip + m] as usize;
            let twist1 = mv.twist[N_MOVE * node.twist + m] as usize;
            let slice1 = mv.slice_sorted[N_MOVE * node.slice_sorted + m] as usize;
            let raw1 = N_FLIP * (slice1 / N_PERM_4) + flip1;
            let mut child = Phase1Node { flip: flip1, twist: twist1, slice_sorted: slice1, corners: node.corners };
            if togo > 1 {
                fs.prefetch(raw1);
            } else {
                // The children are phase-1 leaves: their phase-2 precheck is the next lookup.
                child.corners = mv.corners[N_MOVE * node.corners + m] as usize;
                self.t.cornslice.prefetch(child.corners, slice1);
            }
            children[n] = (m as u8, child, raw1, 0);
            n += 1;
        }
        self.nodes += n as u64;
        if togo > 1 {
            for (_, child, raw_then_idx, sym1) in &mut children[..n] {
                let (class1, s1) = fs.class_sym(*raw_then_idx);
                *raw_then_idx = N_TWIST * class1 + self.t.syms.twist_conj[N_SYM_D4H * child.twist + s1] as usize;
                *sym1 = s1;
                pm.prefetch(*raw_then_idx);
            }
        }
        for &(m, mut child, idx1, sym1) in &children[..n] {
            let bit = 1u32 << m;
            let dist1 = if classes.closer & bit != 0 {
                dist - 1
            } else if classes.same & bit != 0 {
                dist
            } else {
                dist + 1
            };
            if togo > 1 {
                child.corners = mv.corners[N_MOVE * node.corners + m as usize] as usize;
            }
            self.path[self.n1] = m;
            self.ud_valid = self.ud_valid.min(self.n1);
            self.n1 += 1;
            self.search1_fast(pm, child, idx1, sym1, dist1, togo - 1);
            self.n1 -= 1;
            if self.stopping() {
                return;
            }
        }
    }

    /// Look at the clock and the cancel flag every few thousand nodes.
    #[inline(always)]
    fn stopping(&mut self) -> bool {
        if self.nodes >= self.next_check {
            self.next_check = self.nodes + 4096;
            return self.shared.should_stop(self.calling_thread);
        }
        self.shared.stop.load(Relaxed)
    }

    /// One more than the longest phase 2 worth trying after this phase 1:
    /// shorter than the best total found, and at most 10 moves — or longer
    /// where the total still meets the target (with no target, 20 moves): a
    /// short phase 1 with a long phase 2 is often the first solution within it.
    fn phase2_limit(&self) -> usize {
        let best = self.shared.best_len.load(Relaxed);
        let within = self.shared.target.min(FIRST_SOLUTION_TOTAL);
        let reach = (within + 1).saturating_sub(self.n1).max(MAX_PHASE2 + 1);
        best.saturating_sub(self.n1).min(reach)
    }

    /// A phase-1 solution: try to complete it with a short phase 2.
    fn phase1_leaf(&mut self, node: Phase1Node) {
        let limit = self.phase2_limit();
        let precheck = self.t.cornslice.get(node.corners, node.slice_sorted) as usize;
        if limit == 0 || precheck >= limit {
            return;
        }
        let ud_edges = self.ud_edges_after_phase1();
        let dist2 = phase2_depth(self.t, node.corners, ud_edges).max(precheck);
        for togo2 in dist2..limit {
            self.n2 = 0;
            if self.search2(node.corners, ud_edges, node.slice_sorted, togo2) {
                self.record();
                return;
            }
        }
    }

    /// The phase-2 U/D-edge coordinate at the end of the current phase-1
    /// path. The U- and D-edge coordinates along the path are kept, so a
    /// leaf only follows the moves changed since the last leaf.
    fn ud_edges_after_phase1(&mut self) -> usize {
        let (u, d) = self.ud_edges_at_end();
        self.t.moves.ud_merge[N_PERM_4 * u as usize + d as usize % N_PERM_4] as usize
    }

    /// The (U-edge, D-edge) coordinates at the end of the current phase-1 path.
    fn ud_edges_at_end(&mut self) -> (u16, u16) {
        let mv = &self.t.moves;
        for k in self.ud_valid..self.n1 {
            let (u, d) = self.ud_along[k];
            let m = self.path[k] as usize;
            self.ud_along[k + 1] = (mv.u_edges[N_MOVE * u as usize + m], mv.d_edges[N_MOVE * d as usize + m]);
        }
        self.ud_valid = self.n1;
        self.ud_along[self.n1]
    }

    fn search2(&mut self, corners: usize, ud_edges: usize, slice_sorted: usize, togo: usize) -> bool {
        if togo == 0 {
            return corners == 0 && ud_edges == 0 && slice_sorted == 0;
        }
        let mv = &self.t.moves;
        let depth = self.n1 + self.n2;
        for &m in &PHASE2_MOVES {
            if depth > 0 && redundant(self.path[depth - 1] as usize, m) {
                continue;
            }
            self.nodes += 1;
            let corners1 = mv.corners[N_MOVE * corners + m] as usize;
            let slice1 = mv.slice_sorted[N_MOVE * slice_sorted + m] as usize;
            if self.t.cornslice.get(corners1, slice1) as usize >= togo {
                continue;
            }
            let ud1 = mv.ud_edges[N_MOVE * ud_edges + m] as usize;
            if phase2_depth(self.t, corners1, ud1) >= togo {
                continue;
            }
            self.path[depth] = m as u8;
            self.n2 += 1;
            if self.search2(corners1, ud1, slice1, togo - 1) {
                return true;
            }
            self.n2 -= 1;
        }
        false
    }

    /// Map the found path back to the original cube and offer it.
    fn record(&mut self) {
        let dir = self.dir.as_ref().expect("a direction is being searched");
        let syms = symmetries();
        let back = syms.inverse[dir.sym];
        let mut moves: Vec<Move> =
            self.path[..self.n1 + self.n2].iter().map(|&m| syms.conj_move[back][m as usize]).collect();
        if dir.inverse {
            moves = MoveSeq(moves).inverse().0;
        }
        self.shared.offer(MoveSeq(moves));
    }
}
