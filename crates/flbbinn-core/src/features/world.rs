//! The world update: when an obstacle appears, moves or goes, the same channels keep
//! the learned set valid without a rebuild (the paper's neural activity channel): neurons that
//! turned negative go, connections are checked again where the change can touch them,
//! and cells whose view changed get the nearest neuron they see.

use super::set::{FeatureSet, NONE};
use crate::error::Result;
use crate::field::safety::{LANDSCAPE_SWEEPS, LANDSCAPE_TOLERANCE};
use crate::field::Field;
use crate::geom::dist;
use crate::grid::Cell;
use crate::visibility::cells_see_each_other;

/// What [`FeatureSet::world_changed`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WorldUpdate {
    /// Feature neurons removed because their activity turned negative.
    pub removed: usize,
    pub edges_removed: usize,
    pub edges_added: usize,
    /// Cells whose representative changed (or that lost or gained one).
    pub representation_changed: usize,
}

impl FeatureSet {
    /// The paper's landscape ([`FeatureParams::safety_landscape`](super::FeatureParams::safety_landscape)
    /// off): the field (7) the robots climb, with `targets` (the targets still waiting,
    /// or a plan's goal) as its excitatory inputs, solved to its steady state; the
    /// channels then keep the set valid over the whole map, as after any change of the
    /// landscape ([`FeatureSet::world_changed`]). Nothing to do when the set reads the
    /// safety landscape (ours) or `landscape` has these targets already; `None` then.
    pub fn aim(&mut self, landscape: &mut Field, targets: &[Cell]) -> Result<Option<WorldUpdate>> {
        if self.params().safety_landscape {
            return Ok(None);
        }
        let mut want: Vec<Cell> = targets.to_vec();
        want.sort_unstable();
        want.dedup();
        let mut have = landscape.targets();
        have.sort_unstable();
        if have == want {
            return Ok(None);
        }
        landscape.set_targets(&want)?;
        landscape.solve_steady(LANDSCAPE_TOLERANCE, LANDSCAPE_SWEEPS)?;
        let (w, h) = (landscape.width(), landscape.height());
        if w == 0 || h == 0 {
            return Ok(None);
        }
        Ok(Some(self.world_changed(landscape, (0, 0), (w - 1, h - 1))))
    }

    /// The landscape changed inside the box `lo..=hi` (an obstacle appeared, moved or
    /// went): the channels keep the set valid without a rebuild. Feature neurons now
    /// negative go (neural activity channel, their cells handed on as on any removal);
    /// the connection of every pair whose segment can touch the box is checked again
    /// (edges that now cross negative cells leave L, pairs that see each other again
    /// join it); and every cell whose view of its representative, or of a nearer
    /// feature neuron, can cross the box gets the nearest neuron it sees. Segments
    /// whose bounding box misses the box are unaffected and are not looked at.
    pub fn world_changed(&mut self, field: &Field, lo: Cell, hi: Cell) -> WorldUpdate {
        use rayon::prelude::*;
        self.landscape_changed();
        let meets = |a: Cell, b: Cell| {
            a.0.min(b.0) <= hi.0 && a.0.max(b.0) >= lo.0 && a.1.min(b.1) <= hi.1 && a.1.max(b.1) >= lo.1
        };
        let mut up = WorldUpdate {
            removed: self.drop_negative(field),
            ..Default::default()
        };
        let live = self.neurons();
        for (x, &(a, ca)) in live.iter().enumerate() {
            for &(b, cb) in &live[x + 1..] {
                if !meets(ca, cb) {
                    continue;
                }
                let sees = cells_see_each_other(field, ca, cb);
                if sees && !self.adj[a].contains_key(&b) {
                    let d = dist(ca, cb);
                    self.adj[a].insert(b, d);
                    self.adj[b].insert(a, d);
                    up.edges_added += 1;
                } else if !sees && self.adj[a].remove(&b).is_some() {
                    self.adj[b].remove(&a);
                    up.edges_removed += 1;
                }
            }
        }
        if up.edges_added + up.edges_removed > 0 {
            self.graph_changed();
        }
        let (w, slots, rep) = (self.width, &self.slots, &self.rep);
        let changes: Vec<(u32, u32)> = (0..self.rep.len())
            .into_par_iter()
            .filter_map(|k| {
                let c = (k % w, k / w);
                let old = rep[k];
                let cur = (old != NONE).then(|| slots[old as usize].expect("live representative"));
                if field.activity(c) < 0.0 {
                    return (old != NONE).then_some((k as u32, NONE));
                }
                let d_cur = cur.map_or(f64::INFINITY, |f| dist(c, f));
                // nearer neurons whose view may have opened, nearest first
                let mut cands: Vec<(f64, usize, Cell)> = live
                    .iter()
                    .filter(|&&(i, f)| i as u32 != old && dist(c, f) < d_cur && meets(c, f))
                    .map(|&(i, f)| (dist(c, f), i, f))
                    .collect();
                cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                if let Some(&(_, i, _)) = cands.iter().find(|&&(_, _, f)| cells_see_each_other(field, c, f)) {
                    return Some((k as u32, i as u32));
                }
                match cur {
                    Some(f) if !meets(c, f) || cells_see_each_other(field, c, f) => None,
                    None => None,
                    Some(_) => {
                        // the view of the representative closed: the next nearest it sees
                        let mut rest: Vec<(f64, usize, Cell)> = live
                            .iter()
                            .filter(|&&(i, f)| i as u32 != old && dist(c, f) >= d_cur)
                            .map(|&(i, f)| (dist(c, f), i, f))
                            .collect();
                        rest.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                        let next = rest
                            .into_iter()
                            .find(|&(_, _, f)| cells_see_each_other(field, c, f))
                            .map_or(NONE, |(_, i, _)| i as u32);
                        Some((k as u32, next))
                    }
                }
            })
            .collect();
        for (k, r) in changes {
            let old = self.rep[k as usize];
            match (old == NONE, r == NONE) {
                (true, false) => self.represented += 1,
                (false, true) => self.represented -= 1,
                _ => {}
            }
            self.rep[k as usize] = r;
            if r != NONE {
                self.members[r as usize].push(k);
            }
            up.representation_changed += 1;
        }
        // a world that keeps changing (a moving disc) keeps re-homing the same cells:
        // drop the stale entries of a list once they are most of it
        for id in 0..self.members.len() {
            if self.members[id].len() > 64 {
                let live = self.member_indices(id);
                if 2 * live.len() < self.members[id].len() {
                    self.members[id] = live;
                }
            }
        }
        up
    }
}
