//! A distance-mod-3 table over (edge symmetry class, conjugated twist), as
//! the two-phase search (phase 1) and the optimal search (along each axis)
//! look it up.

use super::pruning::Mod3Table;
use super::sym_classes::SymClass;
use super::Tables;
use crate::coord::{N_FLIP, N_PERM_4, N_TWIST};
use crate::moves::N_MOVE;
use crate::symmetry::N_SYM_D4H;

/// A distance-mod-3 table over (edge class, conjugated twist).
#[derive(Clone, Copy)]
pub struct AxisTable<'a> {
    pub classes: &'a SymClass,
    pub table: &'a Mod3Table,
    /// Whether the edge coordinate keeps the order of the slice edges.
    pub sorted: bool,
}

impl<'a> AxisTable<'a> {
    /// The two-phase phase-1 table: distance to H.
    pub fn phase1(t: &'a Tables) -> Self {
        AxisTable { classes: &t.syms.flipslice, table: &t.phase1, sorted: false }
    }

    /// The raw edge coordinate that the symmetry classes are indexed by.
    #[inline(always)]
    pub fn raw(&self, flip: usize, slice_sorted: usize) -> usize {
        let slice = if self.sorted { slice_sorted } else { slice_sorted / N_PERM_4 };
        N_FLIP * slice + flip
    }

    #[inline(always)]
    pub fn index_of_raw(&self, t: &Tables, raw: usize, twist: usize) -> usize {
        let (class, sym) = self.classes.class_sym(raw);
        N_TWIST * class + t.syms.twist_conj[N_SYM_D4H * twist + sym] as usize
    }

    #[inline(always)]
    pub fn index(&self, t: &Tables, flip: usize, twist: usize, slice_sorted: usize) -> usize {
        self.index_of_raw(t, self.raw(flip, slice_sorted), twist)
    }

    /// Exact distance, by walking down the mod-3 values to the goal.
    pub fn depth(&self, t: &Tables, mut flip: usize, mut twist: usize, mut slice: usize) -> u8 {
        let mv = &t.moves;
        let goal_slice = |s: usize| if self.sorted { s == 0 } else { s < N_PERM_4 };
        let mut depth = 0;
        let mut value = self.table.get(self.index(t, flip, twist, slice));
        while !(flip == 0 && twist == 0 && goal_slice(slice)) {
            let want = (value + 2) % 3;
            let next = (0..N_MOVE)
                .map(|m| {
                    (
                        mv.flip[N_MOVE * flip + m] as usize,
                        mv.twist[N_MOVE * twist + m] as usize,
                        mv.slice_sorted[N_MOVE * slice + m] as usize,
                    )
                })
                .find(|&(f, tw, s)| self.table.get(self.index(t, f, tw, s)) == want)
                .expect("every state has a neighbour closer to the goal");
            (flip, twist, slice) = next;
            value = want;
            depth += 1;
        }
        depth
    }
}
