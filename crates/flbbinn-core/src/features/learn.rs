//! Algorithm 2's channels, as the paper writes them: an offered pose passes the
//! turning-angle channel, the Euclidean distance channel (Th1) adds it while R_rep < 1
//! and the optimisation (19)-(20) may swap it in once R_rep = 1; the neural activity
//! channel drops neurons whose activity turned negative, and CheckNeighbor with the
//! secondary distance fusion (Th2) thins the neurons of high degree.

use super::set::FeatureSet;
use crate::field::Field;
use crate::geom::{dist, turning_angle};
use crate::grid::Cell;
use crate::visibility::cells_see_each_other;

/// What an offered pose did to the set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OfferOutcome {
    pub candidate: bool,
    pub added: bool,
    pub replaced: bool,
    pub removed: usize,
}

impl FeatureSet {
    /// Offers the cell a robot has just entered, with its heading on the step into it
    /// (`theta_prev`) and on the step out of it (`theta_cur`). Runs the channels of
    /// Algorithm 2 against the landscape `field`.
    pub fn offer(&mut self, field: &Field, cell: Cell, theta_prev: f64, theta_cur: f64) -> OfferOutcome {
        let mut out = OfferOutcome::default();
        // turning-angle channel
        if turning_angle(theta_cur, theta_prev) <= self.params.th_theta_rad || field.activity(cell) < 0.0 {
            return out;
        }
        out.candidate = true;
        if !self.all_represented(field) {
            // Euclidean distance channel
            if self.neurons().iter().all(|&(_, c)| dist(c, cell) > self.params.th1) {
                self.add(field, cell);
                out.added = true;
            }
        } else {
            out.replaced = self.optimise(field, cell);
        }
        // neural activity channel
        out.removed += self.drop_negative(field);
        // CheckNeighbor and the secondary distance fusion
        out.removed += self.fuse(field);
        out
    }

    /// The neural activity channel: every feature neuron whose activity is now negative
    /// goes. Returns how many went.
    pub(crate) fn drop_negative(&mut self, field: &Field) -> usize {
        let bad: Vec<usize> = self
            .neurons()
            .into_iter()
            .filter(|&(_, c)| field.activity(c) < 0.0)
            .map(|(i, _)| i)
            .collect();
        for &i in &bad {
            self.remove(field, i);
        }
        bad.len()
    }

    /// Secondary distance fusion: for every neuron with more than `fusion_degree`
    /// connections (N_D), its connected neighbours closer than Th2 are removed. Our
    /// guards: with `fusion_guard`, a neighbour goes only if every cell it represents
    /// still sees another feature neuron, so fusion never lowers R_rep (the paper is
    /// silent on this), and, with `chain`, only if each of its neighbours is also a
    /// neighbour of N_D, so no path through the graph is lost.
    fn fuse(&mut self, field: &Field) -> usize {
        let mut removed = 0;
        for i in 0..self.slots.len() {
            if self.slots[i].is_none() || self.adj[i].len() <= self.params.fusion_degree {
                continue;
            }
            let close: Vec<usize> = self.adj[i]
                .iter()
                .filter(|&(_, &d)| d < self.params.th2)
                .map(|(&h, _)| h)
                .collect();
            for h in close {
                let keeps_links =
                    !self.params.chain || self.adj[h].keys().all(|&k| k == i || self.adj[i].contains_key(&k));
                if self.slots[h].is_none() || self.slots[i].is_none() || !keeps_links || self.kept[h] == self.epoch {
                    continue;
                }
                if !self.params.fusion_guard || self.replaceable(field, h) {
                    self.remove(field, h);
                    removed += 1;
                } else {
                    self.kept[h] = self.epoch;
                }
            }
        }
        removed
    }

    /// Whether every cell `id` represents sees some other feature neuron.
    fn replaceable(&self, field: &Field, id: usize) -> bool {
        // nearest first: the neurons most likely to see the cells `id` represents
        let at = self.slots[id].expect("live neuron");
        let mut others: Vec<Cell> = self
            .neurons()
            .into_iter()
            .filter(|&(i, _)| i != id)
            .map(|(_, c)| c)
            .collect();
        others.sort_by(|a, b| dist(*a, at).total_cmp(&dist(*b, at)));
        self.represented_by(id)
            .into_iter()
            .all(|c| others.iter().any(|&f| cells_see_each_other(field, c, f)))
    }

    /// Mean distance from a cell to a set of cells, d(N) of equation (20).
    fn mean_distance(c: Cell, cells: &[Cell]) -> f64 {
        cells.iter().map(|&n| dist(c, n)).sum::<f64>() / cells.len().max(1) as f64
    }

    /// Optimisation once R_rep = 1 (19)-(20): `cell` replaces its nearest feature
    /// neuron when it sees every cell that neuron represents and is nearer to them on
    /// average.
    fn optimise(&mut self, field: &Field, cell: Cell) -> bool {
        let Some((imin, cmin)) = self
            .neurons()
            .into_iter()
            .min_by(|a, b| dist(a.1, cell).total_cmp(&dist(b.1, cell)).then(a.0.cmp(&b.0)))
        else {
            return false;
        };
        if cmin == cell {
            return false;
        }
        let set = self.represented_by(imin);
        if set.is_empty() || !set.iter().all(|&n| cells_see_each_other(field, cell, n)) {
            return false;
        }
        if Self::mean_distance(cell, &set) >= Self::mean_distance(cmin, &set) {
            return false;
        }
        // the old neuron's cells all see the new one, so none loses its representative
        self.add(field, cell);
        self.remove(field, imin);
        true
    }
}
