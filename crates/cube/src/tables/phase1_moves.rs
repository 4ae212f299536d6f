//! The phase-1 move table of the `fast` preset: for every phase-1 state,
//! which of the 18 moves bring it closer to H, which keep its distance and
//! which take it farther.
//!
//! The mod-3 table answers "how far is this child?" one child at a time, so
//! the search looks up all 18 children of every node it expands, each a
//! random access into a table far larger than the caches. With this table a
//! node's one entry names the children worth visiting and their exact
//! distances, so the search reads memory only for the children it visits —
//! the idea behind the fastest public two-phase solvers (Rokicki's cube20src
//! stores per-move distance changes beside the distance; our encoding is our
//! own). It is 4 bytes per entry, 564 MB, against 35 MB for the mod-3 table.
//!
//! Encoding: moves are taken in three groups of six (index `6 g .. 6 g + 5`).
//! Each move's change is a base-3 digit (0 closer, 1 same, 2 farther); a
//! group's six digits make a number below 729, held in bits `10 g .. 10 g + 9`.
//! An entry is indexed like the mod-3 table, by (flip-slice class,
//! conjugated twist), so it describes the class representative; a move `m`
//! of the searched state is the move `s m s^-1` of the representative.

use super::cache::{Cached, Payload};
use super::move_tables::MoveTables;
use super::pruning::{Mod3Table, N_PHASE1_ENTRIES};
use super::sym_classes::{SymClasses, N_FLIPSLICE_CLASS};
use super::Progress;
use crate::coord::{N_FLIP, N_PERM_4, N_TWIST};
use crate::moves::N_MOVE;
use crate::symmetry::{symmetries, N_SYM_D4H};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering::Relaxed};
use std::sync::mpsc;
use std::time::Duration;

const GROUPS: usize = 3;
const GROUP_MOVES: usize = 6;
const CODES: usize = 729; // 3^6
const GROUP_BITS: u32 = 10;
const CODE_MASK: u32 = (1 << GROUP_BITS) - 1;
/// Per-move changes counted over the whole table, as the build found them:
/// closer, same, farther. A cached file that counts otherwise is rejected.
pub const PHASE1_MOVE_COUNTS: [u64; 3] = [548_441_058, 1_440_393_683, 547_516_639];

/// One 32-bit entry per phase-1 state, two to a 64-bit word (the first in
/// the low half), as the file stores them: a loaded table keeps the memory
/// it was read into.
pub struct Phase1MoveTable {
    words: Vec<u64>,
    len: usize,
    /// `decode[(s * GROUPS + g) * CODES + code]`: the closer moves (bits 0..17)
    /// and the same-distance moves (bits 32..49) of a state whose
    /// representative, by symmetry `s`, has `code` in group `g`.
    decode: Vec<u64>,
}

/// Moves of a searched state by their change in phase-1 distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MoveClasses {
    pub closer: u32,
    pub same: u32,
}

impl Phase1MoveTable {
    fn new(entries: &[u32]) -> Self {
        let mut words = super::memory::table_vec(entries.len().div_ceil(2));
        words.extend(entries.chunks(2).map(|p| p[0] as u64 | (p.get(1).copied().unwrap_or(0) as u64) << 32));
        Phase1MoveTable { words, len: entries.len(), decode: decode_tables() }
    }

    #[inline(always)]
    fn entry(&self, idx: usize) -> u32 {
        (self.words[idx / 2] >> (32 * (idx % 2))) as u32
    }

