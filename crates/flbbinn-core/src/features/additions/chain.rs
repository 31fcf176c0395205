//! Our addition to Algorithm 2 (switch [`FeatureParams::chain`]): each robot's
//! trajectory stays covered by a chain of feature neurons that see each other, so the
//! graph learned from turning points does not fall apart wherever two consecutive turns
//! do not see each other. (The fusion's guard for it is in `features/learn.rs`.)
//!
//! [`FeatureParams::chain`]: crate::features::FeatureParams::chain

use crate::features::set::FeatureSet;
use crate::features::OfferOutcome;
use crate::field::Field;
use crate::geom::dist;
use crate::grid::Cell;
use crate::search::local::local_path;
use crate::visibility::cells_see_each_other;

/// How far (cells) a chain bridge may stray outside the box of the cells it joins.
pub const BRIDGE_MARGIN: usize = 8;

impl FeatureSet {
    /// [`FeatureSet::offer`] for the pose of robot `robot`, plus the chain: when the
    /// robot's cell no longer sees the feature neuron its trajectory last connected to,
    /// the last cell that did becomes a feature neuron (unless one lies within Th1 of it
    /// that sees both the anchor and the cell, which then takes its place), so consecutive stretches of a
    /// trajectory stay joined in the feature graph. Across negative cells (a BINN path
    /// through the safety ring) the chain holds only if the cells on either side see
    /// each other.
    pub fn offer_from(
        &mut self,
        field: &Field,
        robot: usize,
        cell: Cell,
        theta_prev: f64,
        theta_cur: f64,
    ) -> OfferOutcome {
        let mut out = self.offer(field, cell, theta_prev, theta_cur);
        if !self.params.chain {
            return out;
        }
        if self.chains.len() <= robot {
            self.chains.resize(robot + 1, (None, None));
        }
        if field.activity(cell) < 0.0 {
            // a stretch through the safety ring: the chain waits for the robot to come out
            return out;
        }
        let live = |s: &Self, id: Option<usize>| id.filter(|&i| s.slots.get(i).copied().flatten().is_some());
        let anchor = live(self, self.chains[robot].0);
        let Some(a) = anchor else {
            // start a chain at the neuron this cell sees nearest
            self.chains[robot] = (self.representative(cell), Some(cell));
            return out;
        };
        let ac = self.slots[a].expect("live anchor");
        if cells_see_each_other(field, ac, cell) {
            self.chains[robot].1 = Some(cell);
            return out;
        }
        let Some(p) = self.chains[robot].1.filter(|&p| cells_see_each_other(field, p, cell)) else {
            // The robot crossed negative cells since the last cell that saw the anchor (a
            // BINN step cuts through the safety ring): bridge the two through
            // non-negative cells, so the stretches stay joined by clear segments.
            let bridged = self.chains[robot].1.and_then(|last| self.bridge(field, a, last, cell));
            if bridged.is_some() {
                out.added = true;
            }
            // nothing joins the anchor to this cell otherwise: the chain starts again here
            self.chains[robot] = (bridged.or_else(|| self.representative(cell)), Some(cell));
            return out;
        };
        let near = self
            .neurons()
            .into_iter()
            .filter(|&(_, c)| dist(c, p) <= self.params.th1)
            .min_by(|x, y| dist(x.1, p).total_cmp(&dist(y.1, p)).then(x.0.cmp(&y.0)));
        // a neuron near p stands in for it only if it keeps the chain: it sees the
        // anchor and the robot's cell (else the chain would restart unjoined here)
        let next = match near {
            Some((i, c)) if (i == a || cells_see_each_other(field, c, ac)) && cells_see_each_other(field, c, cell) => i,
            _ => {
                out.added = true;
                self.add(field, p)
            }
        };
        self.chains[robot] = (Some(next), Some(cell));
        out
    }

    /// Joins feature neuron `anchor` (which `from` sees) to `to` by the shortest
    /// 8-connected way through non-negative cells inside their bounding box widened by
    /// [`BRIDGE_MARGIN`] cells, string-pulled; each corner of it becomes a feature neuron
    /// (an existing one within Th1 that sees both its neighbours on the way stands in for
    /// it). Returns the neuron at the last corner, which sees `to`; `None` when the box
    /// holds no such way.
    fn bridge(&mut self, field: &Field, anchor: usize, from: Cell, to: Cell) -> Option<usize> {
        let (path, _) = local_path(field, from, to, BRIDGE_MARGIN)?;
        let mut prev = self.slots[anchor].expect("live anchor");
        let mut last = anchor;
        for win in path.windows(2) {
            let (c, next) = (win[0], win[1]);
            let stand_in = self
                .neurons()
                .into_iter()
                .filter(|&(_, f)| {
                    dist(f, c) <= self.params.th1
                        && cells_see_each_other(field, f, prev)
                        && cells_see_each_other(field, f, next)
                })
                .min_by(|x, y| dist(x.1, c).total_cmp(&dist(y.1, c)).then(x.0.cmp(&y.0)));
            last = match stand_in {
                Some((i, _)) => i,
                None => self.add(field, c),
            };
            prev = self.slots[last].expect("live neuron");
        }
        Some(last)
    }
}
