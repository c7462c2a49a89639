//! Discrete fractional operators (docs/model.md section 3): the CFE convergent of the Euler
//! operator realised as an IIR filter, and the Gruenwald-Letnikov sum beside it.

/// Numerator and denominator coefficients (p_0..p_n, q_0..q_n) of the n-th diagonal convergent
/// P_n / Q_n of the continued fraction of (1 - x)^alpha, by docs/model.md's closed form (eqs. 5-6):
///
/// p_{k+1} = p_k (k - n)(k - n - alpha) / ((k - 2n)(k + 1)),
/// q_{k+1} = q_k (k - n)(k - n + alpha) / ((k - 2n)(k + 1)),  p_0 = q_0 = 1.
pub fn cfe_coefficients(alpha: f64, order: usize) -> (Vec<f64>, Vec<f64>) {
    let n = order as f64;
    let mut p = Vec::with_capacity(order + 1);
    let mut q = Vec::with_capacity(order + 1);
    p.push(1.0);
    q.push(1.0);
    for k in 0..order {
        let kf = k as f64;
        let den = (kf - 2.0 * n) * (kf + 1.0);
        p.push(p[k] * (kf - n) * (kf - n - alpha) / den);
        q.push(q[k] * (kf - n) * (kf - n + alpha) / den);
    }
    (p, q)
}

/// Gruenwald-Letnikov weights w_j = (-1)^j binom(alpha, j), j = 0..len-1, by the recursion
/// w_j = w_{j-1} (1 - (alpha + 1) / j).
///
/// # Panics
///
/// If `len` numbers cannot be allocated (a panic the worker turns into that point's error,
/// rather than the process abort of a failed infallible allocation).
pub fn gl_weights(alpha: f64, len: usize) -> Vec<f64> {
    let mut w = Vec::new();
    reserve_or_panic(&mut w, len, "Gruenwald-Letnikov weights");
    if len == 0 {
        return w;
    }
    w.push(1.0);
    for j in 1..len {
        let prev = w[j - 1];
        w.push(prev * (1.0 - (alpha + 1.0) / j as f64));
    }
    w
}

/// Reserves room for `len` more numbers, or panics with what could not be allocated. Sizes that
/// come from a spec go through here: an infallible allocation that fails aborts the whole
/// process, a panic is caught per point.
pub(crate) fn reserve_or_panic(v: &mut Vec<f64>, len: usize, what: &str) {
    if let Err(e) = v.try_reserve_exact(len) {
        panic!("cannot allocate {len} numbers for the {what}: {e}");
    }
}

/// The first `len` Taylor coefficients of P(x) / Q(x) (power series division, q_0 = 1).
pub fn series_of_ratio(p: &[f64], q: &[f64], len: usize) -> Vec<f64> {
    let mut c = vec![0.0; len];
    for j in 0..len {
        let mut acc = p.get(j).copied().unwrap_or(0.0);
        for i in 1..=j.min(q.len() - 1) {
            acc -= q[i] * c[j - i];
        }
        c[j] = acc / q[0];
    }
    c
}

/// Frequency response h^-alpha P(e^{-i w h}) / Q(e^{-i w h}) of the CFE filter at angular
/// frequency `w` (per unit of T), as (re, im).
pub fn cfe_frequency_response(alpha: f64, order: usize, h: f64, w: f64) -> (f64, f64) {
    let (p, q) = cfe_coefficients(alpha, order);
    let eval = |c: &[f64]| {
        let (mut re, mut im) = (0.0, 0.0);
        for (j, cj) in c.iter().enumerate() {
            let ph = -w * h * j as f64;
            re += cj * ph.cos();
            im += cj * ph.sin();
        }
        (re, im)
    };
    let (pr, pi) = eval(&p);
    let (qr, qi) = eval(&q);
    let den = qr * qr + qi * qi;
    let scale = h.powf(-alpha);
    (
        scale * (pr * qr + pi * qi) / den,
        scale * (pi * qr - pr * qi) / den,
    )
}

/// The static gain h^-alpha P(1) / Q(1) of the CFE filter (docs/model.md section 3: not zero).
pub fn cfe_static_gain(alpha: f64, order: usize, h: f64) -> f64 {
    let (p, q) = cfe_coefficients(alpha, order);
    h.powf(-alpha) * p.iter().sum::<f64>() / q.iter().sum::<f64>()
}

