//! Optimal solving: IDA* over pattern databases, half-turn metric.
//!
//! The heuristic is the maximum of (a) the phase-1 distance of the two-phase
//! tables (twist, flip and slice edges, symmetry-reduced) looked up along
//! each of the three axes, after Michael Reid, and (b) Korf's corner pattern
//! database, symmetry-reduced to 6 million entries. Every component is a
//! distance in a relaxed problem, so the maximum never overestimates.
//! Moves are pruned to canonical sequences (no face twice in a row, opposite
//! faces in one order); the search runs over all cores, root subtrees shared
//! through a work counter. A two-phase solution gives an upper bound first:
//! when it meets the heuristic's bound, optimality is proven at once.
//!
//! References: R. E. Korf, "Finding optimal solutions to Rubik's Cube using
//! pattern databases", AAAI 1997; M. Reid, "Superflip requires 20 face
//! turns" (1995) and his optimal solver.

use crate::coord::*;
use crate::cubie::CubieCube;
use crate::moves::{redundant, Move, MoveSeq, N_MOVE};
use crate::symmetry::{symmetries, N_SYM_D4H, SYM_URF3};
use crate::tables::axis::AxisTable;
use crate::tables::cache;
use crate::tables::pruning::{self, neighbour_distance, DepthTable, Mod3Table, CORNER_PDB_FILE, LARGE_FILE};
use crate::tables::sym_classes::{reduce_flipslicesorted, SymClass};
use crate::tables::{Progress, Tables};
use crate::twophase::{self, Interrupt, SolveOptions};
use crate::CubeError;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::Relaxed};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// God's number: no state needs more.
pub const MAX_OPTIMAL: usize = 20;
/// More search threads than this only add overhead.
const MAX_THREADS: usize = 256;

/// Table sizes: `Small` looks up the two-phase phase-1 table (34 MiB) along
/// three axes; `Large` a 24 times finer one that also knows the order of
/// the slice edges (795 MiB). Both add the corner database (3 MiB).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    Small,
    Large,
}

/// The large preset's edge table and its symmetry classes.
pub struct LargeTable {
    pub classes: SymClass,
    pub table: Mod3Table,
}

/// The tables of the optimal solver (the two-phase tables plus the corners,
/// and for the large preset the finer edge table).
pub struct OptimalTables {
    pub base: Arc<Tables>,
    pub corners: DepthTable,
    pub large: Option<LargeTable>,
}

impl OptimalTables {
    pub fn load_or_build(
        base: Arc<Tables>,
        dir: &Path,
        preset: Preset,
        progress: Progress,
    ) -> Result<OptimalTables, CubeError> {
        let corners = cache::load_or_build(dir, &CORNER_PDB_FILE, progress, |p| {
            pruning::build_corner_pdb(&base.moves, &base.syms, p)
        })?;
        let large = match preset {
            Preset::Small => None,
            Preset::Large => {
                // Computed, not cached: a tenth of a second, and nothing on disk to trust.
                let classes = reduce_flipslicesorted(progress).ok_or_else(|| cache::interrupted(&LARGE_FILE))?;
                let table = cache::load_or_build(dir, &LARGE_FILE, progress, |p| {
                    pruning::build_large(&base.moves, &base.syms, &classes, p)
                })?;
                Some(LargeTable { classes, table })
            }
        };
        Ok(OptimalTables { base, corners, large })
    }

    pub fn preset(&self) -> Preset {
        if self.large.is_some() {
            Preset::Large
        } else {
            Preset::Small
        }
    }

    /// The edge table the search looks up along each axis.
    fn axis_table(&self) -> AxisTable<'_> {
        match &self.large {
            None => AxisTable::phase1(&self.base),
            Some(l) => AxisTable { classes: &l.classes, table: &l.table, sorted: true },
        }
    }
}

