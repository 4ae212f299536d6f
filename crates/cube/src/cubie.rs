//! The cubie level: where each of the 8 corners and 12 edges is, and how it
//! is turned.
//!
//! Convention (Kociemba's "is replaced by"): `cp[i]` is the corner that sits
//! at position `i`, `co[i]` its orientation (0..3; 3..6 for mirrored cubes,
//! which only symmetries produce). `a.multiply(b)` is the cube obtained by
//! applying `a` and then `b`.

use crate::error::CubeError;
use crate::moves::{Move, MoveSeq, N_MOVE};

pub const N_CORNER: usize = 8;
pub const N_EDGE: usize = 12;

/// Corner positions and cubies.
pub const CORNER_NAMES: [&str; N_CORNER] = ["URF", "UFL", "ULB", "UBR", "DFR", "DLF", "DBL", "DRB"];
/// Edge positions and cubies; FR, FL, BL, BR form the UD slice.
pub const EDGE_NAMES: [&str; N_EDGE] = ["UR", "UF", "UL", "UB", "DR", "DF", "DL", "DB", "FR", "FL", "BL", "BR"];

pub mod corner {
    pub const URF: u8 = 0;
    pub const UFL: u8 = 1;
    pub const ULB: u8 = 2;
    pub const UBR: u8 = 3;
    pub const DFR: u8 = 4;
    pub const DLF: u8 = 5;
    pub const DBL: u8 = 6;
    pub const DRB: u8 = 7;
}

pub mod edge {
    pub const UR: u8 = 0;
    pub const UF: u8 = 1;
    pub const UL: u8 = 2;
    pub const UB: u8 = 3;
    pub const DR: u8 = 4;
    pub const DF: u8 = 5;
    pub const DL: u8 = 6;
    pub const DB: u8 = 7;
    pub const FR: u8 = 8;
    pub const FL: u8 = 9;
    pub const BL: u8 = 10;
    pub const BR: u8 = 11;
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CubieCube {
    pub cp: [u8; N_CORNER],
    pub co: [u8; N_CORNER],
    pub ep: [u8; N_EDGE],
    pub eo: [u8; N_EDGE],
}

impl Default for CubieCube {
    fn default() -> Self {
        CubieCube::SOLVED
    }
}

use corner::*;
use edge::*;

/// The six clockwise quarter turns, URFDLB.
pub const BASIC_MOVES: [CubieCube; 6] = [
    CubieCube {
        cp: [UBR, URF, UFL, ULB, DFR, DLF, DBL, DRB],
        co: [0; 8],
        ep: [UB, UR, UF, UL, DR, DF, DL, DB, FR, FL, BL, BR],
        eo: [0; 12],
    },
    CubieCube {
        cp: [DFR, UFL, ULB, URF, DRB, DLF, DBL, UBR],
        co: [2, 0, 0, 1, 1, 0, 0, 2],
        ep: [FR, UF, UL, UB, BR, DF, DL, DB, DR, FL, BL, UR],
        eo: [0; 12],
    },
    CubieCube {
        cp: [UFL, DLF, ULB, UBR, URF, DFR, DBL, DRB],
        co: [1, 2, 0, 0, 2, 1, 0, 0],
        ep: [UR, FL, UL, UB, DR, FR, DL, DB, UF, DF, BL, BR],
        eo: [0, 1, 0, 0, 0, 1, 0, 0, 1, 1, 0, 0],
    },
    CubieCube {
        cp: [URF, UFL, ULB, UBR, DLF, DBL, DRB, DFR],
        co: [0; 8],
        ep: [UR, UF, UL, UB, DF, DL, DB, DR, FR, FL, BL, BR],
        eo: [0; 12],
    },
    CubieCube {
        cp: [URF, ULB, DBL, UBR, DFR, UFL, DLF, DRB],
        co: [0, 1, 2, 0, 0, 2, 1, 0],
        ep: [UR, UF, BL, UB, DR, DF, FL, DB, FR, UL, DL, BR],
        eo: [0; 12],
    },
    CubieCube {
        cp: [URF, UFL, UBR, DRB, DFR, DLF, ULB, DBL],
        co: [0, 0, 1, 2, 0, 0, 2, 1],
        ep: [UR, UF, UL, BR, DR, DF, DL, BL, FR, FL, UB, DB],
        eo: [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 1, 1],
    },
];

impl CubieCube {
    pub const SOLVED: CubieCube =
        CubieCube { cp: [0, 1, 2, 3, 4, 5, 6, 7], co: [0; 8], ep: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11], eo: [0; 12] };

