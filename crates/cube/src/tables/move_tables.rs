//! How each face turn changes each coordinate: `table[18 * coord + move]`.

use crate::coord::*;
use crate::cubie::{CubieCube, BASIC_MOVES};
use crate::moves::N_MOVE;

/// The ten moves that keep the phase-2 subgroup <U, D, R2, F2, L2, B2>.
pub const PHASE2_MOVES: [usize; 10] = [0, 1, 2, 4, 7, 9, 10, 11, 13, 16];

pub fn is_phase2_move(m: usize) -> bool {
    PHASE2_MOVES.contains(&m)
}

pub struct MoveTables {
    pub twist: Vec<u16>,
    pub flip: Vec<u16>,
    pub slice_sorted: Vec<u16>,
    pub u_edges: Vec<u16>,
    pub d_edges: Vec<u16>,
    pub corners: Vec<u16>,
    /// Valid for phase-2 moves only (others leave the subgroup).
    pub ud_edges: Vec<u16>,
    /// `ud_merge[24 * u_edges + d_edges % 24]`: the phase-2 U/D-edge
    /// coordinate of a cube in H, from its U- and D-edge coordinates (in H
    /// the D edges fill the U/D places the U edges leave, so only their
    /// order is needed). Valid where the U edges are on U/D places.
    pub ud_merge: Vec<u16>,
}

/// The merge table of `MoveTables::ud_merge`.
fn ud_merge_table() -> Vec<u16> {
    let mut table = vec![0u16; N_EDGE4 * N_PERM_4];
    for u in 0..N_EDGE4 {
        let u_places = edge4_positions(U_EDGES, u);
        if u_places.iter().any(|&p| p >= 8) {
            continue;
        }
        let d_places: Vec<usize> = (0..8).filter(|p| !u_places.contains(&(*p as u8))).collect();
        for d_order in 0..N_PERM_4 {
            let mut order = [0u8; 4];
            perm_unrank(d_order, &mut order);
            let mut ep = [0u8; 8];
            for (k, &p) in u_places.iter().enumerate() {
                ep[p as usize] = U_EDGES + k as u8;
            }
            // The edge coordinates list the group's edges by increasing place.
            for (k, &p) in d_places.iter().enumerate() {
                ep[p] = D_EDGES + order[k];
            }
            table[N_PERM_4 * u + d_order] = perm_rank(&ep) as u16;
        }
    }
    table
}

/// Which cubies a coordinate reads: only those are turned (the tables are
/// built on every load, and turning both halves took twice as long).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Cubies {
    Corners,
    Edges,
}

/// Tabulate a coordinate: `set` puts a value on a cube, `get` reads it back.
fn tabulate(
    n: usize,
    only_phase2: bool,
    cubies: Cubies,
    set: impl Fn(&mut CubieCube, usize),
    get: impl Fn(&CubieCube) -> usize,
) -> Vec<u16> {
    let mut table = vec![0u16; n * N_MOVE];
    for value in 0..n {
        let mut c = CubieCube::SOLVED;
        set(&mut c, value);
        for (face, basic) in BASIC_MOVES.iter().enumerate() {
            let mut turned = c;
            for power in 0..3 {
                match cubies {
                    Cubies::Corners => turned.corner_multiply(basic),
                    Cubies::Edges => turned.edge_multiply(basic),
                }
                let m = 3 * face + power;
                if !only_phase2 || is_phase2_move(m) {
                    table[N_MOVE * value + m] = get(&turned) as u16;
                }
            }
        }
    }
    table
}

impl MoveTables {
    pub fn build() -> MoveTables {
        MoveTables {
            twist: tabulate(N_TWIST, false, Cubies::Corners, set_twist, twist),
            flip: tabulate(N_FLIP, false, Cubies::Edges, set_flip, flip),
            slice_sorted: tabulate(N_EDGE4, false, Cubies::Edges, set_slice_sorted, slice_sorted),
            u_edges: tabulate(N_EDGE4, false, Cubies::Edges, |c, v| set_edge4(c, U_EDGES, v), |c| edge4(c, U_EDGES)),
            d_edges: tabulate(N_EDGE4, false, Cubies::Edges, |c, v| set_edge4(c, D_EDGES, v), |c| edge4(c, D_EDGES)),
            corners: tabulate(N_CORNERS, false, Cubies::Corners, set_corners, corners),
            ud_edges: tabulate(N_UD_EDGES, true, Cubies::Edges, set_ud_edges, ud_edges),
            ud_merge: ud_merge_table(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::moves::{Move, MoveSeq};

    #[test]
    fn move_tables_agree_with_cubie_moves() {
        let t = MoveTables::build();
        let seq = MoveSeq::parse("R U2 F' L D B2 R' U F2 D' L2 B").unwrap();
        let mut c = CubieCube::SOLVED;
        let (mut tw, mut fl, mut sl, mut co, mut ue, mut de) = (0, 0, 0, 0, edge4(&c, U_EDGES), edge4(&c, D_EDGES));
        for &m in &seq.0 {
            c.apply_move(m);
            let i = m.index();
            tw = t.twist[18 * tw + i] as usize;
            fl = t.flip[18 * fl + i] as usize;
            sl = t.slice_sorted[18 * sl + i] as usize;
            co = t.corners[18 * co + i] as usize;
            ue = t.u_edges[18 * ue + i] as usize;
            de = t.d_edges[18 * de + i] as usize;
        }
        assert_eq!(
            (tw, fl, sl, co, ue, de),
            (twist(&c), flip(&c), slice_sorted(&c), corners(&c), edge4(&c, U_EDGES), edge4(&c, D_EDGES))
        );
    }

    /// The tables as turning whole cubies made them (before each coordinate
    /// turned only its own half): the pruning tables' files depend on them.
    #[test]
    fn move_tables_are_the_whole_cubie_ones() {
        let m = MoveTables::build();
        let mut h = crc32fast::Hasher::new();
        for v in [&m.twist, &m.flip, &m.slice_sorted, &m.u_edges, &m.d_edges, &m.corners, &m.ud_edges, &m.ud_merge] {
            v.iter().for_each(|x| h.update(&x.to_le_bytes()));
        }
        assert_eq!(h.finalize(), 0xc6bd_ad50);
    }

    #[test]
    fn phase2_moves_keep_the_subgroup() {
        let t = MoveTables::build();
        for &m in &PHASE2_MOVES {
            assert_eq!(t.twist[m], 0);
            assert_eq!(t.flip[m], 0);
            assert!((t.slice_sorted[m] as usize) < N_PERM_4, "{}", Move::from_index(m));
        }
        let mut ud = 0usize;
        let mut c = CubieCube::SOLVED;
        for &m in &[0usize, 4, 10, 7, 2, 13, 16] {
            ud = t.ud_edges[18 * ud + m] as usize;
            c.apply_move(Move::from_index(m));
        }
        assert_eq!(ud, ud_edges(&c));
    }

    #[test]
    fn merging_u_and_d_edges_gives_the_ud_edge_coordinate_in_h() {
        let t = MoveTables::build();
        let mut rng = crate::random::Rng::new(11);
        let mut c = CubieCube::SOLVED;
        for _ in 0..2000 {
            c.apply_move(Move::from_index(PHASE2_MOVES[rng.below(10) as usize]));
            let (u, d) = (edge4(&c, U_EDGES), edge4(&c, D_EDGES));
            assert_eq!(t.ud_merge[N_PERM_4 * u + d % N_PERM_4] as usize, ud_edges(&c));
        }
    }
}