#[derive(Clone, Default)]
pub struct OptimalOptions {
    /// Return what is proven when this much time has passed.
    pub timeout: Option<Duration>,
    pub threads: usize,
    pub cancel: Option<Arc<AtomicBool>>,
    /// Collect every canonical solution of optimal length up to optimal + `within`.
    pub enumerate: bool,
    pub within: usize,
    /// Stop collecting after this many solutions (0: no limit).
    pub max_solutions: usize,
    /// Polled from the calling thread every few milliseconds; true cancels.
    pub interrupt: Option<Interrupt>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OptimalStatus {
    /// `solutions[0]` is optimal: no shorter solution exists.
    Optimal,
    /// The budget ran out: `lower_bound` is proven, the best solution found is given.
    Timeout,
    Cancelled,
}

#[derive(Debug, Clone)]
pub struct OptimalResult {
    pub status: OptimalStatus,
    /// Optimal solutions (all of them up to optimal + within when
    /// enumerating), or the best solution found when not proven.
    pub solutions: Vec<MoveSeq>,
    /// No solution shorter than this exists.
    pub lower_bound: usize,
    /// When enumerating: every solution within the range was collected.
    pub enumeration_complete: bool,
    pub nodes: u64,
    pub elapsed: Duration,
}

/// Phase-1 coordinates of the cube seen along one axis, with their distance to H.
#[derive(Clone, Copy, Default)]
struct Axis {
    flip: u16,
    twist: u16,
    slice: u16,
    dist: u8,
}

#[derive(Clone, Copy, Default)]
struct Node {
    axes: [Axis; 3],
    corners: u16,
    corner_dist: u8,
}

impl Node {
    fn bound(&self) -> usize {
        let a = &self.axes;
        a[0].dist.max(a[1].dist).max(a[2].dist).max(self.corner_dist) as usize
    }
}

/// Move `m` as seen along axis `a`: `s_a * m * s_a^-1`.
fn axis_moves() -> [[u8; N_MOVE]; 3] {
    let syms = symmetries();
    std::array::from_fn(|a| std::array::from_fn(|m| syms.conj_move[SYM_URF3 * a][m].index() as u8))
}

struct Search<'a> {
    t: &'a OptimalTables,
    axis: AxisTable<'a>,
    axis_move: [[u8; N_MOVE]; 3],
    root_cube: CubieCube,
    root: Node,
    options: &'a OptimalOptions,
    deadline: Option<Instant>,
    cancel: Arc<AtomicBool>,
    /// Set by the interrupt hook; kept apart from the caller's cancel token.
    interrupted: AtomicBool,
    stop: AtomicBool,
    timed_out: AtomicBool,
    nodes: AtomicU64,
    found: Mutex<Vec<MoveSeq>>,
}

