//! Symmetry-reduced coordinates under the 16 symmetries that keep the UD axis.
//!
//! A raw coordinate `x` belongs to class `classidx[x]`; with `s = sym[x]`,
//! `s * x * s^-1` is the class representative `rep[classidx[x]]`. The other
//! coordinate of a pruning index is conjugated by the same `s`.

use crate::coord::*;
use crate::cubie::CubieCube;
use crate::symmetry::{symmetries, N_SYM_D4H};
use crate::tables::{Poller, Progress};
use std::ops::ControlFlow;

/// Number of flip-slice classes.
pub const N_FLIPSLICE_CLASS: usize = 64430;
/// Number of corner-permutation classes.
pub const N_CORNER_CLASS: usize = 2768;

const UNSET: u32 = u32::MAX;

pub struct SymClass {
    /// `class << 4 | sym` of each raw coordinate: one load gives both.
    packed: Vec<u32>,
    pub rep: Vec<u32>,
    /// Bit `s` set when symmetry `s` maps the representative to itself.
    pub self_sym: Vec<u16>,
}

pub struct SymClasses {
    pub flipslice: SymClass,
    pub corners: SymClass,
    /// `twist_conj[16 * twist + s]`: the twist of `s * t * s^-1`.
    pub twist_conj: Vec<u16>,
    /// `ud_edges_conj[16 * ud + s]`.
    pub ud_edges_conj: Vec<u16>,
}

impl SymClass {
    /// (class index, symmetry) of a raw coordinate.
    #[inline(always)]
    pub fn class_sym(&self, raw: usize) -> (usize, usize) {
        let p = self.packed[raw] as usize;
        (p >> 4, p & 15)
    }

    /// Ask the CPU to start loading the entry of a raw coordinate.
    #[inline(always)]
    pub fn prefetch(&self, raw: usize) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: prefetching is a hint and never faults; the index is in bounds.
        unsafe {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            _mm_prefetch(self.packed.as_ptr().add(raw) as *const i8, _MM_HINT_T0);
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = raw;
    }
}

/// Reduce a raw coordinate space: `conj(x, s)` is the raw value of
/// `s * x * s^-1`. Classes are numbered in the order of their smallest raw
/// value, which is their representative; `sym[y]` is the first symmetry
/// that maps `y` to it. `poll` is asked whether to stop every 64 Ki raw
/// values (None when it says so).
fn reduce(
    n_raw: usize,
    conj: impl Fn(usize, usize) -> usize,
    mut poll: impl FnMut() -> ControlFlow<()>,
) -> Option<SymClass> {
    let syms = symmetries();
    // `class << 4 | sym` straight away: one array, one random access a conjugate.
    let mut packed = vec![UNSET; n_raw];
    let mut rep = Vec::new();
    let mut self_sym = Vec::new();
    for x in 0..n_raw {
        if x % (1 << 16) == 0 && poll().is_break() {
            return None;
        }
        if packed[x] != UNSET {
            continue;
        }
        let class = rep.len() as u32;
        assert!(class < 1 << 28, "class index must fit beside the symmetry in 32 bits");
        let mut mask = 0u16;
        for s in 0..N_SYM_D4H {
            // y = s^-1 * x * s, so that s * y * s^-1 = x (the representative).
            let y = conj(x, syms.inverse[s]);
            if y == x {
                mask |= 1 << s;
            }
            if packed[y] == UNSET {
                packed[y] = class << 4 | s as u32;
            }
        }
        rep.push(x as u32);
        self_sym.push(mask);
    }
    Some(SymClass { packed, rep, self_sym })
}

/// The raw conjugation of a corner coordinate that `cube(x)` puts on a
/// cube and `raw(c)` reads back, by multiplying corner cubies.
fn corner_conj(cube: impl Fn(usize) -> CubieCube, raw: impl Fn(&CubieCube) -> usize) -> impl Fn(usize, usize) -> usize {
    move |x, s| raw(&conjugate_corners(&cube(x), s))
}

/// `table[16 * x + s]`: the raw value of `s * x * s^-1`, by `conj` (which
/// conjugates the cubies that `raw` reads).
fn conj_table(
    n: usize,
    cube: impl Fn(usize) -> CubieCube,
    conj: fn(&CubieCube, usize) -> CubieCube,
    raw: impl Fn(&CubieCube) -> usize,
) -> Vec<u16> {
    let mut table = vec![0u16; n * N_SYM_D4H];
    for x in 0..n {
        let c = cube(x);
        for s in 0..N_SYM_D4H {
            table[N_SYM_D4H * x + s] = raw(&conj(&c, s)) as u16;
        }
    }
    table
}

/// The 12 edge orientations of a cube as one number, edge 0 the highest
/// bit: the flip coordinate is this shifted right by one (it leaves out the
/// last edge, whose orientation the others fix).
fn edge_orientations(c: &CubieCube) -> u16 {
    c.eo.iter().fold(0, |acc, &o| 2 * acc + o as u16)
}

