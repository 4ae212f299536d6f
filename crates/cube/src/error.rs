//! Why a cube description or a move sequence was rejected.

use std::fmt;

/// One variant per check, so that callers (and the Python layer) can tell
/// exactly which rule the input broke.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CubeError {
    /// The facelet string does not have 54 characters.
    FaceletLength { found: usize },
    /// The centres do not show six different colours.
    RepeatedCentre { colour: char, faces: Vec<char> },
    /// A sticker has a colour that no centre has.
    UnknownColour { colour: char, position: String },
    /// A colour does not appear exactly nine times.
    ColourCount { colour: char, count: usize },
    /// Three stickers at a corner position form no real corner.
    InvalidCorner { position: String, colours: String },
    /// Two stickers at an edge position form no real edge.
    InvalidEdge { position: String, colours: String },
    /// The same cubie appears twice (and another is missing).
    DuplicatePiece { piece: String, positions: Vec<String> },
    /// The sum of corner orientations is not a multiple of three.
    TwistedCorner { twist: u8 },
    /// The sum of edge orientations is odd.
    FlippedEdge,
    /// Corner and edge permutations have different parity.
    Parity,
    /// A move token is not in Singmaster notation.
    MoveSyntax { token: String, index: usize },
    /// A cubie array (from the API) is out of range or not a permutation.
    CubieArray { reason: String },
    /// A table file cannot be read or written.
    Cache { reason: String },
    /// A table build was stopped by its progress callback (Ctrl-C); nothing was cached.
    Interrupted { table: String },
}

impl CubeError {
    /// The stable name of the check that failed (used for error classes).
    pub fn kind(&self) -> &'static str {
        match self {
            CubeError::FaceletLength { .. } => "FaceletLengthError",
            CubeError::RepeatedCentre { .. } => "RepeatedCentreError",
            CubeError::UnknownColour { .. } => "UnknownColourError",
            CubeError::ColourCount { .. } => "ColourCountError",
            CubeError::InvalidCorner { .. } => "InvalidCornerError",
            CubeError::InvalidEdge { .. } => "InvalidEdgeError",
            CubeError::DuplicatePiece { .. } => "DuplicatePieceError",
            CubeError::TwistedCorner { .. } => "TwistedCornerError",
            CubeError::FlippedEdge => "FlippedEdgeError",
            CubeError::Parity => "ParityError",
            CubeError::MoveSyntax { .. } => "MoveSyntaxError",
            CubeError::CubieArray { .. } => "CubieArrayError",
            CubeError::Cache { .. } => "TableCacheError",
            CubeError::Interrupted { .. } => "TableBuildInterrupted",
        }
    }
}

impl fmt::Display for CubeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CubeError::FaceletLength { found } => {
                write!(f, "a facelet string has 54 characters, this one has {found}")
            }
            CubeError::RepeatedCentre { colour, faces } => {
                let faces: String = faces.iter().collect();
                write!(f, "colour '{colour}' is on the centres of faces {faces}; the six centres must differ")
            }
            CubeError::UnknownColour { colour, position } => {
                write!(f, "sticker {position} has colour '{colour}', which is on no centre")
            }
            CubeError::ColourCount { colour, count } => {
                write!(f, "colour '{colour}' appears {count} times, it must appear 9 times")
            }
            CubeError::InvalidCorner { position, colours } => {
                write!(f, "the stickers at corner {position} show {colours}, which is no corner of the cube")
            }
            CubeError::InvalidEdge { position, colours } => {
                write!(f, "the stickers at edge {position} show {colours}, which is no edge of the cube")
            }
            CubeError::DuplicatePiece { piece, positions } => write!(
                f,
                "cubie {piece} appears more than once (at {}) and another cubie is missing",
                positions.join(", ")
            ),
            CubeError::TwistedCorner { twist } => {
                write!(f, "a corner is twisted: corner orientations sum to {twist} mod 3, they must sum to 0")
            }
            CubeError::FlippedEdge => {
                write!(f, "an edge is flipped: edge orientations have an odd sum")
            }
            CubeError::Parity => {
                write!(f, "parity error: corner and edge permutations have different parity (two pieces are swapped)")
            }
            CubeError::MoveSyntax { token, index } => write!(
                f,
                "move {} {} is not a face turn: use U R F D L B, optionally followed by ' or 2",
                index + 1,
                quoted(token)
            ),
            CubeError::CubieArray { reason } => write!(f, "invalid cubie arrays: {reason}"),
            CubeError::Cache { reason } => write!(f, "table cache: {reason}"),
            CubeError::Interrupted { table } => {
                write!(f, "table cache: building {table} was interrupted; nothing was cached")
            }
        }
    }
}

impl std::error::Error for CubeError {}

/// The most characters of the user's input that a message quotes.
pub const QUOTE_LIMIT: usize = 40;

/// A token quoted for a message: whole when short, else its start and its length.
fn quoted(token: &str) -> String {
    let n = token.chars().count();
    if n <= QUOTE_LIMIT {
        format!("'{token}'")
    } else {
        format!("'{}…' ({n} characters)", token.chars().take(QUOTE_LIMIT).collect::<String>())
    }
}