impl Search<'_> {
    fn corner_index(&self, corners: usize, twist: usize) -> usize {
        let cs = &self.t.base.syms.corners;
        let (class, sym) = cs.class_sym(corners);
        N_TWIST * class + self.t.base.syms.twist_conj[N_SYM_D4H * twist + sym] as usize
    }

    fn root_node(t: &OptimalTables, cube: &CubieCube) -> Node {
        let syms = symmetries();
        let mut node = Node::default();
        for a in 0..3 {
            let c = syms.conjugate(cube, SYM_URF3 * a);
            let (f, tw, s) = (flip(&c), twist(&c), slice_sorted(&c));
            let dist = t.axis_table().depth(&t.base, f, tw, s);
            node.axes[a] = Axis { flip: f as u16, twist: tw as u16, slice: s as u16, dist };
        }
        node.corners = corners(cube) as u16;
        let cs = &t.base.syms.corners;
        let (class, sym) = cs.class_sym(node.corners as usize);
        let idx = N_TWIST * class + t.base.syms.twist_conj[N_SYM_D4H * twist(cube) + sym] as usize;
        node.corner_dist = t.corners.get(idx) as u8;
        node
    }

    /// The child by move `m`, or None when the corner database (small, so
    /// read at once) shows that `togo` moves cannot solve it. Returns the raw
    /// edge coordinates of the three axes, whose class entries are prefetched
    /// for `locate`.
    // The hot IDA* node step: one axis index `a` runs over parallel [_; 3]
    // arrays; the constant-bound loop unrolls with no bounds checks.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn child(&self, node: &Node, m: usize, togo: usize) -> Option<(Node, [usize; 3])> {
        let mv = &self.t.base.moves;
        let mut child = *node;
        child.corners = mv.corners[N_MOVE * node.corners as usize + m];
        let twist = mv.twist[N_MOVE * node.axes[0].twist as usize + m] as usize; // axis 0 is the cube as given
        child.corner_dist = self.t.corners.get(self.corner_index(child.corners as usize, twist)) as u8;
        if child.corner_dist as usize >= togo {
            return None;
        }
        let mut idx = [0usize; 3];
        for a in 0..3 {
            let ma = self.axis_move[a][m] as usize;
            let ax = &mut child.axes[a];
            ax.flip = mv.flip[N_MOVE * ax.flip as usize + ma];
            ax.twist = mv.twist[N_MOVE * ax.twist as usize + ma];
            ax.slice = mv.slice_sorted[N_MOVE * ax.slice as usize + ma];
            idx[a] = self.axis.raw(ax.flip as usize, ax.slice as usize);
            self.axis.classes.prefetch(idx[a]);
        }
        Some((child, idx))
    }

    /// Turn raw coordinates into table indices and prefetch the entries.
    // The hot IDA* node step: one axis index `a` runs over parallel [_; 3]
    // arrays; the constant-bound loop unrolls with no bounds checks.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn locate(&self, child: &Node, idx: &mut [usize; 3]) {
        for a in 0..3 {
            idx[a] = self.axis.index_of_raw(&self.t.base, idx[a], child.axes[a].twist as usize);
            self.axis.table.prefetch(idx[a]);
        }
    }

    /// Read the child's edge distances, stopping as soon as one shows that
    /// `togo` moves are not enough; true if the child is kept.
    // The hot IDA* node step: one axis index `a` runs over parallel [_; 3]
    // arrays; the constant-bound loop unrolls with no bounds checks.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn finish(&self, parent: &Node, child: &mut Node, idx: &[usize; 3], togo: usize) -> bool {
        for a in 0..3 {
            let v = self.axis.table.get(idx[a]);
            child.axes[a].dist = neighbour_distance(parent.axes[a].dist as usize, v) as u8;
            if child.axes[a].dist as usize >= togo {
                return false;
            }
        }
        true
    }

    fn should_stop(&self, calling_thread: bool) -> bool {
        if self.stop.load(Relaxed) {
            return true;
        }
        if calling_thread && self.options.interrupt.as_ref().is_some_and(|poll| poll()) {
            self.interrupted.store(true, Relaxed);
        }
        if self.cancel.load(Relaxed) || self.interrupted.load(Relaxed) {
            self.stop.store(true, Relaxed);
            return true;
        }
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            self.timed_out.store(true, Relaxed);
            self.stop.store(true, Relaxed);
            return true;
        }
        false
    }

    /// Depth-first search below `node` for solutions of exactly `togo` more
    /// moves; returns false when the search must stop.
    fn dfs(&self, worker: &mut Worker, node: &Node, togo: usize) -> bool {
        if togo == 0 {
            self.check_solution(worker);
            return true;
        }
        let last = worker.path.last().map(|&m| m as usize);
        let mut children = [(0u8, Node::default(), [0usize; 3]); N_MOVE];
        let mut n = 0;
        for m in 0..N_MOVE {
            if last.is_some_and(|l| redundant(l, m)) {
                continue;
            }
            worker.nodes += 1;
            if let Some((child, idx)) = self.child(node, m, togo) {
                children[n] = (m as u8, child, idx);
                n += 1;
            }
        }
        // Three passes over the children so that the two dependent table
        // loads of every child overlap with those of the others.
        for (_, child, idx) in children[..n].iter_mut() {
            self.locate(child, idx);
        }
        for (m, child, idx) in children[..n].iter_mut() {
            if !self.finish(node, child, idx, togo) {
                continue;
            }
            worker.path.push(*m);
            let go_on = self.dfs(worker, child, togo - 1);
            worker.path.pop();
            if !go_on {
                return false;
            }
        }
        if worker.nodes >= worker.next_check {
            worker.next_check = worker.nodes + (1 << 14);
            if self.should_stop(worker.calling_thread) {
                return false;
            }
        }
        !self.stop.load(Relaxed)
    }

    /// At bound 0 every heuristic is satisfied; replay on cubies to be sure.
    fn check_solution(&self, worker: &mut Worker) {
        let mut c = self.root_cube;
        for &m in &worker.path {
            c.apply_move(Move::from_index(m as usize));
        }
        if !c.is_solved() {
            return;
        }
        let mut found = self.found.lock().expect("no search thread panicked");
        let limit = self.options.max_solutions;
        let full = |n: usize| !self.options.enumerate || (limit > 0 && n >= limit);
        if full(found.len()) && !found.is_empty() {
            return; // another thread already reached the limit
        }
        found.push(MoveSeq(worker.path.iter().map(|&m| Move::from_index(m as usize)).collect()));
        if full(found.len()) {
            self.stop.store(true, Relaxed);
        }
    }

    /// One IDA* iteration: every canonical sequence of exactly `depth` moves
    /// the bound allows (until a solution, or the solution limit, stops it).
    fn iteration(&self, depth: usize, threads: usize) {
        let prefixes = root_prefixes(depth.min(2));
        let next = AtomicUsize::new(0);
        let work = |calling_thread: bool| {
            let mut worker =
                Worker { path: Vec::with_capacity(MAX_OPTIMAL + 2), nodes: 0, next_check: 0, calling_thread };
            while !self.stop.load(Relaxed) {
                let i = next.fetch_add(1, Relaxed);
                let Some(prefix) = prefixes.get(i) else { break };
                self.run_prefix(&mut worker, prefix, depth);
            }
            worker.nodes
        };
        // The calling thread works too, and is the one that polls `interrupt`.
        let nodes: u64 = std::thread::scope(|scope| {
            let others: Vec<_> = (1..threads).map(|_| scope.spawn(|| work(false))).collect();
            let mine = work(true);
            // Keep polling for the others once the calling thread's work is done.
            while !others.iter().all(|w| w.is_finished()) {
                self.should_stop(true);
                std::thread::sleep(Duration::from_millis(5));
            }
            mine + others.into_iter().map(|w| w.join().expect("search worker")).sum::<u64>()
        });
        self.nodes.fetch_add(nodes, Relaxed);
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Relaxed) || self.interrupted.load(Relaxed)
    }

    fn interrupted(&self) -> bool {
        self.timed_out.load(Relaxed) || self.cancelled()
    }

    fn run_prefix(&self, worker: &mut Worker, prefix: &[u8], depth: usize) {
        let mut node = self.root;
        worker.path.clear();
        for (k, &m) in prefix.iter().enumerate() {
            let Some((mut child, mut idx)) = self.child(&node, m as usize, depth - k) else { return };
            self.locate(&child, &mut idx);
            if !self.finish(&node, &mut child, &idx, depth - k) {
                return;
            }
            worker.path.push(m);
            node = child;
        }
        self.dfs(worker, &node, depth - prefix.len());
    }
}

