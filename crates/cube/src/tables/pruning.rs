//! Pruning tables: lower bounds on the number of moves to the phase goal.
//!
//! The phase-1 table stores the distance mod 3 in two bits per entry; the
//! search recovers exact distances from the parent's distance (a move changes
//! it by at most one). The phase-2 table stores the exact distance in four
//! bits, saturated at 15 ("15 or more"), so that a phase-1 leaf gets its
//! phase-2 bound with one lookup. The all-ones value marks entries not yet
//! reached while building. Both are filled by a breadth-first sweep over
//! symmetry classes that runs forwards while the frontier is small and
//! backwards once most entries are known, on all cores.

use super::cache::{Cached, Golden, Payload, TableFile};
use super::move_tables::{MoveTables, PHASE2_MOVES};
use super::sym_classes::{SymClass, SymClasses, N_CORNER_CLASS, N_FLIPSLICE_CLASS};
use super::Progress;
use crate::coord::*;
use crate::moves::N_MOVE;
use crate::symmetry::N_SYM_D4H;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::Relaxed};
use std::sync::mpsc;
use std::time::Duration;

/// How often the thread that builds a table reports progress (and hears a stop).
const REPORT_EVERY: Duration = Duration::from_millis(50);

pub const N_PHASE1_ENTRIES: usize = N_FLIPSLICE_CLASS * N_TWIST;
pub const N_PHASE2_ENTRIES: usize = N_CORNER_CLASS * N_UD_EDGES;
pub const N_CORNSLICE_ENTRIES: usize = N_CORNERS * N_PERM_4;

pub const PHASE1_FILE: TableFile =
    TableFile { name: "phase1_prune", entries: N_PHASE1_ENTRIES, golden: Golden::Mod3(PHASE1_DEPTHS) };
pub const PHASE2_FILE: TableFile =
    TableFile { name: "phase2_prune", entries: N_PHASE2_ENTRIES, golden: Golden::Depth4(PHASE2_DEPTHS) };
pub const CORNSLICE_FILE: TableFile =
    TableFile { name: "cornslice_prune", entries: N_CORNSLICE_ENTRIES, golden: Golden::Depth8(CORNSLICE_DEPTHS) };
/// The `fast` preset's phase-1 move table (`phase1_moves`), over the phase-1 table's entries.
pub const PHASE1_MOVES_FILE: TableFile = TableFile {
    name: "phase1_moves",
    entries: N_PHASE1_ENTRIES,
    golden: Golden::MoveChanges(super::phase1_moves::PHASE1_MOVE_COUNTS),
};
/// Flip-slice classes with the slice edges' order (optimal solver, large preset).
pub const N_FLIPSLICESORTED_CLASS: usize = 1_523_864;
pub const N_LARGE_ENTRIES: usize = N_FLIPSLICESORTED_CLASS * N_TWIST;
pub const LARGE_FILE: TableFile =
    TableFile { name: "optimal_large_prune", entries: N_LARGE_ENTRIES, golden: Golden::Mod3(LARGE_DEPTHS) };
pub const N_CORNER_PDB_ENTRIES: usize = N_CORNER_CLASS * N_TWIST;
pub const CORNER_PDB_FILE: TableFile =
    TableFile { name: "corners_pdb", entries: N_CORNER_PDB_ENTRIES, golden: Golden::Depth4(CORNER_PDB_DEPTHS) };

/// Number of entries at each exact distance, as the build found them.
/// Committed golden values: a build that disagrees is rejected, and so is a
/// cached file whose values are not counted so (`cache::read`).
pub const PHASE1_DEPTHS: &[u64] = &[1, 1, 5, 44, 487, 5841, 68364, 776568, 7950748, 52098876, 76236234, 3771112, 129];
pub const LARGE_DEPTHS: &[u64] =
    &[1, 2, 12, 115, 1346, 16634, 206208, 2506441, 29213223, 295422663, 1642511261, 1351952393, 10860248, 21];