    /// Build from arrays, checking ranges, permutations, orientation sums and parity.
    pub fn from_arrays(cp: [u8; 8], co: [u8; 8], ep: [u8; 12], eo: [u8; 12]) -> Result<CubieCube, CubeError> {
        check_permutation(&cp, "corner permutation", &CORNER_NAMES)?;
        check_permutation(&ep, "edge permutation", &EDGE_NAMES)?;
        if let Some(i) = co.iter().position(|&o| o > 2) {
            return Err(CubeError::CubieArray {
                reason: format!("corner orientation {} at position {} is not 0, 1 or 2", co[i], CORNER_NAMES[i]),
            });
        }
        if let Some(i) = eo.iter().position(|&o| o > 1) {
            return Err(CubeError::CubieArray {
                reason: format!("edge orientation {} at position {} is not 0 or 1", eo[i], EDGE_NAMES[i]),
            });
        }
        let cube = CubieCube { cp, co, ep, eo };
        cube.verify()?;
        Ok(cube)
    }

    /// Check the three laws of the cube group: twist, flip and parity.
    pub fn verify(&self) -> Result<(), CubeError> {
        let twist: u32 = self.co.iter().map(|&o| o as u32).sum();
        if !twist.is_multiple_of(3) {
            return Err(CubeError::TwistedCorner { twist: (twist % 3) as u8 });
        }
        let flip: u32 = self.eo.iter().map(|&o| o as u32).sum();
        if !flip.is_multiple_of(2) {
            return Err(CubeError::FlippedEdge);
        }
        if self.corner_parity() != self.edge_parity() {
            return Err(CubeError::Parity);
        }
        Ok(())
    }

    pub fn corner_parity(&self) -> bool {
        permutation_parity(&self.cp)
    }
    pub fn edge_parity(&self) -> bool {
        permutation_parity(&self.ep)
    }

    pub fn is_solved(&self) -> bool {
        *self == CubieCube::SOLVED
    }

    /// The cube after applying `self` and then `b` (corners only).
    pub fn corner_multiply(&mut self, b: &CubieCube) {
        let a = *self;
        for i in 0..N_CORNER {
            let ori_a = a.co[b.cp[i] as usize];
            let ori_b = b.co[i];
            self.cp[i] = a.cp[b.cp[i] as usize];
            self.co[i] = compose_corner_orientation(ori_a, ori_b);
        }
    }

    /// The cube after applying `self` and then `b` (edges only).
    pub fn edge_multiply(&mut self, b: &CubieCube) {
        let a = *self;
        for i in 0..N_EDGE {
            self.ep[i] = a.ep[b.ep[i] as usize];
            self.eo[i] = (a.eo[b.ep[i] as usize] + b.eo[i]) & 1;
        }
    }

    /// The cube after applying `self` and then `b`.
    pub fn multiply(&mut self, b: &CubieCube) {
        self.corner_multiply(b);
        self.edge_multiply(b);
    }

    pub fn then(mut self, b: &CubieCube) -> CubieCube {
        self.multiply(b);
        self
    }

    /// The cube `x` with `self * x` = solved.
    pub fn inverse(&self) -> CubieCube {
        let mut inv = CubieCube::SOLVED;
        for i in 0..N_EDGE {
            inv.ep[self.ep[i] as usize] = i as u8;
        }
        for i in 0..N_EDGE {
            inv.eo[i] = self.eo[inv.ep[i] as usize];
        }
        for i in 0..N_CORNER {
            inv.cp[self.cp[i] as usize] = i as u8;
        }
        for i in 0..N_CORNER {
            let ori = self.co[inv.cp[i] as usize];
            inv.co[i] = if ori >= 3 { ori } else { (3 - ori) % 3 };
        }
        inv
    }

    pub fn apply_move(&mut self, m: Move) {
        self.multiply(&move_cube(m));
    }

    pub fn apply(&mut self, seq: &MoveSeq) {
        for &m in &seq.0 {
            self.apply_move(m);
        }
    }

    /// The cube reached from solved by `seq`.
    pub fn from_moves(seq: &MoveSeq) -> CubieCube {
        let mut c = CubieCube::SOLVED;
        c.apply(seq);
        c
    }
}