/// The relative error |H(w) - (i w)^alpha| / |(i w)^alpha| of the CFE filter of `order` at step
/// `h` against the exact operator, at angular frequency `w` (docs/model.md section 3).
pub fn cfe_relative_error(alpha: f64, order: usize, h: f64, w: f64) -> f64 {
    let (re, im) = cfe_frequency_response(alpha, order, h, w);
    let mag = w.powf(alpha);
    let phase = alpha * std::f64::consts::FRAC_PI_2;
    let (er, ei) = (mag * phase.cos(), mag * phase.sin());
    ((re - er).powi(2) + (im - ei).powi(2)).sqrt() / mag
}

/// The gain h^-alpha sum_{j <= K} w_j that a full-memory GL operator gives a constant input
/// after K = `steps` steps at h = 2 pi / `steps_per_period` (it tends to 0 as K grows, as the
/// exact operator's static gain is 0).
pub fn gl_gain_after(alpha: f64, steps_per_period: usize, steps: usize) -> f64 {
    let h = 2.0 * std::f64::consts::PI / steps_per_period as f64;
    h.powf(-alpha) * gl_weights(alpha, steps + 1).iter().sum::<f64>()
}

/// The CFE-Euler operator as a direct-form IIR filter on the samples u_k:
///
/// d_k = sum_{i=0..n} (h^-alpha p_i) u_{k-i} - sum_{i=1..n} q_i d_{k-i},  u_j = d_j = 0, j < 0.
///
/// The sums are taken in this order (i ascending, the input taps first): the SIMD path repeats
/// exactly these operations per lane, which is what makes the two bitwise equal.
#[derive(Clone, Debug)]
pub struct CfeFilter {
    /// h^-alpha p_0 .. h^-alpha p_n.
    hp: Vec<f64>,
    /// q_0 .. q_n (q_0 = 1 is unused).
    q: Vec<f64>,
    /// u_{k-1}, u_{k-2}, ..., u_{k-n}: the newest first.
    u_hist: Vec<f64>,
    /// d_{k-1}, ..., d_{k-n}: the newest first.
    d_hist: Vec<f64>,
}

impl CfeFilter {
    /// A filter of the given order for D^alpha at step h, with empty history.
    pub fn new(alpha: f64, order: usize, h: f64) -> CfeFilter {
        let (p, q) = cfe_coefficients(alpha, order);
        let scale = h.powf(-alpha);
        CfeFilter {
            hp: p.iter().map(|pi| scale * pi).collect(),
            q,
            u_hist: vec![0.0; order],
            d_hist: vec![0.0; order],
        }
    }

    /// The scaled numerator h^-alpha p_i.
    pub fn scaled_numerator(&self) -> &[f64] {
        &self.hp
    }

    /// The denominator q_i.
    pub fn denominator(&self) -> &[f64] {
        &self.q
    }

    /// Feeds u_k and returns d_k.
    pub fn push(&mut self, u: f64) -> f64 {
        let n = self.u_hist.len();
        let mut acc = self.hp[0] * u;
        for i in 1..=n {
            acc += self.hp[i] * self.u_hist[i - 1];
        }
        for i in 1..=n {
            acc -= self.q[i] * self.d_hist[i - 1];
        }
        if n > 0 {
            self.u_hist.copy_within(0..n - 1, 1);
            self.u_hist[0] = u;
            self.d_hist.copy_within(0..n - 1, 1);
            self.d_hist[0] = acc;
        }
        acc
    }
}

/// The Gruenwald-Letnikov operator d_k = h^-alpha sum_{j=0..m} w_j u_{k-j}, m = min(k, L) for
/// memory length L, or m = k (full memory).
#[derive(Clone, Debug)]
pub struct GlOperator {
    /// h^-alpha w_j.
    hw: Vec<f64>,
    /// u_k, u_{k-1}, ...: newest first, at most `memory + 1` long.
    u_hist: Vec<f64>,
    /// Memory length in steps, None for full.
    memory: Option<usize>,
    /// The raw weights' alpha, kept to extend `hw` on demand (full memory).
    alpha: f64,
    /// h^-alpha.
    scale: f64,
}

/// The GL weights are first allocated this long (then doubled as the history grows).
pub const GL_INITIAL_WEIGHTS: u64 = 1024;

impl GlOperator {
    /// A GL operator for D^alpha at step h with the given memory length (None: full memory).
    ///
    /// The weights are allocated as the history grows (first [`GL_INITIAL_WEIGHTS`],
    /// then doubled, never past `memory + 1`), so a memory longer than the run costs what the
    /// run holds, and a memory near `usize::MAX` is full memory (its `memory + 1` saturates
    /// instead of wrapping to an empty operator).
    pub fn new(alpha: f64, h: f64, memory: Option<usize>) -> GlOperator {
        let scale = h.powf(-alpha);
        let initial = GL_INITIAL_WEIGHTS as usize;
        let len = memory.map_or(initial, |m| m.saturating_add(1).min(initial));
        GlOperator {
            hw: gl_weights(alpha, len).iter().map(|w| scale * w).collect(),
            u_hist: Vec::new(),
            memory,
            alpha,
            scale,
        }
    }