pub const CORNER_PDB_DEPTHS: &[u64] = &[1, 4, 23, 213, 1974, 13968, 79267, 370042, 1422664, 3106728, 1052624, 6108];
pub const CORNSLICE_DEPTHS: &[u64] =
    &[1, 10, 67, 404, 2023, 8504, 28545, 69734, 127540, 179700, 189120, 199200, 116112, 44416, 2304];
/// Distances 0..14, then the count of entries 15 or more away.
pub const PHASE2_DEPTHS: &[u64] =
    &[1, 3, 10, 52, 285, 1318, 5671, 26502, 115467, 470846, 1853056, 6535823, 18349792, 32843350, 34118883, 17284701];

/// The distance of a neighbour of a node at distance `d` whose mod-3 table
/// value is `v`: a move changes the distance by at most one, so it is the
/// one of d - 1, d, d + 1 with that value.
#[inline(always)]
pub fn neighbour_distance(d: usize, v: u32) -> usize {
    match (v as usize + 3 - d % 3) % 3 {
        0 => d,
        1 => d + 1,
        _ => d - 1,
    }
}

/// `BITS` bits per entry: 2 (distance mod 3) or 4 (distance, saturated at 15).
pub struct PackedTable<const BITS: usize> {
    pub words: Vec<u64>,
    pub entries: usize,
}

/// Phase-1 table: distance mod 3.
pub type Mod3Table = PackedTable<2>;
/// Phase-2 table: exact distance, 15 meaning 15 or more.
pub type DepthTable = PackedTable<4>;

const fn per_word(bits: usize) -> usize {
    64 / bits
}

const fn empty(bits: usize) -> u64 {
    (1 << bits) - 1
}

impl<const BITS: usize> PackedTable<BITS> {
    #[inline(always)]
    pub fn get(&self, idx: usize) -> u32 {
        let per = per_word(BITS);
        ((self.words[idx / per] >> ((idx % per) * BITS)) & empty(BITS)) as u32
    }

    /// Ask the CPU to start loading the entry's cache line.
    #[inline(always)]
    pub fn prefetch(&self, idx: usize) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: prefetching is a hint and never faults; the index is in bounds.
        unsafe {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            _mm_prefetch(self.words.as_ptr().add(idx / per_word(BITS)) as *const i8, _MM_HINT_T0);
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = idx;
    }

    /// How many entries hold each value.
    pub fn value_counts(&self) -> Vec<u64> {
        let mut counts = vec![0u64; 1 << BITS];
        for idx in 0..self.entries {
            counts[self.get(idx) as usize] += 1;
        }
        counts
    }
}

impl<const BITS: usize> Cached for PackedTable<BITS> {
    fn to_bytes(&self) -> Vec<u8> {
        self.words.iter().flat_map(|w| w.to_le_bytes()).collect()
    }
    fn from_bytes(bytes: &[u8], entries: usize) -> Option<Self> {
        if bytes.len() != entries.div_ceil(per_word(BITS)) * 8 {
            return None;
        }
        let mut words = super::memory::table_vec(bytes.len() / 8);
        words.extend(bytes.chunks_exact(8).map(|b| u64::from_le_bytes(b.try_into().unwrap())));
        Some(PackedTable { words, entries })
    }
    fn from_payload(payload: Payload, entries: usize) -> Option<Self> {
        // The words as read: no copy of (up to) 795 MiB.
        (payload.bytes().len() == entries.div_ceil(per_word(BITS)) * 8)
            .then(|| PackedTable { words: payload.into_words(), entries })
    }
}

/// A packed table while it is being filled by several threads.
struct Building<const BITS: usize> {
    words: Vec<AtomicU64>,
}

impl<const BITS: usize> Building<BITS> {
    const EMPTY: u64 = empty(BITS);
    const PER: usize = per_word(BITS);