/// Orientation of a composed corner, including mirrored (>= 3) orientations.
fn compose_corner_orientation(ori_a: u8, ori_b: u8) -> u8 {
    match (ori_a < 3, ori_b < 3) {
        (true, true) => (ori_a + ori_b) % 3,
        (true, false) => (ori_a + ori_b) % 3 + 3,
        (false, true) => (ori_a + 3 - ori_b) % 3 + 3,
        (false, false) => (ori_a + 3 - ori_b) % 3,
    }
}

fn check_permutation(p: &[u8], what: &str, names: &[&str]) -> Result<(), CubeError> {
    let mut seen = vec![false; p.len()];
    for (i, &x) in p.iter().enumerate() {
        if x as usize >= p.len() {
            return Err(CubeError::CubieArray {
                reason: format!("{what}: value {x} at position {} is out of range 0..{}", names[i], p.len()),
            });
        }
        if seen[x as usize] {
            return Err(CubeError::DuplicatePiece {
                piece: names[x as usize].to_string(),
                positions: p.iter().enumerate().filter(|(_, &y)| y == x).map(|(j, _)| names[j].to_string()).collect(),
            });
        }
        seen[x as usize] = true;
    }
    Ok(())
}

/// True for odd permutations.
pub fn permutation_parity(p: &[u8]) -> bool {
    let mut odd = false;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if p[j] < p[i] {
                odd = !odd;
            }
        }
    }
    odd
}

/// The cubie cube of one face turn.
pub fn move_cube(m: Move) -> CubieCube {
    MOVE_CUBES[m.index()]
}

static MOVE_CUBES: [CubieCube; N_MOVE] = {
    let mut all = [CubieCube::SOLVED; N_MOVE];
    let mut face = 0;
    while face < 6 {
        let mut power = 0;
        let mut acc = CubieCube::SOLVED;
        while power < 3 {
            acc = const_multiply(&acc, &BASIC_MOVES[face]);
            all[3 * face + power] = acc;
            power += 1;
        }
        face += 1;
    }
    all
};

/// `multiply` for regular (unmirrored) cubes, usable in constants.
const fn const_multiply(a: &CubieCube, b: &CubieCube) -> CubieCube {
    let mut c = CubieCube::SOLVED;
    let mut i = 0;
    while i < N_CORNER {
        c.cp[i] = a.cp[b.cp[i] as usize];
        c.co[i] = (a.co[b.cp[i] as usize] + b.co[i]) % 3;
        i += 1;
    }
    let mut i = 0;
    while i < N_EDGE {
        c.ep[i] = a.ep[b.ep[i] as usize];
        c.eo[i] = (a.eo[b.ep[i] as usize] + b.eo[i]) % 2;
        i += 1;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_face_turn_has_order_four() {
        for face in 0..6 {
            let m = move_cube(Move::new(face, 1));
            let mut c = CubieCube::SOLVED;
            for k in 1..=4 {
                c.multiply(&m);
                assert_eq!(c.is_solved(), k == 4);
            }
            c.verify().unwrap();
        }
    }

    #[test]
    fn sexy_move_has_order_six() {
        let seq = MoveSeq::parse("R U R' U'").unwrap();
        let mut c = CubieCube::SOLVED;
        for k in 1..=6 {
            c.apply(&seq);
            assert_eq!(c.is_solved(), k == 6);
        }
    }

    #[test]
    fn inverse_undoes() {
        let c = CubieCube::from_moves(&MoveSeq::parse("R U F' L2 D B' R2").unwrap());
        assert!(c.then(&c.inverse()).is_solved());
        assert!(c.inverse().then(&c).is_solved());
        assert_eq!(c.inverse(), CubieCube::from_moves(&MoveSeq::parse("R U F' L2 D B' R2").unwrap().inverse()));
    }

    #[test]
    fn from_arrays_rejects_each_law() {
        let s = CubieCube::SOLVED;
        let mut co = s.co;
        co[0] = 1;
        assert_eq!(CubieCube::from_arrays(s.cp, co, s.ep, s.eo), Err(CubeError::TwistedCorner { twist: 1 }));
        let mut eo = s.eo;
        eo[3] = 1;
        assert_eq!(CubieCube::from_arrays(s.cp, s.co, s.ep, eo), Err(CubeError::FlippedEdge));
        let mut ep = s.ep;
        ep.swap(0, 1);
        assert_eq!(CubieCube::from_arrays(s.cp, s.co, ep, s.eo), Err(CubeError::Parity));
        let mut cp = s.cp;
        cp[1] = 0;
        assert!(matches!(CubieCube::from_arrays(cp, s.co, s.ep, s.eo), Err(CubeError::DuplicatePiece { .. })));
    }
}