    /// Feeds u_k and returns d_k.
    pub fn push(&mut self, u: f64) -> f64 {
        // Newest first: push at the front by keeping the vector reversed in time would cost a
        // shift per step; instead the history is stored oldest-first and summed backwards.
        if self.u_hist.len() == self.u_hist.capacity() {
            let more = self.u_hist.len().max(16);
            if let Err(e) = self.u_hist.try_reserve(more) {
                panic!("cannot grow the Gruenwald-Letnikov history past {more}: {e}");
            }
        }
        self.u_hist.push(u);
        if let Some(m) = self.memory {
            if self.u_hist.len() > m.saturating_add(1) {
                self.u_hist.remove(0);
            }
        }
        let len = self.u_hist.len();
        if len > self.hw.len() {
            let cap = self.memory.map_or(usize::MAX, |m| m.saturating_add(1));
            let new_len = self.hw.len().saturating_mul(2).max(len).min(cap);
            self.hw = gl_weights(self.alpha, new_len)
                .iter()
                .map(|w| self.scale * w)
                .collect();
        }
        let mut acc = 0.0;
        for (j, uj) in self.u_hist.iter().rev().enumerate() {
            acc += self.hw[j] * uj;
        }
        acc
    }
}

/// One of the two operators, with the history it carries (part of the discrete state).
#[derive(Clone, Debug)]
pub enum FractionalOperator {
    /// CFE-Euler IIR filter.
    Cfe(CfeFilter),
    /// Gruenwald-Letnikov sum.
    Gl(GlOperator),
}

impl FractionalOperator {
    /// Builds the operator selected by `op` for D^alpha at step h.
    pub fn new(op: crate::Operator, alpha: f64, h: f64) -> FractionalOperator {
        match op {
            crate::Operator::CfeEuler { order } => {
                FractionalOperator::Cfe(CfeFilter::new(alpha, order, h))
            }
            crate::Operator::Gl { memory } => {
                FractionalOperator::Gl(GlOperator::new(alpha, h, memory))
            }
        }
    }

    /// Feeds u_k and returns d_k.
    #[inline]
    pub fn push(&mut self, u: f64) -> f64 {
        match self {
            FractionalOperator::Cfe(f) => f.push(u),
            FractionalOperator::Gl(g) => g.push(u),
        }
    }

    /// The operator's history, as mutable slices (for Benettin's renormalisation).
    pub(crate) fn history_mut(&mut self) -> [&mut [f64]; 2] {
        match self {
            FractionalOperator::Cfe(f) => [&mut f.u_hist[..], &mut f.d_hist[..]],
            FractionalOperator::Gl(g) => [&mut g.u_hist[..], &mut []],
        }
    }

    /// The operator's history, read-only.
    pub(crate) fn history(&self) -> [&[f64]; 2] {
        match self {
            FractionalOperator::Cfe(f) => [&f.u_hist[..], &f.d_hist[..]],
            FractionalOperator::Gl(g) => [&g.u_hist[..], &[]],
        }
    }

    /// Replaces the operator's history with `u` and `d` (in [`Self::history`]'s layout), keeping
    /// its coefficients: a continuation state carries the history, the new point's alpha the
    /// coefficients. Returns false, changing nothing, when the lengths do not fit this operator
    /// (a CFE filter of order n holds n of each; GL holds at most memory + 1 inputs and no
    /// outputs).
    pub(crate) fn restore_history(&mut self, u: &[f64], d: &[f64]) -> bool {
        match self {
            FractionalOperator::Cfe(f) => {
                if u.len() != f.u_hist.len() || d.len() != f.d_hist.len() {
                    return false;
                }
                f.u_hist.copy_from_slice(u);
                f.d_hist.copy_from_slice(d);
            }
            FractionalOperator::Gl(g) => {
                let cap = g.memory.map_or(usize::MAX, |m| m.saturating_add(1));
                if u.len() > cap || !d.is_empty() {
                    return false;
                }
                // The weights stay as built: `push` extends them (the same recursion, so the
                // same bits) as soon as the history is longer than they are.
                g.u_hist.clear();
                g.u_hist.extend_from_slice(u);
            }
        }
        true
    }
}
