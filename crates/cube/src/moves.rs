//! Face turns in Singmaster notation (half-turn metric).

use crate::error::CubeError;
use std::fmt;

/// The six faces in Kociemba's URFDLB order.
pub const FACE_NAMES: [char; 6] = ['U', 'R', 'F', 'D', 'L', 'B'];
pub const N_FACE: usize = 6;
pub const N_MOVE: usize = 18;

/// A face turn: `face` in URFDLB order, `power` 1 (clockwise), 2 or 3 (').
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Move(u8);

impl Move {
    /// Move index `3 * face + power - 1`, the index space of every move table.
    pub const fn from_index(index: usize) -> Move {
        assert!(index < N_MOVE);
        Move(index as u8)
    }
    pub const fn new(face: usize, power: usize) -> Move {
        assert!(face < N_FACE && power >= 1 && power <= 3);
        Move((3 * face + power - 1) as u8)
    }
    pub const fn index(self) -> usize {
        self.0 as usize
    }
    pub const fn face(self) -> usize {
        self.0 as usize / 3
    }
    /// 1 = quarter turn clockwise, 2 = half turn, 3 = quarter turn counter-clockwise.
    pub const fn power(self) -> usize {
        self.0 as usize % 3 + 1
    }
    pub const fn inverse(self) -> Move {
        Move::new(self.face(), 4 - self.power())
    }
    /// Length in the quarter-turn metric.
    pub const fn qtm(self) -> usize {
        if self.power() == 2 {
            2
        } else {
            1
        }
    }
    pub fn all() -> impl Iterator<Item = Move> {
        (0..N_MOVE).map(Move::from_index)
    }
}

impl fmt::Display for Move {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let suffix = ["", "2", "'"][self.power() - 1];
        write!(f, "{}{}", FACE_NAMES[self.face()], suffix)
    }
}

/// Whether move index `m` after move index `last` is redundant in a
/// canonical sequence: the same face twice, or opposite faces in the order
/// D-before-U (L-before-R, B-before-F), which commute.
#[inline(always)]
pub fn redundant(last: usize, m: usize) -> bool {
    let (a, b) = (last / 3, m / 3);
    a == b || a == b + 3
}

/// A sequence of face turns.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub struct MoveSeq(pub Vec<Move>);

impl MoveSeq {
    /// Parse Singmaster notation: tokens such as `R`, `U'`, `F2`, separated
    /// by whitespace or commas (or written together, `RU'F2`); whitespace and
    /// commas around them are ignored. `’` and a backtick are read as `'`,
    /// `2'` as `2`; anything else is rejected with the offending token (cut
    /// in the message when long) and its move number.
    pub fn parse(text: &str) -> Result<MoveSeq, CubeError> {
        let chars: Vec<char> = text.chars().collect();
        let mut moves = Vec::new();
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            if c.is_whitespace() || c == ',' {
                i += 1;
                continue;
            }
            let start = i;
            let face = FACE_NAMES.iter().position(|&f| f == c);
            i += 1;
            let mut power = 1;
            if i < chars.len() && chars[i] == '2' {
                power = 2;
                i += 1;
                if i < chars.len() && is_prime(chars[i]) {
                    i += 1;
                }
            } else if i < chars.len() && is_prime(chars[i]) {
                power = 3;
                i += 1;
            }
            let followed_ok =
                i >= chars.len() || chars[i].is_whitespace() || chars[i] == ',' || FACE_NAMES.contains(&chars[i]);
            match face {
                Some(face) if followed_ok => moves.push(Move::new(face, power)),
                _ => {
                    let mut end = i.max(start + 1);
                    while end < chars.len() && !chars[end].is_whitespace() {
                        end += 1;
                    }
                    return Err(CubeError::MoveSyntax {
                        token: chars[start..end].iter().collect(),
                        index: moves.len(),
                    });
                }
            }
        }
        Ok(MoveSeq(moves))
    }

    pub fn len(&self) -> usize {
        self.0.len()
    }
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
    pub fn qtm(&self) -> usize {
        self.0.iter().map(|m| m.qtm()).sum()
    }
    /// The sequence that undoes this one.
    pub fn inverse(&self) -> MoveSeq {
        MoveSeq(self.0.iter().rev().map(|m| m.inverse()).collect())
    }
}

fn is_prime(c: char) -> bool {
    c == '\'' || c == '’' || c == '`'
}

impl fmt::Display for MoveSeq {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.0.iter().map(|m| m.to_string()).collect();
        write!(f, "{}", parts.join(" "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints_all_moves() {
        let text = "U U2 U' R R2 R' F F2 F' D D2 D' L L2 L' B B2 B'";
        let seq = MoveSeq::parse(text).unwrap();
        assert_eq!(seq.len(), 18);
        for (i, m) in seq.0.iter().enumerate() {
            assert_eq!(m.index(), i);
        }
        assert_eq!(seq.to_string(), text);
        assert_eq!(seq.qtm(), 24);
    }

    #[test]
    fn tolerant_whitespace_and_compact_form() {
        let a = MoveSeq::parse("  R\tU'\n F2  ").unwrap();
        let b = MoveSeq::parse("RU'F2").unwrap();
        assert_eq!(a, b);
        assert_eq!(MoveSeq::parse("R2'").unwrap().to_string(), "R2");
    }

    #[test]
    fn rejects_bad_tokens_with_position() {
        for (text, token, index) in [("R U x", "x", 2), ("R3", "R3", 0), ("M", "M", 0), ("R U w", "w", 2)] {
            match MoveSeq::parse(text) {
                Err(CubeError::MoveSyntax { token: t, index: i }) => {
                    assert_eq!((t.as_str(), i), (token, index), "{text}")
                }
                other => panic!("{text}: {other:?}"),
            }
        }
    }

    #[test]
    fn commas_backticks_and_surrounding_separators_are_read() {
        let plain = MoveSeq::parse("R U' F2").unwrap();
        for text in ["R,U',F2", " ,R, U`  F2'\n", "RU’F2", "\tR U' F2 ,"] {
            assert_eq!(MoveSeq::parse(text).unwrap(), plain, "{text:?}");
        }
    }

    #[test]
    fn a_long_bad_token_is_quoted_short() {
        let long = "x".repeat(1 << 20);
        let message = MoveSeq::parse(&format!("R {long}")).unwrap_err().to_string();
        assert!(message.len() < 200, "{} characters", message.len());
        assert!(message.starts_with("move 2 'xxxx") && message.contains("(1048576 characters)"), "{message}");
    }

    #[test]
    fn inverse_reverses_and_inverts() {
        let s = MoveSeq::parse("R U2 F'").unwrap();
        assert_eq!(s.inverse().to_string(), "F U2 R'");
    }
}