/// `s * c * s^-1`, edges only (the corners are the symmetry's): half the
/// work of a whole conjugation, for the tables built on every load.
fn conjugate_edges(c: &CubieCube, s: usize) -> CubieCube {
    let syms = symmetries();
    let mut d = syms.cubes[s];
    d.edge_multiply(c);
    d.edge_multiply(&syms.cubes[syms.inverse[s]]);
    d
}

/// `s * c * s^-1`, corners only (the edges are the symmetry's).
fn conjugate_corners(c: &CubieCube, s: usize) -> CubieCube {
    let syms = symmetries();
    let mut d = syms.cubes[s];
    d.corner_multiply(c);
    d.corner_multiply(&syms.cubes[syms.inverse[s]]);
    d
}

/// How the 16 symmetries conjugate (flip, ordered slice edges), as lookups:
/// multiplying cubies for each of the 24 million raw values of the large
/// table's edge coordinate took seconds on every load, the lookups take
/// milliseconds. The conjugate's edge orientations are those of the
/// cube's own edges carried to their new places (a function of the flip)
/// plus what the symmetry adds at the places of the slice edges (a
/// function of the slice coordinate): `flip_eo ^ slice_eo`. A unit test
/// checks this against cubie conjugation.
struct EdgeConj {
    /// `slice[16 * slice_sorted + s]`: the conjugate's slice coordinate.
    slice: Vec<u16>,
    /// `slice_eo[16 * slice_sorted + s]`: the conjugate's edge orientations
    /// ([`edge_orientations`]) less those of the slice edges at home.
    slice_eo: Vec<u16>,
    /// `flip_eo[16 * flip + s]`: the conjugate's edge orientations when the
    /// slice edges are at home.
    flip_eo: Vec<u16>,
}

impl EdgeConj {
    fn build() -> EdgeConj {
        let home: Vec<u16> =
            (0..N_SYM_D4H).map(|s| edge_orientations(&conjugate_edges(&CubieCube::SOLVED, s))).collect();
        let mut slice = vec![0u16; N_EDGE4 * N_SYM_D4H];
        let mut slice_eo = vec![0u16; N_EDGE4 * N_SYM_D4H];
        for ss in 0..N_EDGE4 {
            let mut c = CubieCube::SOLVED;
            set_slice_sorted(&mut c, ss);
            for s in 0..N_SYM_D4H {
                let d = conjugate_edges(&c, s);
                slice[N_SYM_D4H * ss + s] = slice_sorted(&d) as u16;
                slice_eo[N_SYM_D4H * ss + s] = edge_orientations(&d) ^ home[s];
            }
        }
        let mut flip_eo = vec![0u16; N_FLIP * N_SYM_D4H];
        for f in 0..N_FLIP {
            let mut c = CubieCube::SOLVED;
            set_flip(&mut c, f);
            for s in 0..N_SYM_D4H {
                flip_eo[N_SYM_D4H * f + s] = edge_orientations(&conjugate_edges(&c, s));
            }
        }
        EdgeConj { slice, slice_eo, flip_eo }
    }

    /// (flip, slice_sorted) of `s * c * s^-1` for a cube `c` with these.
    #[inline(always)]
    fn conj(&self, flip: usize, slice_sorted: usize, s: usize) -> (usize, usize) {
        let at = N_SYM_D4H * slice_sorted + s;
        let eo = self.flip_eo[N_SYM_D4H * flip + s] ^ self.slice_eo[at];
        ((eo >> 1) as usize, self.slice[at] as usize)
    }
}

/// Flip x ordered slice-edge positions, reduced: the edge part of the
/// optimal solver's large table. Computed on each load of the large preset
/// (about 0.2 s); `progress` is polled ([`Poller`]) and None returned when it
/// says to stop.
pub fn reduce_flipslicesorted(progress: Progress) -> Option<SymClass> {
    let ec = EdgeConj::build();
    let mut poller = Poller::new(progress);
    reduce(
        N_FLIP * N_EDGE4,
        |x, s| {
            let (f, ss) = ec.conj(x % N_FLIP, x / N_FLIP, s);
            N_FLIP * ss + f
        },
        || poller.check(),
    )
}