struct Worker {
    path: Vec<u8>,
    nodes: u64,
    next_check: u64,
    calling_thread: bool,
}

/// Canonical move sequences of length `len` (0, 1 or 2): the work items.
fn root_prefixes(len: usize) -> Vec<Vec<u8>> {
    let mut out: Vec<Vec<u8>> = vec![vec![]];
    for _ in 0..len {
        let mut longer = Vec::new();
        for p in &out {
            for m in 0..N_MOVE as u8 {
                if p.last().is_none_or(|&l| !redundant(l as usize, m as usize)) {
                    let mut q = p.clone();
                    q.push(m);
                    longer.push(q);
                }
            }
        }
        out = longer;
    }
    out
}

/// The heuristic's value for a cube: a proven minimum solution length.
pub fn lower_bound(t: &OptimalTables, cube: &CubieCube) -> usize {
    Search::root_node(t, cube).bound()
}

/// Find an optimal solution of `cube` (or all within `within` of optimal).
pub fn solve_optimal(t: &OptimalTables, cube: &CubieCube, options: &OptimalOptions) -> OptimalResult {
    let start = Instant::now();
    let threads = options.threads.clamp(1, MAX_THREADS);
    let root = Search::root_node(t, cube);
    let bound = root.bound();
    let search = Search {
        t,
        axis: t.axis_table(),
        axis_move: axis_moves(),
        root_cube: *cube,
        root,
        options,
        deadline: options.timeout.and_then(|d| start.checked_add(d)),
        cancel: options.cancel.clone().unwrap_or_default(),
        interrupted: AtomicBool::new(false),
        stop: AtomicBool::new(false),
        timed_out: AtomicBool::new(false),
        nodes: AtomicU64::new(0),
        found: Mutex::new(Vec::new()),
    };
    // An upper bound from a quick two-phase search: when it meets the lower
    // bound, the two-phase solution is optimal and no IDA* is needed.
    let quick = twophase::solve(
        &t.base,
        cube,
        &SolveOptions {
            max_length: Some(bound),
            timeout: Some(Duration::from_millis(5)),
            threads: 1,
            cancel: options.cancel.clone(),
            interrupt: None,
        },
    );
    let upper = quick.moves.clone();
    let upper_len = upper.as_ref().map_or(usize::MAX, |m| m.len());
    let mut proven = bound;
    let mut optimal_len = None;
    let mut depth = bound;
    loop {
        if let Some(upper) = upper.as_ref().filter(|u| !options.enumerate && depth >= u.len()) {
            // Every shorter length is excluded: the two-phase solution is optimal.
            optimal_len = Some(upper_len);
            search.found.lock().unwrap().push(upper.clone());
            break;
        }
        if depth > MAX_OPTIMAL && optimal_len.is_none() {
            break; // unreachable for a valid cube: God's number is 20
        }
        if optimal_len.is_some_and(|len| depth > len + options.within) {
            break;
        }
        search.iteration(depth, threads);
        if optimal_len.is_none() && !search.found.lock().unwrap().is_empty() {
            optimal_len = Some(depth);
        }
        if search.interrupted() {
            break;
        }
        if optimal_len.is_none() {
            proven = depth + 1;
        }
        if search.stop.load(Relaxed) {
            break; // a solution (or the solution limit) was reached
        }
        depth += 1;
    }
    let enumeration_complete = options.enumerate && !search.interrupted() && !search.stop.load(Relaxed);
    let mut solutions = std::mem::take(&mut *search.found.lock().unwrap());
    let status = match optimal_len {
        Some(len) => {
            proven = len;
            OptimalStatus::Optimal
        }
        None if search.cancelled() => OptimalStatus::Cancelled,
        None => OptimalStatus::Timeout,
    };
    if status != OptimalStatus::Optimal {
        solutions = upper.into_iter().collect();
    }
    solutions.sort_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.0.cmp(&b.0)));
    OptimalResult {
        status,
        solutions,
        lower_bound: proven,
        enumeration_complete,
        nodes: search.nodes.load(Relaxed),
        elapsed: start.elapsed(),
    }
}