    fn new(entries: usize) -> Self {
        let n = entries.div_ceil(Self::PER);
        let mut words = super::memory::table_vec(n);
        words.extend((0..n).map(|_| AtomicU64::new(u64::MAX)));
        Building { words }
    }
    #[inline(always)]
    fn get(&self, idx: usize) -> u64 {
        (self.words[idx / Self::PER].load(Relaxed) >> ((idx % Self::PER) * BITS)) & Self::EMPTY
    }
    #[inline(always)]
    fn word_is_empty(&self, idx: usize) -> bool {
        self.words[idx / Self::PER].load(Relaxed) == u64::MAX
    }
    /// Set an unreached entry to `value`; true if this call reached it.
    /// Concurrent writers in one sweep all write the same value, so the
    /// clear-bits operation is idempotent.
    #[inline(always)]
    fn reach(&self, idx: usize, value: u64) -> bool {
        let shift = (idx % Self::PER) * BITS;
        let word = &self.words[idx / Self::PER];
        if (word.load(Relaxed) >> shift) & Self::EMPTY != Self::EMPTY {
            return false;
        }
        let old = word.fetch_and(!((Self::EMPTY ^ value) << shift), Relaxed);
        (old >> shift) & Self::EMPTY == Self::EMPTY
    }
    /// The value that marks distance `depth`.
    fn value_of(depth: usize) -> u64 {
        if BITS == 2 {
            (depth % 3) as u64
        } else {
            depth as u64
        }
    }
    fn finish(self, entries: usize) -> PackedTable<BITS> {
        let mut words = super::memory::table_vec(self.words.len());
        words.extend(self.words.into_iter().map(AtomicU64::into_inner));
        PackedTable { words, entries }
    }
}

/// A coordinate space of (symmetry class, inner coordinate) pairs.
struct SymSpace<'a> {
    n_class: usize,
    n_inner: usize,
    moves: &'a [usize],
    /// Class and symmetry reached from the representative of a class by a move.
    step_class: &'a (dyn Fn(usize, usize) -> (usize, usize) + Sync),
    inner_move: &'a [u16],
    inner_conj: &'a [u16],
    self_sym: &'a [u16],
}

