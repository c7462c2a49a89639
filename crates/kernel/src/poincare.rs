//! What a run records at T = 2 pi m and how it ended: the vocabulary that `point` (which
//! produces it), `regime` (which classifies it) and the SIMD lanes share, so that none of them
//! imports another for it.

/// Whether a point ran to the end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Ran all its periods (discard, convergence phase, keep) inside the divergence bound.
    Ok,
    /// The state became non-finite or left the divergence radius during this period (0-based).
    Diverged {
        /// The forcing period (k / N) of the step that diverged.
        period: usize,
    },
}

/// Poincare samples (X, X', Y, Y') at T = 2 pi m, one row per kept period, in order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Poincare {
    /// X samples.
    pub x: Vec<f64>,
    /// X' samples.
    pub xdot: Vec<f64>,
    /// Y samples.
    pub y: Vec<f64>,
    /// Y' samples.
    pub ydot: Vec<f64>,
}

impl Poincare {
    /// Empty, with room for `rows` rows reserved up to a few thousand (more grow as they come,
    /// so a spec's `keep` never decides a large allocation up front).
    pub fn with_capacity(rows: usize) -> Poincare {
        let rows = rows.min(4096);
        Poincare {
            x: Vec::with_capacity(rows),
            xdot: Vec::with_capacity(rows),
            y: Vec::with_capacity(rows),
            ydot: Vec::with_capacity(rows),
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when no row was recorded.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Appends a row.
    pub fn push(&mut self, s: &[f64; 4]) {
        self.x.push(s[0]);
        self.xdot.push(s[1]);
        self.y.push(s[2]);
        self.ydot.push(s[3]);
    }

    /// Row i as (X, X', Y, Y').
    pub fn row(&self, i: usize) -> [f64; 4] {
        [self.x[i], self.xdot[i], self.y[i], self.ydot[i]]
    }
}