    fn entries(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.len).map(|i| self.entry(i))
    }

    /// The moves of a state whose entry is `idx` and whose symmetry to its
    /// class representative is `sym`.
    #[inline(always)]
    pub fn classes(&self, idx: usize, sym: usize) -> MoveClasses {
        let e = self.entry(idx);
        let base = sym * GROUPS * CODES;
        let mut both = 0u64;
        for g in 0..GROUPS {
            let code = ((e >> (GROUP_BITS * g as u32)) & CODE_MASK) as usize;
            both |= self.decode[base + g * CODES + code];
        }
        MoveClasses { closer: both as u32, same: (both >> 32) as u32 }
    }

    /// Ask the CPU to start loading an entry's cache line.
    #[inline(always)]
    pub fn prefetch(&self, idx: usize) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: prefetching is a hint and never faults; the index is in bounds.
        unsafe {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            _mm_prefetch(self.words.as_ptr().add(idx / 2) as *const i8, _MM_HINT_T0);
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = idx;
    }
}

/// The digit of move `m` in an entry (0 closer, 1 same, 2 farther).
fn digit(entry: u32, m: usize) -> u32 {
    let (g, k) = (m / GROUP_MOVES, m % GROUP_MOVES);
    let code = (entry >> (GROUP_BITS * g as u32)) & CODE_MASK;
    code / 3u32.pow(k as u32) % 3
}

fn decode_tables() -> Vec<u64> {
    let syms = symmetries();
    let mut decode = vec![0u64; N_SYM_D4H * GROUPS * CODES];
    for s in 0..N_SYM_D4H {
        for g in 0..GROUPS {
            for code in 0..CODES {
                let entry = (code as u32) << (GROUP_BITS * g as u32);
                let mut both = 0u64;
                for m in 0..N_MOVE {
                    // Move m of the searched state is move s m s^-1 of the representative.
                    let rep_move = syms.conj_move[s][m].index();
                    if rep_move / GROUP_MOVES != g {
                        continue;
                    }
                    match digit(entry, rep_move) {
                        0 => both |= 1 << m,
                        1 => both |= 1 << (32 + m),
                        _ => {}
                    }
                }
                decode[(s * GROUPS + g) * CODES + code] = both;
            }
        }
    }
    decode
}

/// Counts of closer, same and farther moves over a table file's payload.
pub fn move_counts_of_payload(payload: &[u8]) -> [u64; 3] {
    move_counts(payload.chunks_exact(4).map(|b| u32::from_le_bytes(b.try_into().unwrap())))
}

/// Counts of closer, same and farther moves over the whole table.
pub fn move_counts(entries: impl IntoIterator<Item = u32>) -> [u64; 3] {
    // Per 10-bit code, its closer count in the low half and its same count in
    // the high half, so that one addition counts both; a malformed code counts
    // 18 farther moves (it cannot match the committed counts).
    let mut per_code = [0u64; 1 << GROUP_BITS];
    for (code, counts) in per_code.iter_mut().enumerate().take(CODES) {
        for k in 0..GROUP_MOVES {
            match code / 3usize.pow(k as u32) % 3 {
                0 => *counts += 1,
                1 => *counts += 1 << 32,
                _ => {}
            }
        }
    }
    let (mut closer, mut same, mut all) = (0u64, 0u64, 0u64);
    let mut packed = 0u64;
    for (n, e) in entries.into_iter().enumerate() {
        for g in 0..GROUPS {
            packed += per_code[((e >> (GROUP_BITS * g as u32)) & CODE_MASK) as usize];
        }
        all += N_MOVE as u64;
        // Each half grows by at most 18 an entry: empty it long before it fills.
        if n % (1 << 24) == (1 << 24) - 1 {
            (closer, same, packed) = (closer + (packed & 0xffff_ffff), same + (packed >> 32), 0);
        }
    }
    (closer, same) = (closer + (packed & 0xffff_ffff), same + (packed >> 32));
    [closer, same, all - closer - same]
}

/// Whether every entry is well formed: three codes below 729, top bits clear.
fn well_formed(mut entries: impl Iterator<Item = u32>) -> bool {
    entries.all(|e| {
        e >> (GROUP_BITS * GROUPS as u32) == 0
            && (0..GROUPS).all(|g| ((e >> (GROUP_BITS * g as u32)) & CODE_MASK) < CODES as u32)
    })
}

