//! Integer coordinates of cubie sub-states: the index spaces of the move
//! and pruning tables. Every coordinate is 0 on the solved cube.

use crate::cubie::{CubieCube, N_CORNER, N_EDGE};

/// Corner orientations: 3^7.
pub const N_TWIST: usize = 2187;
/// Edge orientations: 2^11.
pub const N_FLIP: usize = 2048;
/// Positions of the four UD-slice edges, ignoring their order: C(12, 4).
pub const N_SLICE: usize = 495;
/// Permutations of four edges.
pub const N_PERM_4: usize = 24;
/// Positions and order of four given edges: 12!/8!.
pub const N_EDGE4: usize = 11880;
/// Corner permutations: 8!.
pub const N_CORNERS: usize = 40320;
/// Permutations of the eight U and D edges inside phase 2: 8!.
pub const N_UD_EDGES: usize = 40320;
/// Phase-1 raw coordinate flip x slice.
pub const N_FLIPSLICE: usize = N_FLIP * N_SLICE;

/// First edge of each four-edge group whose place the edge-4 coordinates track.
pub const SLICE_EDGES: u8 = 8;
pub const U_EDGES: u8 = 0;
pub const D_EDGES: u8 = 4;

const fn binomial(n: usize, k: usize) -> usize {
    if k > n {
        return 0;
    }
    let mut r = 1;
    let mut i = 0;
    while i < k {
        r = r * (n - i) / (i + 1);
        i += 1;
    }
    r
}

pub fn twist(c: &CubieCube) -> usize {
    c.co[..N_CORNER - 1].iter().fold(0, |acc, &o| 3 * acc + o as usize)
}

pub fn set_twist(c: &mut CubieCube, mut twist: usize) {
    let mut sum = 0;
    for i in (0..N_CORNER - 1).rev() {
        c.co[i] = (twist % 3) as u8;
        sum += c.co[i] as usize;
        twist /= 3;
    }
    c.co[N_CORNER - 1] = ((3 - sum % 3) % 3) as u8;
}

pub fn flip(c: &CubieCube) -> usize {
    c.eo[..N_EDGE - 1].iter().fold(0, |acc, &o| 2 * acc + o as usize)
}

pub fn set_flip(c: &mut CubieCube, mut flip: usize) {
    let mut sum = 0;
    for i in (0..N_EDGE - 1).rev() {
        c.eo[i] = (flip % 2) as u8;
        sum += c.eo[i] as usize;
        flip /= 2;
    }
    c.eo[N_EDGE - 1] = (sum % 2) as u8;
}

/// Lehmer rank of a permutation of 0..n (0 for the identity).
pub fn perm_rank(p: &[u8]) -> usize {
    let n = p.len();
    let mut rank = 0;
    for i in 0..n {
        let smaller_after = p[i + 1..].iter().filter(|&&x| x < p[i]).count();
        rank = rank * (n - i) + smaller_after;
    }
    rank
}

/// Inverse of [`perm_rank`].
pub fn perm_unrank(mut rank: usize, p: &mut [u8]) {
    let n = p.len();
    let mut digits = [0usize; 12];
    for i in (0..n).rev() {
        digits[i] = rank % (n - i);
        rank /= n - i;
    }
    let mut free: Vec<u8> = (0..n as u8).collect();
    for i in 0..n {
        p[i] = free.remove(digits[i]);
    }
}

pub fn corners(c: &CubieCube) -> usize {
    perm_rank(&c.cp)
}

pub fn set_corners(c: &mut CubieCube, idx: usize) {
    perm_unrank(idx, &mut c.cp);
}

/// The permutation of the eight U and D edges; valid when the slice edges
/// are in the slice (phase 2).
pub fn ud_edges(c: &CubieCube) -> usize {
    perm_rank(&c.ep[..8])
}

pub fn set_ud_edges(c: &mut CubieCube, idx: usize) {
    perm_unrank(idx, &mut c.ep[..8]);
    for i in 8..N_EDGE {
        c.ep[i] = i as u8;
    }
}