impl SymClasses {
    pub fn build() -> SymClasses {
        let ec = EdgeConj::build();
        let flipslice = reduce(
            N_FLIPSLICE,
            |x, s| {
                let (f, ss) = ec.conj(x % N_FLIP, N_PERM_4 * (x / N_FLIP), s);
                N_FLIP * (ss / N_PERM_4) + f
            },
            || ControlFlow::Continue(()),
        )
        .expect("never stopped");
        let corners_class = reduce(
            N_CORNERS,
            corner_conj(
                |x| {
                    let mut c = CubieCube::SOLVED;
                    set_corners(&mut c, x);
                    c
                },
                corners,
            ),
            || ControlFlow::Continue(()),
        )
        .expect("never stopped");
        let twist_conj = conj_table(
            N_TWIST,
            |x| {
                let mut c = CubieCube::SOLVED;
                set_twist(&mut c, x);
                c
            },
            conjugate_corners,
            twist,
        );
        let ud_edges_conj = conj_table(
            N_UD_EDGES,
            |x| {
                let mut c = CubieCube::SOLVED;
                set_ud_edges(&mut c, x);
                c
            },
            conjugate_edges,
            ud_edges,
        );
        SymClasses { flipslice, corners: corners_class, twist_conj, ud_edges_conj }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::moves::MoveSeq;

    #[test]
    fn class_counts_are_the_known_ones() {
        let s = SymClasses::build();
        assert_eq!(s.flipslice.rep.len(), N_FLIPSLICE_CLASS);
        assert_eq!(s.corners.rep.len(), N_CORNER_CLASS);
        assert!(s.flipslice.packed.iter().all(|&p| (p >> 4) < N_FLIPSLICE_CLASS as u32));
    }

    /// CRC-32 of a reduction's three arrays (little-endian), in order.
    fn digest(c: &SymClass) -> u32 {
        let mut h = crc32fast::Hasher::new();
        c.packed.iter().for_each(|p| h.update(&p.to_le_bytes()));
        c.rep.iter().for_each(|p| h.update(&p.to_le_bytes()));
        c.self_sym.iter().for_each(|p| h.update(&p.to_le_bytes()));
        h.finalize()
    }

    /// The digests of the reductions as cubie conjugation made them (before
    /// the lookups of `EdgeConj`): the pruning tables' files index by these
    /// classes, so any change of class order or symmetry would be a new table.
    #[test]
    fn reductions_are_the_cubie_ones() {
        let s = SymClasses::build();
        assert_eq!(digest(&s.flipslice), 0xa6ce_483c, "flip-slice classes");
        assert_eq!(digest(&s.corners), 0xde17_bcd5, "corner classes");
        let table_crc = |t: &[u16]| {
            let mut h = crc32fast::Hasher::new();
            t.iter().for_each(|x| h.update(&x.to_le_bytes()));
            h.finalize()
        };
        assert_eq!(table_crc(&s.twist_conj), 0xba79_aa68, "twist conjugation");
        assert_eq!(table_crc(&s.ud_edges_conj), 0x79bc_6323, "U/D-edge conjugation");
        let large = reduce_flipslicesorted(&crate::tables::no_progress).unwrap();
        assert_eq!(large.rep.len(), crate::tables::pruning::N_FLIPSLICESORTED_CLASS);
        assert_eq!(digest(&large), 0x3779_4ead, "flip-sorted-slice classes");
    }

    #[test]
    fn edge_lookups_conjugate_as_cubies_do() {
        let ec = EdgeConj::build();
        let syms = symmetries();
        let mut rng = crate::random::Rng::new(5);
        // Every flip and every slice coordinate, each beside a random other.
        let mut pairs: Vec<(usize, usize)> = (0..N_FLIP).map(|f| (f, rng.below(N_EDGE4 as u64) as usize)).collect();
        pairs.extend((0..N_EDGE4).map(|ss| (rng.below(N_FLIP as u64) as usize, ss)));
        for (f, ss) in pairs {
            let mut c = CubieCube::SOLVED;
            set_slice_sorted(&mut c, ss);
            set_flip(&mut c, f);
            for s in 0..N_SYM_D4H {
                let d = syms.conjugate(&c, s);
                assert_eq!(ec.conj(f, ss, s), (flip(&d), slice_sorted(&d)), "flip {f}, slice {ss}, symmetry {s}");
            }
        }
    }

    #[test]
    fn the_large_reduction_stops_when_told() {
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let stop = |name: &str, _: u64, _: u64| {
            assert_eq!(name, crate::tables::POLL, "a load reports no progress of its own");
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            ControlFlow::Break(())
        };
        let t = std::time::Instant::now();
        // The poller waits its interval before the first poll.
        assert!(reduce_flipslicesorted(&stop).is_none());
        assert_eq!(calls.into_inner(), 1);
        assert!(t.elapsed() < std::time::Duration::from_secs(2), "{:?}", t.elapsed());
    }

    #[test]
    fn representative_is_the_conjugate() {
        let s = SymClasses::build();
        let syms = symmetries();
        let c = CubieCube::from_moves(&MoveSeq::parse("R U F' L2 D B' R2 U' F").unwrap());
        let raw = N_FLIP * (slice_sorted(&c) / N_PERM_4) + flip(&c);
        let (class, sym) = s.flipslice.class_sym(raw);
        let conj = syms.conjugate(&c, sym);
        let conj_raw = N_FLIP * (slice_sorted(&conj) / N_PERM_4) + flip(&conj);
        assert_eq!(conj_raw as u32, s.flipslice.rep[class]);
        assert_eq!(s.twist_conj[16 * twist(&c) + sym] as usize, twist(&conj));
    }
}