impl Cached for Phase1MoveTable {
    fn to_bytes(&self) -> Vec<u8> {
        self.entries().flat_map(|e| e.to_le_bytes()).collect()
    }
    fn from_bytes(bytes: &[u8], entries: usize) -> Option<Self> {
        let words: Vec<u32> = bytes.chunks_exact(4).map(|b| u32::from_le_bytes(b.try_into().unwrap())).collect();
        (bytes.len() == 4 * entries && well_formed(words.iter().copied())).then(|| Phase1MoveTable::new(&words))
    }
    /// The words as read: no second copy of 564 MB. Not scanned again: the
    /// read has compared the payload with the committed table's checksum and
    /// move counts.
    fn from_payload(payload: Payload, entries: usize) -> Option<Self> {
        (payload.bytes().len() == 4 * entries).then(|| Phase1MoveTable {
            words: payload.into_words(),
            len: entries,
            decode: decode_tables(),
        })
    }
}

/// How often the building thread reports progress (and hears a stop).
const REPORT_EVERY: Duration = Duration::from_millis(50);

/// Build from the mod-3 table: a move's change is the difference of the
/// two states' values mod 3. Classes are shared among all cores; each
/// class's 18 neighbour classes hold its entries' neighbours, so the reads
/// stay within a few kilobytes per class. None when `progress` stops it.
pub fn build(moves: &MoveTables, syms: &SymClasses, mod3: &Mod3Table, progress: Progress) -> Option<Phase1MoveTable> {
    let name = super::pruning::PHASE1_MOVES_FILE.name;
    let mut entries = super::memory::table_vec::<u32>(N_PHASE1_ENTRIES);
    entries.resize(N_PHASE1_ENTRIES, 0);
    let chunks: Vec<&mut [u32]> = entries.chunks_mut(N_TWIST).collect();
    let chunks = std::sync::Mutex::new(chunks.into_iter().enumerate());
    let (done, stop) = (AtomicUsize::new(0), AtomicBool::new(false));
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let total = N_FLIPSLICE_CLASS as u64;
    progress(name, 0, total).is_continue().then_some(())?;
    std::thread::scope(|scope| {
        let (alive, finished) = mpsc::channel::<()>();
        for _ in 0..threads {
            let alive = alive.clone();
            let (chunks, done, stop) = (&chunks, &done, &stop);
            scope.spawn(move || {
                let _alive = alive; // dropped when this worker ends, however it ends
                while !stop.load(Relaxed) {
                    let Some((class, chunk)) = chunks.lock().expect("no builder panicked").next() else { return };
                    fill_class(moves, syms, mod3, class, chunk);
                    done.fetch_add(1, Relaxed);
                }
            });
        }
        drop(alive);
        while let Err(mpsc::RecvTimeoutError::Timeout) = finished.recv_timeout(REPORT_EVERY) {
            if !stop.load(Relaxed) && progress(name, done.load(Relaxed) as u64, total).is_break() {
                stop.store(true, Relaxed);
            }
        }
    });
    if stop.into_inner() {
        return None;
    }
    progress(name, total, total).is_continue().then_some(())?;
    let counts = move_counts(entries.iter().copied());
    assert_eq!(counts, PHASE1_MOVE_COUNTS, "{name}: move counts differ from the committed ones");
    Some(Phase1MoveTable::new(&entries))
}

