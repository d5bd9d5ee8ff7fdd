//! Dirichlet noise at the root (AlphaZero).
//!
//! A sample `eta ~ Dir(alpha, ..., alpha)` over `k` moves is `k` independent
//! `Gamma(alpha, 1)` draws divided by their sum; the root priors become
//! `P <- (1 - epsilon) P + epsilon eta`, which still sum to 1.

use rand::Rng;
use rand_distr::{Distribution, Gamma};

use crate::config::DirichletNoise;
use crate::tree::{NONE, NodeId, Tree};

/// Scratch buffers of the root noise, kept by a tree between searches.
#[derive(Debug, Clone, Default)]
pub(crate) struct RootNoise {
    /// The priors of the root's children before the noise was mixed in.
    saved: Vec<f32>,
    /// The gamma draws.
    draws: Vec<f64>,
    /// `true` while the root's priors hold noise (restored before the next mix).
    active: bool,
}

impl RootNoise {
    /// Forgets the saved priors (the root changed).
    pub(crate) fn forget(&mut self) {
        self.active = false;
        self.saved.clear();
    }

    /// Mixes fresh noise into the priors of the children of `node` (all of them must
    /// exist), after restoring the priors a previous mix replaced.
    pub(crate) fn mix<L, R: Rng + ?Sized>(
        &mut self,
        tree: &mut Tree<L>,
        node: NodeId,
        noise: &DirichletNoise,
        rng: &mut R,
    ) {
        if self.active {
            let mut c = tree.node(node).first_child;
            for &p in &self.saved {
                if c == NONE {
                    break;
                }
                let child = tree.node_mut(c);
                child.prior = p;
                c = child.next_sibling;
            }
        }
        self.saved.clear();
        self.draws.clear();
        // alpha > 0 was checked when the configuration was validated.
        let gamma = Gamma::new(noise.alpha, 1.0).expect("alpha > 0 is validated");
        let mut total = 0.0;
        let mut c = tree.node(node).first_child;
        while c != NONE {
            self.saved.push(tree.node(c).prior);
            let g: f64 = gamma.sample(rng);
            total += g;
            self.draws.push(g);
            c = tree.node(c).next_sibling;
        }
        let k = self.draws.len();
        let eps = noise.epsilon;
        let mut c = tree.node(node).first_child;
        for &g in &self.draws {
            let eta = if total > 0.0 {
                g / total
            } else {
                1.0 / k as f64
            };
            let child = tree.node_mut(c);
            child.prior = ((1.0 - eps) * f64::from(child.prior) + eps * eta) as f32;
            c = child.next_sibling;
        }
        self.active = true;
    }
}