impl SymSpace<'_> {
    fn entries(&self) -> usize {
        self.n_class * self.n_inner
    }

    #[inline(always)]
    fn neighbour(&self, step: (usize, usize), inner: usize, m: usize) -> (usize, usize) {
        let inner1 = self.inner_move[N_MOVE * inner + m] as usize;
        (step.0, self.inner_conj[N_SYM_D4H * inner1 + step.1] as usize)
    }

    /// Sweep the classes `class` of one depth; returns entries reached.
    fn sweep_class<const BITS: usize>(
        &self,
        table: &Building<BITS>,
        class: usize,
        depth: usize,
        backwards: bool,
    ) -> u64 {
        let steps: Vec<(usize, usize)> = self.moves.iter().map(|&m| (self.step_class)(class, m)).collect();
        let (current, next) = (Building::<BITS>::value_of(depth), Building::<BITS>::value_of(depth + 1));
        let base = class * self.n_inner;
        let mut reached = 0;
        let mut inner = 0;
        while inner < self.n_inner {
            let idx = base + inner;
            let per = Building::<BITS>::PER;
            if !backwards && idx.is_multiple_of(per) && inner + per <= self.n_inner && table.word_is_empty(idx) {
                inner += per;
                continue;
            }
            let value = table.get(idx);
            if backwards && value == Building::<BITS>::EMPTY {
                for (k, &m) in self.moves.iter().enumerate() {
                    let (c1, i1) = self.neighbour(steps[k], inner, m);
                    if table.get(c1 * self.n_inner + i1) == current {
                        if table.reach(idx, next) {
                            reached += 1;
                        }
                        break;
                    }
                }
            } else if !backwards && value == current {
                for (k, &m) in self.moves.iter().enumerate() {
                    let (c1, i1) = self.neighbour(steps[k], inner, m);
                    reached += self.reach_with_symmetric(table, c1, i1, next);
                }
            }
            inner += 1;
        }
        reached
    }

    /// Reach (class, inner) and the entries that name the same cube through
    /// a symmetry of the class representative.
    fn reach_with_symmetric<const BITS: usize>(
        &self,
        table: &Building<BITS>,
        class: usize,
        inner: usize,
        value: u64,
    ) -> u64 {
        let mut reached = table.reach(class * self.n_inner + inner, value) as u64;
        let mut mask = self.self_sym[class] >> 1;
        let mut s = 1;
        while mask != 0 {
            if mask & 1 == 1 {
                let i2 = self.inner_conj[N_SYM_D4H * inner + s] as usize;
                reached += table.reach(class * self.n_inner + i2, value) as u64;
            }
            mask >>= 1;
            s += 1;
        }
        reached
    }

    /// Breadth-first fill; returns the table and the count at each depth
    /// (with four bits, the last count is of the entries 15 or more away),
    /// or None when `progress` stopped it. Workers sweep the classes of a
    /// depth while the calling thread reports progress every 50 ms.
    fn fill<const BITS: usize>(&self, name: &str, progress: Progress) -> Option<(PackedTable<BITS>, Vec<u64>)> {
        let total = self.entries() as u64;
        let table = Building::<BITS>::new(self.entries());
        let mut done = self.reach_with_symmetric(&table, 0, 0, 0);
        let mut depths = vec![done];
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        let mut depth = 0;
        progress(name, done, total).is_continue().then_some(())?;
        while done < total {
            if BITS == 4 && depth + 1 == Building::<BITS>::EMPTY as usize {
                depths.push(total - done);
                break;
            }
            let frontier = *depths.last().unwrap();
            let backwards = total - done < 4 * frontier;
            let (next_class, reached, stop) = (AtomicUsize::new(0), AtomicU64::new(0), AtomicBool::new(false));
            std::thread::scope(|scope| {
                let (alive, finished) = mpsc::channel::<()>();
                for _ in 0..threads {
                    let alive = alive.clone();
                    let (table, next_class, reached, stop) = (&table, &next_class, &reached, &stop);
                    scope.spawn(move || {
                        let _alive = alive; // dropped when this worker ends, however it ends
                        loop {
                            let start = next_class.fetch_add(64, Relaxed);
                            if start >= self.n_class {
                                return;
                            }
                            let mut n = 0;
                            for class in start..(start + 64).min(self.n_class) {
                                if stop.load(Relaxed) {
                                    return;
                                }
                                n += self.sweep_class(table, class, depth, backwards);
                            }
                            reached.fetch_add(n, Relaxed);
                        }
                    });
                }
                drop(alive);
                while let Err(mpsc::RecvTimeoutError::Timeout) = finished.recv_timeout(REPORT_EVERY) {
                    if !stop.load(Relaxed) && progress(name, done + reached.load(Relaxed), total).is_break() {
                        stop.store(true, Relaxed);
                    }
                }
            });
            if stop.into_inner() {
                return None;
            }
            let reached = reached.into_inner();
            assert!(reached > 0, "{name}: breadth-first fill stalled at depth {depth}");
            done += reached;
            depths.push(reached);
            depth += 1;
            progress(name, done, total).is_continue().then_some(())?;
        }
        progress(name, total, total).is_continue().then_some(())?;
        Some((table.finish(self.entries()), depths))
    }
}

const ALL_MOVES: [usize; N_MOVE] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17];

/// Corner class and symmetry reached from a corner class representative by a move.
fn corner_step<'a>(moves: &'a MoveTables, cs: &'a SymClass) -> impl Fn(usize, usize) -> (usize, usize) + Sync + 'a {
    move |class, m| cs.class_sym(moves.corners[N_MOVE * cs.rep[class] as usize + m] as usize)
}