/// The entries of one flip-slice class: one per twist.
fn fill_class(moves: &MoveTables, syms: &SymClasses, mod3: &Mod3Table, class: usize, out: &mut [u32]) {
    let fs = &syms.flipslice;
    let rep = fs.rep[class] as usize;
    let (flip, slice) = (rep % N_FLIP, rep / N_FLIP);
    let base = N_TWIST * class;
    out.fill(0);
    for m in 0..N_MOVE {
        let flip1 = moves.flip[N_MOVE * flip + m] as usize;
        let slice1 = moves.slice_sorted[N_MOVE * N_PERM_4 * slice + m] as usize / N_PERM_4;
        let (class1, sym1) = fs.class_sym(N_FLIP * slice1 + flip1);
        let (g, weight) = (m / GROUP_MOVES, 3u32.pow((m % GROUP_MOVES) as u32));
        for (twist, entry) in out.iter_mut().enumerate() {
            let twist1 = moves.twist[N_MOVE * twist + m] as usize;
            let idx1 = N_TWIST * class1 + syms.twist_conj[N_SYM_D4H * twist1 + sym1] as usize;
            let (v0, v1) = (mod3.get(base + twist), mod3.get(idx1));
            // v1 - v0 mod 3: 0 same, 1 farther, 2 closer.
            let change = match (v1 + 3 - v0) % 3 {
                2 => 0,
                0 => 1,
                _ => 2,
            };
            *entry += (change * weight) << (GROUP_BITS * g as u32);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tables::cache::{self, FileState, Golden, TableFile};

    /// An entry whose move `m` has change `changes[m]`.
    fn entry(changes: &[u32; N_MOVE]) -> u32 {
        let mut e = 0;
        for (m, &c) in changes.iter().enumerate() {
            e += (c * 3u32.pow((m % GROUP_MOVES) as u32)) << (GROUP_BITS * (m / GROUP_MOVES) as u32);
        }
        e
    }

    #[test]
    fn an_entry_decodes_to_its_moves_under_the_identity() {
        let changes: [u32; N_MOVE] = std::array::from_fn(|m| (m as u32 * 7 + 1) % 3);
        let t = Phase1MoveTable::new(&[entry(&changes)]);
        let classes = t.classes(0, 0);
        for (m, &c) in changes.iter().enumerate() {
            assert_eq!(classes.closer >> m & 1 == 1, c == 0, "move {m}");
            assert_eq!(classes.same >> m & 1 == 1, c == 1, "move {m}");
        }
        assert_eq!(move_counts([entry(&changes)]), [6, 6, 6]);
    }

    #[test]
    fn a_symmetry_maps_each_move_to_its_conjugate() {
        let syms = symmetries();
        let changes: [u32; N_MOVE] = std::array::from_fn(|m| (m as u32 % 5) % 3);
        let t = Phase1MoveTable::new(&[entry(&changes)]);
        for s in 0..N_SYM_D4H {
            let classes = t.classes(0, s);
            for m in 0..N_MOVE {
                let c = changes[syms.conj_move[s][m].index()];
                assert_eq!(classes.closer >> m & 1 == 1, c == 0, "symmetry {s}, move {m}");
                assert_eq!(classes.same >> m & 1 == 1, c == 1, "symmetry {s}, move {m}");
            }
        }
    }

    #[test]
    fn malformed_entries_are_refused() {
        assert!(well_formed([entry(&[2; N_MOVE])].into_iter()));
        assert!(!well_formed([1 << 30].into_iter()));
        assert!(!well_formed([CODES as u32].into_iter()));
        assert!(Phase1MoveTable::from_bytes(&[0; 7], 2).is_none());
    }

    #[test]
    fn an_altered_move_table_under_a_valid_checksum_is_invalid() {
        let entries: Vec<u32> = (0..40u32).map(|i| entry(&std::array::from_fn(|m| (i + m as u32) % 3))).collect();
        let file = TableFile {
            name: "moves-unit",
            entries: 40,
            golden: Golden::MoveChanges(move_counts(entries.iter().copied())),
        };
        let dir = std::env::temp_dir().join(format!("manipla-phase1-moves-test-{}", std::process::id()));
        let payload = Phase1MoveTable::new(&entries).to_bytes();
        cache::write(&dir, &file, &payload).unwrap();
        assert_eq!(cache::state(&dir, &file), FileState::Valid);
        let mut altered = entries;
        altered[3] = entry(&[0; N_MOVE]); // every move of one state now "closer"
        cache::write(&dir, &file, &Phase1MoveTable::new(&altered).to_bytes()).unwrap();
        assert!(matches!(cache::state(&dir, &file), FileState::Invalid(why) if why.contains("move changes")));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
