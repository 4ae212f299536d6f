//! The facelet level: Kociemba's 54-character sticker string.
//!
//! Order: the nine stickers of U, then R, F, D, L, B, each face read row by
//! row as seen from outside with the net
//!
//! ```text
//!              U1 U2 U3
//!              U4 U5 U6
//!              U7 U8 U9
//!    L1 L2 L3  F1 F2 F3  R1 R2 R3  B1 B2 B3
//!    L4 L5 L6  F4 F5 F6  R4 R5 R6  B4 B5 B6
//!    L7 L8 L9  F7 F8 F9  R7 R8 R9  B7 B8 B9
//!              D1 D2 D3
//!              D4 D5 D6
//!              D7 D8 D9
//! ```
//!
//! Colours may be any six characters: the colour of each centre names its
//! face, so a cube held in any orientation (or painted in any scheme) is read
//! as it is held, and solutions name the faces as held.

use crate::cubie::{CubieCube, CORNER_NAMES, EDGE_NAMES, N_CORNER, N_EDGE};
use crate::error::CubeError;
use crate::moves::FACE_NAMES;
use std::fmt::{self, Write};

pub const N_FACELET: usize = 54;
/// Index of the centre sticker of each face.
pub const CENTRES: [usize; 6] = [4, 13, 22, 31, 40, 49];

/// Facelet indices of each corner position, starting with its U or D sticker
/// and going clockwise.
pub const CORNER_FACELETS: [[usize; 3]; N_CORNER] = [
    [8, 9, 20],   // URF: U9 R1 F3
    [6, 18, 38],  // UFL: U7 F1 L3
    [0, 36, 47],  // ULB: U1 L1 B3
    [2, 45, 11],  // UBR: U3 B1 R3
    [29, 26, 15], // DFR: D3 F9 R7
    [27, 44, 24], // DLF: D1 L9 F7
    [33, 53, 42], // DBL: D7 B9 L7
    [35, 17, 51], // DRB: D9 R9 B7
];

/// Facelet indices of each edge position; the first is the reference sticker.
pub const EDGE_FACELETS: [[usize; 2]; N_EDGE] = [
    [5, 10],  // UR
    [7, 19],  // UF
    [3, 37],  // UL
    [1, 46],  // UB
    [32, 16], // DR
    [28, 25], // DF
    [30, 43], // DL
    [34, 52], // DB
    [23, 12], // FR
    [21, 41], // FL
    [50, 39], // BL
    [48, 14], // BR
];

/// Faces (URFDLB indices) of each corner cubie, in the order of CORNER_FACELETS.
pub const CORNER_COLOURS: [[u8; 3]; N_CORNER] =
    [[0, 1, 2], [0, 2, 4], [0, 4, 5], [0, 5, 1], [3, 2, 1], [3, 4, 2], [3, 5, 4], [3, 1, 5]];
/// Faces of each edge cubie, in the order of EDGE_FACELETS.
pub const EDGE_COLOURS: [[u8; 2]; N_EDGE] =
    [[0, 1], [0, 2], [0, 4], [0, 5], [3, 1], [3, 2], [3, 4], [3, 5], [2, 1], [2, 4], [5, 4], [5, 1]];

/// Name of a sticker position, e.g. `R7`.
pub fn facelet_name(index: usize) -> String {
    format!("{}{}", FACE_NAMES[index / 9], index % 9 + 1)
}

/// A facelet string read into faces, with the colour letter of every face
/// (so that output can be written back in the user's colours).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Facelets {
    pub faces: [u8; N_FACELET],
    pub colours: [char; 6],
}

impl Facelets {
    /// Read a 54-character string; every character is a colour, each
    /// centre names its face.
    pub fn parse(text: &str) -> Result<Facelets, CubeError> {
        let chars: Vec<char> = text.trim().chars().collect();
        if chars.len() != N_FACELET {
            return Err(CubeError::FaceletLength { found: chars.len() });
        }
        let colours: [char; 6] = std::array::from_fn(|f| chars[CENTRES[f]]);
        for f in 0..6 {
            let same: Vec<char> = (0..6).filter(|&g| colours[g] == colours[f]).map(|g| FACE_NAMES[g]).collect();
            if same.len() > 1 {
                return Err(CubeError::RepeatedCentre { colour: colours[f], faces: same });
            }
        }
        let mut faces = [0u8; N_FACELET];
        for (i, &c) in chars.iter().enumerate() {
            match colours.iter().position(|&k| k == c) {
                Some(f) => faces[i] = f as u8,
                None => return Err(CubeError::UnknownColour { colour: c, position: facelet_name(i) }),
            }
        }
        for (f, &colour) in colours.iter().enumerate() {
            let count = faces.iter().filter(|&&x| x as usize == f).count();
            if count != 9 {
                return Err(CubeError::ColourCount { colour, count });
            }
        }
        Ok(Facelets { faces, colours })
    }

    /// The cubie cube these stickers show, checked against every law.
    pub fn to_cubie(&self) -> Result<CubieCube, CubeError> {
        let mut cube = CubieCube::SOLVED;
        for pos in 0..N_CORNER {
            let (piece, ori) = self.read_corner(pos)?;
            cube.cp[pos] = piece;
            cube.co[pos] = ori;
        }
        for pos in 0..N_EDGE {
            let (piece, ori) = self.read_edge(pos)?;
            cube.ep[pos] = piece;
            cube.eo[pos] = ori;
        }
        check_unique(&cube.cp, &CORNER_NAMES)?;
        check_unique(&cube.ep, &EDGE_NAMES)?;
        cube.verify()?;
        Ok(cube)
    }