/// Phase 1: reach the subgroup H (no twist, no flip, slice edges in the slice).
/// Each builder returns None when `progress` stopped it.
pub fn build_phase1(moves: &MoveTables, syms: &SymClasses, progress: Progress) -> Option<Mod3Table> {
    let fs = &syms.flipslice;
    let step = |class: usize, m: usize| {
        let rep = fs.rep[class] as usize;
        let (flip, slice) = (rep % N_FLIP, rep / N_FLIP);
        let flip1 = moves.flip[N_MOVE * flip + m] as usize;
        let slice1 = moves.slice_sorted[N_MOVE * N_PERM_4 * slice + m] as usize / N_PERM_4;
        let raw = N_FLIP * slice1 + flip1;
        fs.class_sym(raw)
    };
    let space = SymSpace {
        n_class: N_FLIPSLICE_CLASS,
        n_inner: N_TWIST,
        moves: &ALL_MOVES,
        step_class: &step,
        inner_move: &moves.twist,
        inner_conj: &syms.twist_conj,
        self_sym: &fs.self_sym,
    };
    let (table, depths) = space.fill::<2>(PHASE1_FILE.name, progress)?;
    check_depths(PHASE1_FILE.name, &depths, PHASE1_DEPTHS);
    Some(table)
}

/// Phase 2: solve corners and U/D edges with moves of H.
pub fn build_phase2(moves: &MoveTables, syms: &SymClasses, progress: Progress) -> Option<DepthTable> {
    let cs = &syms.corners;
    let step = corner_step(moves, cs);
    let space = SymSpace {
        n_class: N_CORNER_CLASS,
        n_inner: N_UD_EDGES,
        moves: &PHASE2_MOVES,
        step_class: &step,
        inner_move: &moves.ud_edges,
        inner_conj: &syms.ud_edges_conj,
        self_sym: &cs.self_sym,
    };
    let (table, depths) = space.fill::<4>(PHASE2_FILE.name, progress)?;
    check_depths(PHASE2_FILE.name, &depths, PHASE2_DEPTHS);
    Some(table)
}

/// Distance to solved edge orientation, twist and ordered slice edges, over
/// (flip-sorted-slice class, conjugated twist): the phase-1 table refined by
/// the order of the four slice edges, 24 times larger (795 MiB).
pub fn build_large(moves: &MoveTables, syms: &SymClasses, classes: &SymClass, progress: Progress) -> Option<Mod3Table> {
    let step = |class: usize, m: usize| {
        let rep = classes.rep[class] as usize;
        let (flip, slice) = (rep % N_FLIP, rep / N_FLIP);
        let raw = N_FLIP * moves.slice_sorted[N_MOVE * slice + m] as usize + moves.flip[N_MOVE * flip + m] as usize;
        classes.class_sym(raw)
    };
    let space = SymSpace {
        n_class: N_FLIPSLICESORTED_CLASS,
        n_inner: N_TWIST,
        moves: &ALL_MOVES,
        step_class: &step,
        inner_move: &moves.twist,
        inner_conj: &syms.twist_conj,
        self_sym: &classes.self_sym,
    };
    let (table, depths) = space.fill::<2>(LARGE_FILE.name, progress)?;
    check_depths(LARGE_FILE.name, &depths, LARGE_DEPTHS);
    Some(table)
}

/// The corner pattern database (Korf 1997), symmetry-reduced: exact
/// distance to solved corners over (corner class, conjugated twist).
pub fn build_corner_pdb(moves: &MoveTables, syms: &SymClasses, progress: Progress) -> Option<DepthTable> {
    let cs = &syms.corners;
    let step = corner_step(moves, cs);
    let space = SymSpace {
        n_class: N_CORNER_CLASS,
        n_inner: N_TWIST,
        moves: &ALL_MOVES,
        step_class: &step,
        inner_move: &moves.twist,
        inner_conj: &syms.twist_conj,
        self_sym: &cs.self_sym,
    };
    let (table, depths) = space.fill::<4>(CORNER_PDB_FILE.name, progress)?;
    check_depths(CORNER_PDB_FILE.name, &depths, CORNER_PDB_DEPTHS);
    Some(table)
}

/// A table whose depth histogram is not the golden one is a bug: never cache it.
fn check_depths(name: &str, found: &[u64], golden: &[u64]) {
    assert_eq!(found, golden, "{name}: depth histogram differs from the golden one");
}