/// Where the four edges `first..first+4` are and in which order:
/// `24 * combination + permutation`, 0 when they fill positions 8..12 in order.
pub fn edge4(c: &CubieCube, first: u8) -> usize {
    let mut comb = 0;
    let mut found = 0;
    let mut order = [0u8; 4];
    for pos in (0..N_EDGE).rev() {
        let e = c.ep[pos];
        if e >= first && e < first + 4 {
            comb += binomial(N_EDGE - 1 - pos, found + 1);
            order[3 - found] = e - first;
            found += 1;
        }
    }
    N_PERM_4 * comb + perm_rank(&order)
}

/// Place the edges `first..first+4` as coordinate `idx` says; the other
/// positions get the remaining edges in increasing order.
pub fn set_edge4(c: &mut CubieCube, first: u8, idx: usize) {
    let mut order = [0u8; 4];
    perm_unrank(idx % N_PERM_4, &mut order);
    let mut comb = idx / N_PERM_4;
    let mut placed = [false; N_EDGE];
    let mut found = 4;
    for (pos, (ep, placed)) in c.ep.iter_mut().zip(&mut placed).enumerate() {
        let rest = binomial(N_EDGE - 1 - pos, found);
        if found > 0 && comb >= rest {
            comb -= rest;
            found -= 1;
            *ep = first + order[3 - found];
            *placed = true;
        }
    }
    let mut others = (0..N_EDGE as u8).filter(|&e| e < first || e >= first + 4);
    for (ep, &placed) in c.ep.iter_mut().zip(&placed) {
        if !placed {
            *ep = others.next().unwrap();
        }
    }
}

/// Slice coordinate including the order of the slice edges (`slice_sorted`).
pub fn slice_sorted(c: &CubieCube) -> usize {
    edge4(c, SLICE_EDGES)
}

pub fn set_slice_sorted(c: &mut CubieCube, idx: usize) {
    set_edge4(c, SLICE_EDGES, idx)
}

/// Positions (0..12) of the four edges `first..first+4` under coordinate `idx`.
pub fn edge4_positions(first: u8, idx: usize) -> [u8; 4] {
    let mut c = CubieCube::SOLVED;
    set_edge4(&mut c, first, idx);
    let mut pos = [0u8; 4];
    for (p, &e) in c.ep.iter().enumerate() {
        if e >= first && e < first + 4 {
            pos[(e - first) as usize] = p as u8;
        }
    }
    pos
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::moves::MoveSeq;

    #[test]
    fn solved_is_zero() {
        let c = CubieCube::SOLVED;
        assert_eq!((twist(&c), flip(&c), slice_sorted(&c), corners(&c), ud_edges(&c)), (0, 0, 0, 0, 0));
    }

    #[test]
    fn orientation_round_trip() {
        let mut c = CubieCube::SOLVED;
        for t in 0..N_TWIST {
            set_twist(&mut c, t);
            assert_eq!(twist(&c), t);
            assert_eq!(c.co.iter().map(|&x| x as usize).sum::<usize>() % 3, 0);
        }
        for f in 0..N_FLIP {
            set_flip(&mut c, f);
            assert_eq!(flip(&c), f);
        }
    }

    #[test]
    fn permutation_round_trip() {
        let mut p = [0u8; 8];
        for r in (0..N_CORNERS).step_by(7) {
            perm_unrank(r, &mut p);
            assert_eq!(perm_rank(&p), r);
        }
    }

    #[test]
    fn edge4_round_trip_for_every_value() {
        for first in [SLICE_EDGES, U_EDGES, D_EDGES] {
            let mut c = CubieCube::SOLVED;
            for idx in 0..N_EDGE4 {
                set_edge4(&mut c, first, idx);
                assert_eq!(edge4(&c, first), idx);
                let pos = edge4_positions(first, idx);
                for (k, &p) in pos.iter().enumerate() {
                    assert_eq!(c.ep[p as usize], first + k as u8);
                }
            }
        }
    }

    #[test]
    fn slice_is_in_place_in_phase2() {
        let c = CubieCube::from_moves(&MoveSeq::parse("U R2 D' F2 L2 B2 U2").unwrap());
        assert!(slice_sorted(&c) < N_PERM_4);
        assert_eq!(twist(&c), 0);
        assert_eq!(flip(&c), 0);
    }
}