    fn read_corner(&self, pos: usize) -> Result<(u8, u8), CubeError> {
        let f = CORNER_FACELETS[pos].map(|i| self.faces[i]);
        let invalid = || CubeError::InvalidCorner {
            position: CORNER_NAMES[pos].to_string(),
            colours: f.iter().map(|&x| self.colours[x as usize]).collect(),
        };
        let ori = f.iter().position(|&x| x == 0 || x == 3).ok_or_else(invalid)?;
        let (c1, c2) = (f[(ori + 1) % 3], f[(ori + 2) % 3]);
        let piece =
            CORNER_COLOURS.iter().position(|cc| cc[0] == f[ori] && cc[1] == c1 && cc[2] == c2).ok_or_else(invalid)?;
        Ok((piece as u8, ori as u8))
    }

    fn read_edge(&self, pos: usize) -> Result<(u8, u8), CubeError> {
        let f = EDGE_FACELETS[pos].map(|i| self.faces[i]);
        for (piece, ec) in EDGE_COLOURS.iter().enumerate() {
            if f == *ec {
                return Ok((piece as u8, 0));
            }
            if f[0] == ec[1] && f[1] == ec[0] {
                return Ok((piece as u8, 1));
            }
        }
        Err(CubeError::InvalidEdge {
            position: EDGE_NAMES[pos].to_string(),
            colours: f.iter().map(|&x| self.colours[x as usize]).collect(),
        })
    }

    /// Stickers of a cubie cube, in the given face colours.
    pub fn from_cubie(cube: &CubieCube, colours: [char; 6]) -> Facelets {
        let mut faces = [0u8; N_FACELET];
        for f in 0..6 {
            faces[CENTRES[f]] = f as u8;
        }
        for pos in 0..N_CORNER {
            let piece = cube.cp[pos] as usize;
            let ori = cube.co[pos] as usize % 3;
            for k in 0..3 {
                faces[CORNER_FACELETS[pos][(k + ori) % 3]] = CORNER_COLOURS[piece][k];
            }
        }
        for pos in 0..N_EDGE {
            let piece = cube.ep[pos] as usize;
            let ori = cube.eo[pos] as usize;
            for k in 0..2 {
                faces[EDGE_FACELETS[pos][(k + ori) % 2]] = EDGE_COLOURS[piece][k];
            }
        }
        Facelets { faces, colours }
    }
}

/// The 54 stickers in the user's colours, in the order `parse` reads them.
impl fmt::Display for Facelets {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.faces.iter().try_for_each(|&face| f.write_char(self.colours[face as usize]))
    }
}

/// Standard colours: each face's letter.
pub const STANDARD_COLOURS: [char; 6] = FACE_NAMES;

fn check_unique(p: &[u8], names: &[&str]) -> Result<(), CubeError> {
    for piece in 0..p.len() as u8 {
        let positions: Vec<String> =
            p.iter().enumerate().filter(|(_, &x)| x == piece).map(|(i, _)| names[i].to_string()).collect();
        if positions.len() > 1 {
            return Err(CubeError::DuplicatePiece { piece: names[piece as usize].to_string(), positions });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::moves::MoveSeq;

    const SOLVED: &str = "UUUUUUUUURRRRRRRRRFFFFFFFFFDDDDDDDDDLLLLLLLLLBBBBBBBBB";

    #[test]
    fn solved_round_trip() {
        let f = Facelets::parse(SOLVED).unwrap();
        assert!(f.to_cubie().unwrap().is_solved());
        assert_eq!(Facelets::from_cubie(&CubieCube::SOLVED, STANDARD_COLOURS).to_string(), SOLVED);
    }

    #[test]
    fn known_move_stickers() {
        // After R: the F face's right column shows D, the U face's right column shows F.
        let c = CubieCube::from_moves(&MoveSeq::parse("R").unwrap());
        let s = Facelets::from_cubie(&c, STANDARD_COLOURS).to_string();
        assert_eq!(s, "UUFUUFUUFRRRRRRRRRFFDFFDFFDDDBDDBDDBLLLLLLLLLUBBUBBUBB");
    }

    #[test]
    fn round_trip_of_scrambles() {
        let c = CubieCube::from_moves(&MoveSeq::parse("R U F' L2 D B' R2 U' F D2 L").unwrap());
        let s = Facelets::from_cubie(&c, STANDARD_COLOURS).to_string();
        assert_eq!(Facelets::parse(&s).unwrap().to_cubie().unwrap(), c);
    }

    #[test]
    fn any_colour_letters() {
        let s: String = SOLVED
            .chars()
            .map(|c| match c {
                'U' => 'w',
                'R' => 'r',
                'F' => 'g',
                'D' => 'y',
                'L' => 'o',
                _ => 'b',
            })
            .collect();
        assert!(Facelets::parse(&s).unwrap().to_cubie().unwrap().is_solved());
    }

    #[test]
    fn specific_errors() {
        assert_eq!(Facelets::parse("UUU"), Err(CubeError::FaceletLength { found: 3 }));
        let mut s: Vec<char> = SOLVED.chars().collect();
        s[13] = 'U';
        assert!(matches!(Facelets::parse(&s.iter().collect::<String>()), Err(CubeError::RepeatedCentre { .. })));
        let mut s: Vec<char> = SOLVED.chars().collect();
        s[0] = 'X';
        assert!(matches!(
            Facelets::parse(&s.iter().collect::<String>()),
            Err(CubeError::UnknownColour { colour: 'X', .. })
        ));
        let mut s: Vec<char> = SOLVED.chars().collect();
        s[0] = 'R';
        assert!(matches!(Facelets::parse(&s.iter().collect::<String>()), Err(CubeError::ColourCount { .. })));
    }
}