/// Counts of table values 0, 1, 2 implied by a depth histogram.
pub fn mod3_counts(depths: &[u64]) -> [u64; 3] {
    let mut counts = [0u64; 3];
    for (d, &n) in depths.iter().enumerate() {
        counts[d % 3] += n;
    }
    counts
}

/// Exact phase-2 distance of (corner permutation, slice permutation).
pub struct CornSliceTable {
    pub depth: Vec<u8>,
}

impl CornSliceTable {
    #[inline(always)]
    pub fn get(&self, corners: usize, slice_sorted: usize) -> u32 {
        self.depth[N_PERM_4 * corners + slice_sorted] as u32
    }

    /// Ask the CPU to start loading an entry's cache line.
    #[inline(always)]
    pub fn prefetch(&self, corners: usize, slice_sorted: usize) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: prefetching is a hint and never faults; the index is in bounds.
        unsafe {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            _mm_prefetch(self.depth.as_ptr().add(N_PERM_4 * corners + slice_sorted) as *const i8, _MM_HINT_T0);
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = (corners, slice_sorted);
    }
}

impl Cached for CornSliceTable {
    fn to_bytes(&self) -> Vec<u8> {
        self.depth.clone()
    }
    fn from_bytes(bytes: &[u8], entries: usize) -> Option<Self> {
        (bytes.len() == entries && bytes.iter().all(|&d| d < 32)).then(|| CornSliceTable { depth: bytes.to_vec() })
    }
}

pub fn build_cornslice(moves: &MoveTables) -> CornSliceTable {
    let mut depth = vec![u8::MAX; N_CORNSLICE_ENTRIES];
    let mut queue = std::collections::VecDeque::from([0usize]);
    depth[0] = 0;
    while let Some(idx) = queue.pop_front() {
        let (corners, slice) = (idx / N_PERM_4, idx % N_PERM_4);
        for &m in &PHASE2_MOVES {
            let c1 = moves.corners[N_MOVE * corners + m] as usize;
            let s1 = moves.slice_sorted[N_MOVE * slice + m] as usize;
            let idx1 = N_PERM_4 * c1 + s1;
            if depth[idx1] == u8::MAX {
                depth[idx1] = depth[idx] + 1;
                queue.push_back(idx1);
            }
        }
    }
    let mut depths = vec![0u64; *depth.iter().max().unwrap() as usize + 1];
    for &d in &depth {
        depths[d as usize] += 1;
    }
    check_depths(CORNSLICE_FILE.name, &depths, CORNSLICE_DEPTHS);
    CornSliceTable { depth }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cornslice_reaches_everything_within_known_bounds() {
        let t = build_cornslice(&MoveTables::build());
        assert!(t.depth.iter().all(|&d| d != u8::MAX));
        let max = *t.depth.iter().max().unwrap();
        assert!(max <= 18, "phase-2 distances never exceed 18");
        let mut hist = vec![0u64; max as usize + 1];
        for &d in &t.depth {
            hist[d as usize] += 1;
        }
        assert_eq!(hist[0], 1);
        assert_eq!(hist[1], 10);
        assert_eq!(hist, CORNSLICE_DEPTHS);
    }

    #[test]
    fn a_build_stops_when_its_progress_callback_says_so() {
        use std::ops::ControlFlow;
        let (moves, syms) = (MoveTables::build(), SymClasses::build());
        let calls = AtomicUsize::new(0);
        let stop_at_third = |_: &str, _: u64, _: u64| match calls.fetch_add(1, Relaxed) {
            0 | 1 => ControlFlow::Continue(()),
            _ => ControlFlow::Break(()),
        };
        assert!(build_corner_pdb(&moves, &syms, &stop_at_third).is_none());
        assert_eq!(calls.load(Relaxed), 3, "the build went on reporting after it was told to stop");
        let all = |_: &str, _: u64, _: u64| ControlFlow::Continue(());
        assert!(build_corner_pdb(&moves, &syms, &all).is_some());
    }
}
