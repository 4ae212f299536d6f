//! The 48 symmetries of the cube as cubie cubes.
//!
//! Index `16 * urf3 + 8 * f2 + 2 * u4 + lr2`: the first 16 (D4h) keep the
//! UD axis and are used to reduce phase-1 and phase-2 coordinates; `URF3`
//! (index 16) turns the cube about the URF–DBL diagonal and maps the UD axis
//! to the RL axis and the RL axis to the FB axis.

use crate::cubie::{corner::*, edge::*, CubieCube};
use crate::moves::{Move, N_MOVE};
use std::sync::OnceLock;

pub const N_SYM: usize = 48;
pub const N_SYM_D4H: usize = 16;
/// Rotation by 120 degrees about the URF-DBL diagonal.
pub const SYM_URF3: usize = 16;

const S_URF3: CubieCube = CubieCube {
    cp: [URF, DFR, DLF, UFL, UBR, DRB, DBL, ULB],
    co: [1, 2, 1, 2, 2, 1, 2, 1],
    ep: [UF, FR, DF, FL, UB, BR, DB, BL, UR, DR, DL, UL],
    eo: [1, 0, 1, 0, 1, 0, 1, 0, 1, 1, 1, 1],
};
const S_F2: CubieCube = CubieCube {
    cp: [DLF, DFR, DRB, DBL, UFL, URF, UBR, ULB],
    co: [0; 8],
    ep: [DL, DF, DR, DB, UL, UF, UR, UB, FL, FR, BR, BL],
    eo: [0; 12],
};
const S_U4: CubieCube = CubieCube {
    cp: [UBR, URF, UFL, ULB, DRB, DFR, DLF, DBL],
    co: [0; 8],
    ep: [UB, UR, UF, UL, DB, DR, DF, DL, BR, FR, FL, BL],
    eo: [0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1],
};
const S_LR2: CubieCube = CubieCube {
    cp: [UFL, URF, UBR, ULB, DLF, DFR, DRB, DBL],
    co: [3; 8],
    ep: [UL, UF, UR, UB, DL, DF, DR, DB, FL, FR, BR, BL],
    eo: [0; 12],
};

/// Symmetry cubes, inverses and the conjugation of moves.
pub struct Symmetries {
    pub cubes: [CubieCube; N_SYM],
    /// `inverse[s]` is the index of the inverse of symmetry `s`.
    pub inverse: [usize; N_SYM],
    /// `conj_move[s][m]` is the move `s * m * s^-1`.
    pub conj_move: [[Move; N_MOVE]; N_SYM],
}

pub fn symmetries() -> &'static Symmetries {
    static SYMS: OnceLock<Symmetries> = OnceLock::new();
    SYMS.get_or_init(build)
}

fn build() -> Symmetries {
    let mut cubes = [CubieCube::SOLVED; N_SYM];
    let mut c = CubieCube::SOLVED;
    let mut idx = 0;
    for _urf3 in 0..3 {
        for _f2 in 0..2 {
            for _u4 in 0..4 {
                for _lr2 in 0..2 {
                    cubes[idx] = c;
                    idx += 1;
                    c.multiply(&S_LR2);
                }
                c.multiply(&S_U4);
            }
            c.multiply(&S_F2);
        }
        c.multiply(&S_URF3);
    }
    let mut inverse = [0; N_SYM];
    for s in 0..N_SYM {
        inverse[s] = (0..N_SYM).find(|&t| cubes[s].then(&cubes[t]).is_solved()).expect("symmetry group is closed");
    }
    let mut conj_move = [[Move::from_index(0); N_MOVE]; N_SYM];
    for s in 0..N_SYM {
        for m in Move::all() {
            let target = cubes[s].then(&crate::cubie::move_cube(m)).then(&cubes[inverse[s]]);
            conj_move[s][m.index()] = Move::all()
                .find(|&n| crate::cubie::move_cube(n) == target)
                .expect("a symmetry maps face turns to face turns");
        }
    }
    Symmetries { cubes, inverse, conj_move }
}

impl Symmetries {
    /// `s * c * s^-1`.
    pub fn conjugate(&self, c: &CubieCube, s: usize) -> CubieCube {
        self.cubes[s].then(c).then(&self.cubes[self.inverse[s]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forty_eight_distinct_symmetries() {
        let syms = symmetries();
        for a in 0..N_SYM {
            for b in 0..a {
                assert_ne!(syms.cubes[a], syms.cubes[b]);
            }
        }
        assert!(syms.cubes[0].is_solved());
    }

    #[test]
    fn d4h_keeps_the_ud_axis() {
        let syms = symmetries();
        for s in 0..N_SYM {
            let u = syms.conj_move[s][0].face();
            let keeps = u == 0 || u == 3;
            assert_eq!(keeps, s < N_SYM_D4H, "symmetry {s}");
        }
    }

    #[test]
    fn urf3_cycles_the_axes() {
        let syms = symmetries();
        let mut c = CubieCube::SOLVED;
        for _ in 0..3 {
            c.multiply(&syms.cubes[SYM_URF3]);
        }
        assert!(c.is_solved());
        let mut axes: Vec<usize> = [0, 1, 2].iter().map(|&f| syms.conj_move[SYM_URF3][3 * f].face() % 3).collect();
        assert_ne!(axes[0], 0, "U must leave the UD axis");
        axes.sort();
        assert_eq!(axes, vec![0, 1, 2]);
    }
}
