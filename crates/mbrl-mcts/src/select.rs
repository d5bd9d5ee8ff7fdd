//! The inner loop of selection, shared by the game and the MDP searches.

use crate::config::{Fpu, Settings, TreePolicy};
use crate::tree::{NONE, NodeId, Tree};

/// How the tree policy reads `Q`: as it is (games, whose values lie in `[0, 1]`), or
/// rescaled by the smallest and largest `Q` of the tree, `(Q - lo) / (hi - lo)` (MDPs;
/// MuZero's min-max normalisation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Scale {
    pub(crate) lo: f64,
    pub(crate) inv_range: f64,
}

impl Scale {
    pub(crate) const IDENTITY: Scale = Scale {
        lo: 0.0,
        inv_range: 1.0,
    };

    #[inline]
    fn apply(&self, q: f64) -> f64 {
        (q - self.lo) * self.inv_range
    }
}

/// The smallest and largest `Q` seen in an MDP tree (for [`Scale`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MinMax {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

impl Default for MinMax {
    fn default() -> Self {
        MinMax {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        }
    }
}

impl MinMax {
    #[inline]
    pub(crate) fn add(&mut self, q: f64) {
        self.lo = self.lo.min(q);
        self.hi = self.hi.max(q);
    }

    /// The rescaling, or the identity while fewer than two distinct values were seen.
    #[inline]
    pub(crate) fn scale(&self) -> Scale {
        if self.hi > self.lo {
            Scale {
                lo: self.lo,
                inv_range: 1.0 / (self.hi - self.lo),
            }
        } else {
            Scale::IDENTITY
        }
    }
}

/// Visit counts below this read their UCT terms from [`TABLES`].
const TABLE_LEN: usize = 1024;

/// `sqrt(ln n)`, `1 / n` and `sqrt(1 / n)` for `n < TABLE_LEN`, computed once with the
/// same operations as the direct formula (so a table entry and a computed value are the
/// same number): most nodes of a tree have few visits, and a table read replaces a
/// logarithm, a division and a square root in the inner loop of selection.
struct Tables {
    sqrt_ln: [f64; TABLE_LEN],
    inv: [(f64, f64); TABLE_LEN],
}

static TABLES: std::sync::LazyLock<Tables> = std::sync::LazyLock::new(|| {
    let mut t = Tables {
        sqrt_ln: [0.0; TABLE_LEN],
        inv: [(0.0, 0.0); TABLE_LEN],
    };
    for n in 1..TABLE_LEN {
        let x = n as f64;
        t.sqrt_ln[n] = x.ln().sqrt();
        let inv = 1.0 / x;
        t.inv[n] = (inv, inv.sqrt());
    }
    t
});

/// `sqrt(ln n)` for `n >= 1`.
#[inline]
fn sqrt_ln(tables: &Tables, n: u32) -> f64 {
    match tables.sqrt_ln.get(n as usize) {
        Some(&v) => v,
        None => f64::from(n).ln().sqrt(),
    }
}

/// `(1 / n, sqrt(1 / n))` for `n >= 1`.
#[inline]
fn inv_and_sqrt(tables: &Tables, n: u32) -> (f64, f64) {
    match tables.inv.get(n as usize) {
        Some(&v) => v,
        None => {
            let inv = 1.0 / f64::from(n);
            (inv, inv.sqrt())
        }
    }
}

/// The child of `x` the tree policy picks, or `None` when it prefers a move that has no
/// child yet (lazy children: the next untried move, whose prior is `1 / n_legal`).
///
/// `negamax`: the values of `x` are seen from the other player than its children's
/// (games), so the parent's value for the player choosing is `1 - Q(x)`; otherwise
/// (MDPs) it is `Q(x)`. `NORM`: rescale every `Q` with `scale` (MDPs).
#[inline]
pub(crate) fn best_child<L, const NORM: bool>(
    tree: &Tree<L>,
    x: NodeId,
    settings: &Settings,
    negamax: bool,
    scale: Scale,
) -> Option<NodeId> {
    let node = tree.node(x);
    let untried = node.n_children < node.n_legal;
    let fpu = match settings.fpu {
        Fpu::Infinite => {
            if untried {
                return None;
            }
            f64::INFINITY
        }
        Fpu::Value(v) => v,
        Fpu::ParentValue { reduction } => {
            let q = match node.mean() {
                Some(q) if NORM => scale.apply(q),
                Some(q) => q,
                None => 0.5,
            };
            (if negamax { 1.0 - q } else { q }) - reduction
        }
    };
    // The root may have no visit yet (it is evaluated without one): read N(s) >= 1.
    let n_parent = f64::from(node.n.max(1));
    let mut best = NONE;
    let mut best_score = f64::NEG_INFINITY;
    let mut c = node.first_child;
    match settings.policy {
        TreePolicy::Uct(uct) => {
            let tables: &Tables = &TABLES;
            let bonus = uct.c * sqrt_ln(tables, node.n.max(1));
            while c != NONE {
                let child = tree.node(c);
                let score = if child.n == 0 {
                    fpu
                } else {
                    let (inv, inv_sqrt) = inv_and_sqrt(tables, child.n);
                    let q = child.w * inv;
                    let q = if NORM { scale.apply(q) } else { q };
                    q + bonus * inv_sqrt
                };
                if score > best_score {
                    best_score = score;
                    best = c;
                }
                c = child.next_sibling;
            }
            if untried && fpu > best_score {
                return None;
            }
        }
        TreePolicy::Puct(puct) => {
            let factor = puct.c_of(node.n) * n_parent.sqrt();
            while c != NONE {
                let child = tree.node(c);
                let n = f64::from(child.n);
                let q = if child.n == 0 {
                    fpu
                } else if NORM {
                    scale.apply(child.w / n)
                } else {
                    child.w / n
                };
                let score = q + factor * f64::from(child.prior) / (1.0 + n);
                if score > best_score {
                    best_score = score;
                    best = c;
                }
                c = child.next_sibling;
            }
            if untried && fpu + factor / f64::from(node.n_legal) > best_score {
                return None;
            }
        }
    }
    debug_assert!(
        best != NONE,
        "an evaluated node with moves has a child or an untried move"
    );
    Some(best)
}
